# The staff subcommands as processes (files, sockets on loopback): services/staff.
staff_add_test(cli_tests SOURCES Commands_test.cpp
  DEPS staff::net staff::journal staff_test_support cppzmq LABELS cli)
target_compile_definitions(cli_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(cli_tests staff)

# issue 15: the calibration's configuration (staff preset, kernel design, fit window, tracking) and
# `staff tf-response`, `staff calibrate --frame scs` as processes.
staff_add_test(calibration_cli_tests SOURCES CalibrationCommands_test.cpp
  DEPS staff::config staff::calibration staff_test_support LABELS cli)
target_compile_definitions(calibration_cli_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(calibration_cli_tests staff)
