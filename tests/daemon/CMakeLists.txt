# staffd integration tests: the daemon as a real process, real sockets on loopback, a real Prometheus.
staff_add_test(daemon_tests
  SOURCES BoundedQueue_test.cpp TopicSequencer_test.cpp JournalReprime_test.cpp DaemonThreads_test.cpp Staffd_test.cpp StaffdDeterminism_test.cpp StaffdJournal_test.cpp StaffdIdleFlush_test.cpp StaffdMetrics_test.cpp StaffdSecurity_test.cpp StaffdNotify_test.cpp StaffdReload_test.cpp StaffdControl_test.cpp StaffdMonitors_test.cpp
  DEPS staff::daemon staff::pipeline staff::proto staff_test_support cppzmq LABELS daemon)
target_compile_definitions(daemon_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>" STAFFD_BIN="$<TARGET_FILE:staffd>")
add_dependencies(daemon_tests staff staffd)
