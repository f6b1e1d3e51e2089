# Transport tests: real sockets on loopback tcp and ipc (ephemeral ports, ipc paths under the test
# temp dir), a real Prometheus server when /usr/bin/prometheus exists, the staff subcommands.
staff_add_test(transport_tests
  SOURCES TransportTestSupport.cpp Metrics_test.cpp Log_test.cpp Publisher_test.cpp ZmqPacketSource_test.cpp
          ReplayPacer_test.cpp FileReplaySource_test.cpp Topics_test.cpp Commands_test.cpp
          Prometheus_test.cpp Curve_test.cpp InputJournal_test.cpp BoundedQueue_test.cpp HttpServer_test.cpp
  DEPS staff::transport staff::telemetry PkgConfig::LIBZMQ LABELS transport)
target_compile_definitions(transport_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(transport_tests staff)

# The generated Python modules import (the quicklook's view of the schema), with Debian's python3
# and python3-protobuf (the protoc and runtime versions match; a pyenv python may lack protobuf).
find_program(STAFF_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(STAFF_DEBIAN_PYTHON3)
  add_test(NAME transport_python_proto_import
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python ${STAFF_DEBIAN_PYTHON3} -c
                   "from staff.v1 import messages_pb2, config_pb2; m = messages_pb2.Status(); m.header.sequence = 3; assert messages_pb2.Status.FromString(m.SerializeToString()).header.sequence == 3")
  set_tests_properties(transport_python_proto_import PROPERTIES LABELS transport)
endif()

# Real timing belongs here, not in the tests: build/tests/transport/transport_bench.
if(STAFF_BENCH)
  add_executable(transport_bench ${PROJECT_SOURCE_DIR}/tests/bench/transport_bench.cpp TransportTestSupport.cpp)
  target_include_directories(transport_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(transport_bench PRIVATE staff::transport staff::telemetry PkgConfig::LIBZMQ
                        benchmark::benchmark GTest::gtest staff_warnings)
endif()
