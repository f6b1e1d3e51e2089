# libFuzzer targets (STAFF_FUZZ=ON, clang) for the packet parser and the raw file reader, and their
# seed corpus, written into the build tree by make_seeds.py. deploy/dev.sh test runs them.
function(staff_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE staff::telemetry staff_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
staff_add_fuzzer(fuzz_packet_decoder)
staff_add_fuzzer(fuzz_raw_file_reader)

set(_seed_stamp ${CMAKE_CURRENT_BINARY_DIR}/seeds/.stamp)
add_custom_command(OUTPUT ${_seed_stamp}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${CMAKE_CURRENT_BINARY_DIR}/seeds
  COMMAND ${CMAKE_COMMAND} -E touch ${_seed_stamp}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${PROJECT_SOURCE_DIR}/tests/data/make_golden.py
  COMMENT "Writing the fuzz seed corpus into ${CMAKE_CURRENT_BINARY_DIR}/seeds")
add_custom_target(fuzz_seeds ALL DEPENDS ${_seed_stamp})
# Everything a fuzz run needs: `ninja -C build-fuzz staff_fuzz`.
add_custom_target(staff_fuzz DEPENDS fuzz_packet_decoder fuzz_raw_file_reader fuzz_seeds)
