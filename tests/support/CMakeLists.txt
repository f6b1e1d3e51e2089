# What the service tests share: temporary directories, loopback ports, HTTP GET, child processes,
# synthetic packet streams (no sockets of ZeroMQ: the tests that need it link cppzmq themselves).
add_library(staff_test_support STATIC TestSupport.cpp)
target_include_directories(staff_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(staff_test_support PUBLIC staff::telemetry GTest::gtest PRIVATE staff_warnings)
