# Monitors (src/monitors, docs/science-monitors.md). monitors_tests: each stage on synthetic inputs
# against formulas and slow references; monitors_stream_tests: the issue 18 acceptance on `staff
# sim` streams through the real front end and pipeline.
staff_add_test(monitors_tests
  SOURCES CrossCalibration_test.cpp NoiseFloorMonitor_test.cpp SensitivityCurve_test.cpp
          SpectralMatrix_test.cpp SvdPolarisation_test.cpp WaveformComparison_test.cpp
          WindowedStatistics_test.cpp
  DEPS staff::monitors staff::calibration LABELS monitors)
staff_add_test(monitors_stream_tests
  SOURCES MonitorStreams_test.cpp
  DEPS staff::monitors staff::pipeline staff::simulation staff::transport LABELS monitors)

# The sensitivity table's generator: `staff_make_sensitivity_table config/sensitivity/staff-sc-sensitivity.csv`.
add_executable(staff_make_sensitivity_table make_sensitivity_table.cpp)
target_link_libraries(staff_make_sensitivity_table PRIVATE staff::monitors staff_warnings)
