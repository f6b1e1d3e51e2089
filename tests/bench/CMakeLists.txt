# Google Benchmark programs (STAFF_BENCH). Timing lives here, never in the tests.
add_executable(staff_bench_decode decode_bench.cpp)
target_link_libraries(staff_bench_decode PRIVATE staff::telemetry benchmark::benchmark staff_warnings)
add_executable(staff_bench_calibration calibration_bench.cpp)
target_link_libraries(staff_bench_calibration PRIVATE staff::calibration benchmark::benchmark staff_warnings)
target_include_directories(staff_bench_calibration PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_executable(staff_bench_frames frames_bench.cpp)
target_link_libraries(staff_bench_frames PRIVATE staff::frames benchmark::benchmark staff_warnings)
add_executable(staff_bench_message message_bench.cpp)
target_link_libraries(staff_bench_message PRIVATE staff::daemon benchmark::benchmark staff_warnings)
# End-to-end program against a real staffd (not a Google Benchmark: it spawns the daemon).
add_executable(staff_bench_e2e staffd_e2e.cpp)
target_link_libraries(staff_bench_e2e PRIVATE staff::daemon staff::telemetry cppzmq staff_warnings)
add_executable(staff_bench_pipeline pipeline_bench.cpp)
target_link_libraries(staff_bench_pipeline PRIVATE staff::pipeline staff::daemon benchmark::benchmark staff_warnings)
target_include_directories(staff_bench_pipeline PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(staff_bench_pipeline PRIVATE STAFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Publisher, sources and journal throughput (Google Benchmark over real loopback sockets).
add_executable(transport_bench transport_bench.cpp)
target_link_libraries(transport_bench PRIVATE staff::net staff::journal staff::daemon staff_test_support cppzmq
                      benchmark::benchmark staff_warnings)
# The science monitors (src/monitors), per sample / bin / vector / spectrum (docs/science-monitors.md).
add_executable(staff_bench_monitors monitors_bench.cpp)
target_link_libraries(staff_bench_monitors PRIVATE staff::monitors benchmark::benchmark staff_warnings)
target_compile_definitions(staff_bench_monitors PRIVATE STAFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
