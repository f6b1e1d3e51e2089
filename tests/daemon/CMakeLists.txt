# staffd integration tests: the daemon as a real process, real sockets on loopback, a real Prometheus.
staff_add_test(daemon_tests
  SOURCES Staffd_test.cpp StaffdDeterminism_test.cpp StaffdJournal_test.cpp StaffdSecurity_test.cpp ${PROJECT_SOURCE_DIR}/tests/transport/TransportTestSupport.cpp
  DEPS staff::transport staff::pipeline staff::proto PkgConfig::LIBZMQ LABELS daemon)
target_compile_definitions(daemon_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>" STAFFD_BIN="$<TARGET_FILE:staffd>")
add_dependencies(daemon_tests staff staffd)
