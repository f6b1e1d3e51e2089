# End-to-end check of `staff decode` (cmake -P): generate the sample stream, decode it, and compare
# the JSON summary and the CSV with what the generator says it put in.
# Inputs: -DGENERATOR=<staff_make_sample_stream> -DSTAFF=<staff> -DWORKDIR=<scratch directory>
file(REMOVE_RECURSE ${WORKDIR})
file(MAKE_DIRECTORY ${WORKDIR})
execute_process(COMMAND ${GENERATOR} ${WORKDIR}/sample.dwp ${WORKDIR}/expected.json
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "generator failed: ${rc}")
endif()
execute_process(COMMAND ${STAFF} decode ${WORKDIR}/sample.dwp
                OUTPUT_FILE ${WORKDIR}/decoded.csv ERROR_FILE ${WORKDIR}/summary.json
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "staff decode exited with ${rc}")
endif()
file(READ ${WORKDIR}/expected.json expected)
file(READ ${WORKDIR}/summary.json summary)
message(STATUS "summary: ${summary}")

set(failures 0)
foreach(path bytes packets "accepted science" "accepted sun_pulse" "accepted attitude"
        rejected_total segments gaps missing_samples samples skipped_bytes)
  string(REPLACE " " ";" keys "${path}")
  string(JSON want GET "${expected}" ${keys})
  string(JSON got GET "${summary}" ${keys})
  if(NOT want STREQUAL got)
    message(SEND_ERROR "${path}: expected ${want}, staff decode says ${got}")
    math(EXPR failures "${failures} + 1")
  endif()
endforeach()

# The CSV: a header, then one row per sample; flagged rows are those the encoder clamped or saturated.
file(STRINGS ${WORKDIR}/decoded.csv rows)
list(POP_FRONT rows header)
if(NOT header STREQUAL "apid,seq_count,sc,rate,compression,segment,tt2000_ns,x_count,y_count,z_count,flags")
  message(SEND_ERROR "unexpected CSV header: ${header}")
endif()
list(LENGTH rows nrows)
string(JSON want_rows GET "${expected}" samples)
if(NOT nrows EQUAL want_rows)
  message(SEND_ERROR "CSV has ${nrows} rows, expected ${want_rows}")
endif()
list(FILTER rows EXCLUDE REGEX ",0$")
list(LENGTH rows flagged)
string(JSON want_flagged GET "${expected}" flagged_rows)
if(NOT flagged EQUAL want_flagged OR flagged EQUAL 0)
  message(SEND_ERROR "CSV has ${flagged} flagged rows, expected ${want_flagged} (> 0)")
endif()
