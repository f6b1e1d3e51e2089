# Quicklook subscriber (services/quicklook): unit tests of its parts and an end-to-end run against a
# live publisher on loopback: tests/quicklook/fake_publisher.py (every mark and edge case) and a
# real staffd fed by `staff sim` (the driver takes any publisher command, see
# run_quicklook_test.py --help). Debian's /usr/bin/python3 runs
# them (python3-zmq, -protobuf, -numpy, -matplotlib); exit 77 = skipped, with the reason printed.
find_program(STAFF_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(_ql_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(_ql_work ${CMAKE_CURRENT_BINARY_DIR})
set(_ql_env STAFF_PYTHON_DIR=${PROJECT_BINARY_DIR}/python MPLBACKEND=Agg)

if(NOT STAFF_DEBIAN_PYTHON3)
  foreach(_t quicklook_unit quicklook_fake_publisher quicklook_nothing_received)
    add_test(NAME ${_t} COMMAND sh -c "echo 'SKIP: /usr/bin/python3 not found (Debian python3-numpy brings it)'; exit 77")
    set_tests_properties(${_t} PROPERTIES SKIP_RETURN_CODE 77 LABELS quicklook)
  endforeach()
  return()
endif()

add_test(NAME quicklook_unit
         COMMAND ${CMAKE_COMMAND} -E env ${_ql_env} ${STAFF_DEBIAN_PYTHON3} ${_ql_dir}/test_staffql.py)

# The fake publisher's scenario (gaps, a dropped message, a rate change, a restart, NaN samples) at
# 8x real time: 30 s of data in about 4 s; the quicklook collects for 12 s.
add_test(NAME quicklook_fake_publisher
         COMMAND ${CMAKE_COMMAND} -E env ${_ql_env} ${STAFF_DEBIAN_PYTHON3} ${_ql_dir}/run_quicklook_test.py
                 --workdir ${_ql_work}/fake_publisher --seconds 12 --truth {workdir}/truth.json
                 --publisher "{python} {src}/tests/quicklook/fake_publisher.py --endpoint {endpoint} --sc {sc} --speed 8 --truth {workdir}/truth.json")

add_test(NAME quicklook_nothing_received
         COMMAND ${CMAKE_COMMAND} -E env ${_ql_env} ${STAFF_DEBIAN_PYTHON3} ${_ql_dir}/run_quicklook_test.py
                 --workdir ${_ql_work}/nothing_received --seconds 1.5 --expect-nothing)

# Against a real staffd: the 1 Hz scenario (spacecraft 4, 5 min) through staffd at 25x real time.
if(TARGET staffd)
  add_test(NAME quicklook_live_staffd
           COMMAND ${CMAKE_COMMAND} -E env ${_ql_env} ${STAFF_DEBIAN_PYTHON3} ${_ql_dir}/run_quicklook_test.py
                   --workdir ${_ql_work}/live_staffd --sc 4 --seconds 18 --window 320
                   --publisher "sh ${_ql_dir}/staffd_publisher.sh $<TARGET_FILE:staff> $<TARGET_FILE:staffd> {src} {workdir} {endpoint} {src}/config/scenarios/wave_1hz_low_dc.textproto")
  set_tests_properties(quicklook_live_staffd PROPERTIES SKIP_RETURN_CODE 77 LABELS quicklook TIMEOUT 240)
endif()

set_tests_properties(quicklook_unit quicklook_fake_publisher quicklook_nothing_received
                     PROPERTIES SKIP_RETURN_CODE 77 LABELS quicklook TIMEOUT 240)
