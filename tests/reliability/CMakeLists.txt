# Reliability tests (issue 8): fault-injection replay and live runs with exact accounting, a slow
# subscriber, and a soak run, each against the real staffd process (docs/reliability.md).
# TimeOutlier_test runs the independent Python encoder (make_time_attacks.py, standard library only).
find_program(STAFF_TEST_PYTHON3 python3)
if(NOT STAFF_TEST_PYTHON3)
  set(STAFF_TEST_PYTHON3 "")
endif()
staff_add_test(reliability_tests
  SOURCES FaultInjection_test.cpp SlowSubscriber_test.cpp ConfigLoader_test.cpp TimeOutlier_test.cpp
          ${PROJECT_SOURCE_DIR}/tests/transport/TransportTestSupport.cpp
  DEPS staff::transport staff::pipeline staff::proto PkgConfig::LIBZMQ LABELS reliability)
target_compile_definitions(reliability_tests PRIVATE STAFFD_BIN="$<TARGET_FILE:staffd>" STAFF_CLI="$<TARGET_FILE:staff>"
                                                     STAFF_PYTHON3="${STAFF_TEST_PYTHON3}")
add_dependencies(reliability_tests staffd staff)

# The soak run is its own label: CI runs it in the ASan stage (leaks) and in the normal suite.
staff_add_test(soak_tests
  SOURCES Soak_test.cpp ${PROJECT_SOURCE_DIR}/tests/transport/TransportTestSupport.cpp
  DEPS staff::transport staff::pipeline staff::proto PkgConfig::LIBZMQ LABELS soak)
target_compile_definitions(soak_tests PRIVATE STAFFD_BIN="$<TARGET_FILE:staffd>")
add_dependencies(soak_tests staffd)

# Adversarial input (issue 19): floods, idle and trickling HTTP connections, empty and oversized
# messages, drops in Prometheus, subscriber churn; the long variants behind STAFF_*_SECONDS.
staff_add_test(adversarial_tests
  SOURCES Adversarial_test.cpp ${PROJECT_SOURCE_DIR}/tests/transport/TransportTestSupport.cpp
  DEPS staff::transport staff::pipeline staff::proto PkgConfig::LIBZMQ LABELS reliability)
target_compile_definitions(adversarial_tests PRIVATE STAFFD_BIN="$<TARGET_FILE:staffd>")
add_dependencies(adversarial_tests staffd)

# Issue 19 (items 3, 4, 6, 7, 9, 11; issue 14 item 5): a damaged or full journal, stops in every
# mode, wrong input to every tool, configuration paths and tables, --input and CURVE, against the
# real staffd and staff (docs/reliability.md, "Adversarial test (issue 19)").
staff_add_test(journal_input_tests
  SOURCES JournalDamage_test.cpp StopAndWrongInput_test.cpp ConfigChecks_test.cpp ${PROJECT_SOURCE_DIR}/tests/transport/TransportTestSupport.cpp
  DEPS staff::transport staff::pipeline staff::proto PkgConfig::LIBZMQ LABELS reliability)
target_compile_definitions(journal_input_tests PRIVATE STAFFD_BIN="$<TARGET_FILE:staffd>" STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(journal_input_tests staffd staff)
