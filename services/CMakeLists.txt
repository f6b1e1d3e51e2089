# Executables and wiring only: argument parsing, configuration, files, sockets, signals.
add_library(staff_cli_common STATIC common/Args.cpp common/Json.cpp common/SignalStop.cpp)
target_include_directories(staff_cli_common PUBLIC ${PROJECT_SOURCE_DIR}/services)
target_link_libraries(staff_cli_common PUBLIC staff::core PRIVATE staff_warnings)

add_executable(staff staff/main.cpp staff/DecodeCommand.cpp staff/TelemetryOptions.cpp staff/TablesCommand.cpp
  staff/ReplayCommand.cpp staff/RecordCommand.cpp staff/TapCommand.cpp staff/KeygenCommand.cpp)
target_include_directories(staff PRIVATE ${PROJECT_SOURCE_DIR}/services)
target_link_libraries(staff PRIVATE staff_cli_common staff::telemetry staff::calibration staff::frames
  staff::pipeline staff::transport PkgConfig::LIBZMQ staff_warnings)
target_sources(staff PRIVATE staff/FramesCommand.cpp staff/CalibrateCommand.cpp)
target_link_libraries(staff PRIVATE staff::products)
# The version and git commit that product files name (staff/BuildInfo.hpp, rewritten when it changes).
set(_build_info ${PROJECT_BINARY_DIR}/generated/staff/BuildInfo.hpp)
add_custom_target(staff_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${_build_info} -DVERSION=${PROJECT_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/WriteBuildInfo.cmake
  BYPRODUCTS ${_build_info} COMMENT "" VERBATIM)
add_dependencies(staff staff_build_info)
target_include_directories(staff PRIVATE ${PROJECT_BINARY_DIR}/generated)

add_executable(staffd staffd/main.cpp)
target_link_libraries(staffd PRIVATE staff_cli_common staff::transport staff_warnings)
target_compile_definitions(staffd PRIVATE STAFF_VERSION="${PROJECT_VERSION}")
target_sources(staff PRIVATE staff/SimCommand.cpp staff/ScenarioFile.cpp)
target_link_libraries(staff PRIVATE staff::simulation)
target_sources(staff PRIVATE staff/MonitorsCommand.cpp)
target_link_libraries(staff PRIVATE staff::monitor_stage)
