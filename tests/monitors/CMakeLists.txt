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
  DEPS staff::monitors staff::pipeline staff::simulation staff::daemon LABELS monitors)
# The chain end to end with the simulator's own FGM packets (ICD 10) and MonitorStage.
staff_add_test(monitor_stage_tests
  SOURCES MonitorStage_test.cpp
  DEPS staff::monitor_stage staff::simulation LABELS monitors)

# The sensitivity table's generator: `staff_make_sensitivity_table config/sensitivity/staff-sc-sensitivity.csv`.
add_executable(staff_make_sensitivity_table make_sensitivity_table.cpp)
target_link_libraries(staff_make_sensitivity_table PRIVATE staff::monitors staff_warnings)

# Independent Python references (Debian's /usr/bin/python3 with numpy): the SVD analysis written from
# Santolik et al. (2003) against SvdPolarisation on 600 spectral matrices, and the quicklook's
# sensitivity reading against SensitivityCurve's (tests/monitors/check_monitors_reference.py).
add_executable(staff_monitors_reference monitors_reference.cpp)
target_link_libraries(staff_monitors_reference PRIVATE staff::monitors staff_warnings)
find_program(STAFF_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(STAFF_DEBIAN_PYTHON3)
  add_test(NAME monitors_python_reference
           COMMAND ${STAFF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_monitors_reference.py
                   --tool $<TARGET_FILE:staff_monitors_reference> --workdir ${CMAKE_CURRENT_BINARY_DIR}/reference
                   --source-dir ${PROJECT_SOURCE_DIR})
else()
  add_test(NAME monitors_python_reference
           COMMAND sh -c "echo 'SKIP: /usr/bin/python3 not found (Debian python3-numpy brings it)'; exit 77")
endif()
set_tests_properties(monitors_python_reference PROPERTIES LABELS monitors SKIP_RETURN_CODE 77 TIMEOUT 120)

# `staff monitors --out X.nc` read back by netCDF4 (the products tests' reader) against its CSV
# outputs and JSON summary (docs/science-monitors.md, "Batch netCDF").
if(STAFF_DEBIAN_PYTHON3)
  add_test(NAME monitors_netcdf
           COMMAND ${STAFF_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_monitors_netcdf.py $<TARGET_FILE:staff>
                   ${CMAKE_CURRENT_BINARY_DIR}/netcdf ${PROJECT_SOURCE_DIR}/config/staffd.textproto)
else()
  add_test(NAME monitors_netcdf COMMAND sh -c "echo 'SKIP: /usr/bin/python3 not found'; exit 77")
endif()
set_tests_properties(monitors_netcdf PROPERTIES LABELS monitors SKIP_RETURN_CODE 77 TIMEOUT 120)
