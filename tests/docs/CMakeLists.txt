# The runnable blocks of the documents, run exactly as printed (tests/docs/run_doc_blocks.py: the
# "<!-- runnable: NAME -->" convention): docs/quickstart.md and docs/operations.md whole, the
# recipes of docs/products.md.
find_program(STAFF_DEBIAN_PYTHON3_DOCS python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(STAFF_DEBIAN_PYTHON3_DOCS)
  set(_runner ${STAFF_DEBIAN_PYTHON3_DOCS} ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_blocks.py --source ${PROJECT_SOURCE_DIR}
              --build ${PROJECT_BINARY_DIR})
  # Every runnable block of docs/quickstart.md (the live run, the replay beside it, netCDF and
  # xarray) and of docs/operations.md (issue 16 item 8), and docs/products.md's Python recipes.
  add_test(NAME docs_quickstart COMMAND ${_runner} ${PROJECT_SOURCE_DIR}/docs/quickstart.md)
  add_test(NAME docs_operations COMMAND ${_runner} ${PROJECT_SOURCE_DIR}/docs/operations.md)
  add_test(NAME docs_products_recipes COMMAND ${_runner} ${PROJECT_SOURCE_DIR}/docs/products.md)
  set_tests_properties(docs_operations PROPERTIES LABELS docs TIMEOUT 300)
  set_tests_properties(docs_quickstart docs_products_recipes PROPERTIES LABELS "docs;products" TIMEOUT 300)
else()
  foreach(_t docs_quickstart docs_operations docs_products_recipes)
    add_test(NAME ${_t} COMMAND sh -c "echo 'SKIP: /usr/bin/python3 not found'; exit 77")
    set_tests_properties(${_t} PROPERTIES SKIP_RETURN_CODE 77 LABELS docs)
  endforeach()
endif()
