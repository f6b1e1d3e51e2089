# The layering of docs/architecture.md on the CMake target graph (cmake --graphviz): no library
# depends on a higher one; the numerics and staff_config link no ZeroMQ, prometheus-cpp or
# civetweb; the batch `staff` executable links none of them either.
find_program(STAFF_ARCH_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(STAFF_ARCH_PYTHON3)
  add_test(NAME architecture_layers
           COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBIN=${CMAKE_CURRENT_BINARY_DIR}/graph
                   -DPYTHON=${STAFF_ARCH_PYTHON3} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_graph.cmake)
  set_tests_properties(architecture_layers PROPERTIES LABELS architecture TIMEOUT 300)
endif()
