# Simulator tests: forward-model properties, packet accounting, the magnetopause flags, constant
# memory and seeds, and the issue 6 acceptance (staff sim | staff calibrate against the truth).
staff_add_test(simulation_tests
  SOURCES ResponseFilter_test.cpp StreamSimulator_test.cpp
  DEPS staff::simulation LABELS simulation)

# `staff sim` and `staff calibrate` run as processes, as users run them.
staff_add_test(simulation_cli_tests
  SOURCES SimCommand_test.cpp
  DEPS staff::telemetry cppzmq LABELS simulation)
target_compile_definitions(simulation_cli_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(simulation_cli_tests staff)

# issue 15 end to end: the presets on steady sinusoids per sensor axis and across fast B0 changes.
staff_add_test(simulation_accuracy_tests
  SOURCES CalibrationAccuracy_test.cpp
  DEPS staff::calibration staff::frames LABELS simulation)
target_compile_definitions(simulation_accuracy_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(simulation_accuracy_tests staff)
