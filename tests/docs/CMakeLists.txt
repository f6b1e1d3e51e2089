# The runnable blocks of the documents, run exactly as printed (tests/docs/run_doc_blocks.py: the
# "<!-- runnable: NAME -->" convention). A later issue extends the list to every runnable block of
# docs/quickstart.md and docs/operations.md.
find_program(STAFF_DEBIAN_PYTHON3_DOCS python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(STAFF_DEBIAN_PYTHON3_DOCS)
  set(_runner ${STAFF_DEBIAN_PYTHON3_DOCS} ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_blocks.py --source ${PROJECT_SOURCE_DIR}
              --build ${PROJECT_BINARY_DIR})
  # docs/quickstart.md, "Calibrate a file to netCDF and open it in xarray".
  add_test(NAME docs_quickstart_netcdf COMMAND ${_runner} --only quickstart-netcdf --only quickstart-xarray
                                               ${PROJECT_SOURCE_DIR}/docs/quickstart.md)
  # docs/products.md: the Python recipes (xarray on netCDF across a leap second, the CDF reader).
  add_test(NAME docs_products_recipes COMMAND ${_runner} ${PROJECT_SOURCE_DIR}/docs/products.md)
  set_tests_properties(docs_quickstart_netcdf docs_products_recipes PROPERTIES LABELS "docs;products" TIMEOUT 300)
else()
  foreach(_t docs_quickstart_netcdf docs_products_recipes)
    add_test(NAME ${_t} COMMAND sh -c "echo 'SKIP: /usr/bin/python3 not found'; exit 77")
    set_tests_properties(${_t} PROPERTIES SKIP_RETURN_CODE 77 LABELS docs)
  endforeach()
endif()
