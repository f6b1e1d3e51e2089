# Reliability tests (issue 8): fault-injection replay and live runs with exact accounting, a slow
# subscriber, and a soak run, each against the real staffd process (docs/reliability.md).
staff_add_test(reliability_tests
  SOURCES FaultInjection_test.cpp SlowSubscriber_test.cpp ConfigLoader_test.cpp ${PROJECT_SOURCE_DIR}/tests/transport/TransportTestSupport.cpp
  DEPS staff::transport staff::pipeline staff::proto PkgConfig::LIBZMQ LABELS reliability)
target_compile_definitions(reliability_tests PRIVATE STAFFD_BIN="$<TARGET_FILE:staffd>")
add_dependencies(reliability_tests staffd)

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
