# Google Benchmark programs (STAFF_BENCH). Timing lives here, never in the tests.
add_executable(staff_bench_decode decode_bench.cpp)
target_link_libraries(staff_bench_decode PRIVATE staff::telemetry benchmark::benchmark staff_warnings)
add_executable(staff_bench_calibration calibration_bench.cpp)
target_link_libraries(staff_bench_calibration PRIVATE staff::calibration benchmark::benchmark staff_warnings)
target_include_directories(staff_bench_calibration PRIVATE ${PROJECT_SOURCE_DIR}/tests)
