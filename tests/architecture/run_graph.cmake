# ctest: configures the source tree afresh in BIN (no tests, no benchmarks: only the libraries and
# executables matter) with --graphviz, then checks the graph with check_layers.py, and that the
# dependency list of docs/architecture.md is the graph's.
file(REMOVE_RECURSE ${BIN})
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${BIN} -G Ninja -DSTAFF_TESTS=OFF -DSTAFF_BENCH=OFF
                        --graphviz=${BIN}/graph.dot
                OUTPUT_QUIET ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configure for the graph failed:\n${err}")
endif()
execute_process(COMMAND ${PYTHON} ${SRC}/tests/architecture/check_layers.py ${BIN}/graph.dot
                        ${SRC}/docs/architecture.md RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the library layering does not hold (lines above)")
endif()
