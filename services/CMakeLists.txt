# Executables and wiring only: argument parsing, configuration, files, sockets, signals.
# The version and git commit that product files and --version name (staff/BuildInfo.hpp, rewritten
# when it changes).
set(_build_info ${PROJECT_BINARY_DIR}/generated/staff/BuildInfo.hpp)
add_custom_target(staff_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${_build_info} -DVERSION=${PROJECT_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/WriteBuildInfo.cmake
  BYPRODUCTS ${_build_info} COMMENT "" VERBATIM)
add_library(staff_cli_common STATIC common/Args.cpp common/Json.cpp common/SignalStop.cpp common/ExecSibling.cpp
  common/BuildVersion.cpp common/DefaultConfig.cpp staff/Dispatch.cpp)
target_include_directories(staff_cli_common PUBLIC ${PROJECT_SOURCE_DIR}/services ${PROJECT_BINARY_DIR}/generated)
add_dependencies(staff_cli_common staff_build_info)
# The default --config (common/DefaultConfig.cpp): the installed one, or the source tree's for an
# executable run from this build directory.
set_source_files_properties(common/DefaultConfig.cpp PROPERTIES COMPILE_DEFINITIONS
  "STAFF_BUILD_DIR=\"${PROJECT_BINARY_DIR}\";STAFF_SOURCE_CONFIG=\"${PROJECT_SOURCE_DIR}/config/staffd.textproto\";STAFF_INSTALLED_CONFIG=\"${STAFF_INSTALL_CONFDIR}/staffd.textproto\"")
target_link_libraries(staff_cli_common PUBLIC staff::core PRIVATE staff_warnings)

# What both halves of the staff tool use: the telemetry options, `staff sim` (its file output; the
# live output is staff-net's) and the scenario files.
add_library(staff_cli_shared STATIC staff/TelemetryOptions.cpp staff/SimCommand.cpp staff/ScenarioFile.cpp)
target_link_libraries(staff_cli_shared PUBLIC staff_cli_common staff::telemetry staff::simulation staff::products
  staff::config
  PRIVATE staff_warnings)

# staff: the batch commands (no ZeroMQ, no prometheus-cpp: tests/architecture checks it); it execs
# staff-net for the others.
add_executable(staff staff/main.cpp staff/DecodeCommand.cpp staff/TablesCommand.cpp staff/FramesCommand.cpp
  staff/CalibrateCommand.cpp staff/TfResponseCommand.cpp)
target_include_directories(staff PRIVATE ${PROJECT_SOURCE_DIR}/services)
target_link_libraries(staff PRIVATE staff_cli_shared staff::telemetry staff::calibration staff::frames
  staff::pipeline staff::config staff::products staff_warnings)
add_dependencies(staff staff_build_info)  # staff/BuildInfo.hpp (CalibrateCommand.cpp)

# staff-net: the staff commands that need ZeroMQ (replay, record, tap, control, keygen, sim --to), run by
# staff; built whenever staff is.
add_executable(staff-net staff/NetMain.cpp staff/ReplayCommand.cpp staff/RecordCommand.cpp staff/TapCommand.cpp
  staff/KeygenCommand.cpp staff/SimLive.cpp staff/ControlCommand.cpp)
target_include_directories(staff-net PRIVATE ${PROJECT_SOURCE_DIR}/services)
target_link_libraries(staff-net PRIVATE staff_cli_shared staff::net staff::journal cppzmq staff_warnings)
add_dependencies(staff staff-net)

add_executable(staffd staffd/main.cpp)
target_link_libraries(staffd PRIVATE staff_cli_common staff::daemon staff_warnings)
target_sources(staff PRIVATE staff/MonitorsCommand.cpp staff/MonitorsNetcdf.cpp)
target_link_libraries(staff PRIVATE staff::monitor_stage)
