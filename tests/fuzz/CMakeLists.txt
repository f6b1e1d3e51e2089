# libFuzzer targets (STAFF_FUZZ=ON, clang) for the packet parser, the raw file reader, the staffd
# configuration loader and the whole ingest path (bytes -> front end -> spacecraft pipelines), and
# their seed corpus, written into the build tree by make_seeds.py. deploy/dev.sh test runs them;
# docs/reliability.md records the long runs.
function(staff_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} staff_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE STAFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
staff_add_fuzzer(fuzz_packet_decoder staff::telemetry)
staff_add_fuzzer(fuzz_raw_file_reader staff::telemetry)
staff_add_fuzzer(fuzz_daemon_config staff::config)
staff_add_fuzzer(fuzz_ingest staff::pipeline)

set(_seed_stamp ${CMAKE_CURRENT_BINARY_DIR}/seeds/.stamp)
add_custom_command(OUTPUT ${_seed_stamp}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${CMAKE_CURRENT_BINARY_DIR}/seeds
          ${PROJECT_SOURCE_DIR}
  COMMAND ${CMAKE_COMMAND} -E touch ${_seed_stamp}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${PROJECT_SOURCE_DIR}/tests/data/make_golden.py
          ${PROJECT_SOURCE_DIR}/config/staffd.textproto
  COMMENT "Writing the fuzz seed corpus into ${CMAKE_CURRENT_BINARY_DIR}/seeds")
add_custom_target(fuzz_seeds ALL DEPENDS ${_seed_stamp})
# Everything a fuzz run needs: `ninja -C build-fuzz staff_fuzz`.
add_custom_target(staff_fuzz DEPENDS fuzz_packet_decoder fuzz_raw_file_reader fuzz_daemon_config fuzz_ingest
                                     fuzz_seeds)
