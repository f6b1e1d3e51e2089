# Simulator tests: forward-model properties, packet accounting, the magnetopause flags, constant
# memory and seeds, and the issue 6 acceptance (staff sim | staff calibrate against the truth).
staff_add_test(simulation_tests
  SOURCES ResponseFilter_test.cpp StreamSimulator_test.cpp
  DEPS staff::simulation LABELS simulation)
