# Tests mirror the sources: tests/<stage>/<Type>_test.cpp. Fixed seeds everywhere.
include(GoogleTest)
function(staff_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main staff_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE STAFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             STAFF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
add_subdirectory(core)
add_subdirectory(telemetry)
add_subdirectory(calibration)
