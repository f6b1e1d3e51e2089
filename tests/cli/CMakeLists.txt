# The staff subcommands as processes (files, sockets on loopback): services/staff; the versions,
# help forms and defaults of staff and staffd (Versions_test.cpp).
staff_add_test(cli_tests SOURCES Commands_test.cpp Versions_test.cpp
  DEPS staff::net staff::journal staff_test_support cppzmq LABELS cli)
target_compile_definitions(cli_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>" STAFFD_BIN="$<TARGET_FILE:staffd>")
add_dependencies(cli_tests staff staffd)

# issue 15: the calibration's configuration (staff preset, kernel design, fit window, tracking) and
# `staff tf-response`, `staff calibrate --frame scs` as processes.
staff_add_test(calibration_cli_tests SOURCES CalibrationCommands_test.cpp
  DEPS staff::config staff::calibration staff_test_support LABELS cli)
target_compile_definitions(calibration_cli_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(calibration_cli_tests staff)
