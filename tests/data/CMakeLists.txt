# The demo's sample stream (make_sample_stream.cpp) and an end-to-end test of `staff decode` on it.
add_executable(staff_make_sample_stream make_sample_stream.cpp)
target_link_libraries(staff_make_sample_stream PRIVATE staff::telemetry staff_warnings)

add_test(NAME decode_sample_stream
  COMMAND ${CMAKE_COMMAND} -DGENERATOR=$<TARGET_FILE:staff_make_sample_stream> -DSTAFF=$<TARGET_FILE:staff>
          -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/decode_sample_stream
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_sample_stream.cmake)
set_tests_properties(decode_sample_stream PROPERTIES LABELS cli)
