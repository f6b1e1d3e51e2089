# Tests of src/products: the writers read back (netCDF-C for netCDF-4; Debian's jcdf, an independent
# CDF reader, for CDF), ProductSink, and `staff calibrate` end to end (formats equal bit for bit,
# ISTP attributes, the xarray recipe across a leap second).
staff_add_test(products_tests SOURCES ArchiveFile_test.cpp ProductSink_test.cpp
               DEPS staff::products staff::frames PkgConfig::NETCDF LABELS products)

add_executable(products_write_archive_sample write_archive_sample.cpp)
target_link_libraries(products_write_archive_sample PRIVATE staff::products staff_warnings)
target_include_directories(products_write_archive_sample PRIVATE ${PROJECT_SOURCE_DIR}/tests)

find_program(STAFF_JAVA java)
find_program(STAFF_JAVAC javac)
find_file(STAFF_JCDF_JAR jcdf.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(STAFF_JAVA AND STAFF_JAVAC AND STAFF_JCDF_JAR)
  # jcdf lists and reads back every variable and attribute of the writer's sample files, which
  # must print exactly the text of what was written (doubles as their bits).
  add_test(NAME products_cdf_jcdf
           COMMAND ${CMAKE_COMMAND} -DWRITER=$<TARGET_FILE:products_write_archive_sample> -DJAVA=${STAFF_JAVA}
                   -DJAVAC=${STAFF_JAVAC} -DJAR=${STAFF_JCDF_JAR} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}
                   -DDIR=${CMAKE_CURRENT_BINARY_DIR}/jcdf -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cdf_jcdf.cmake)
  set_tests_properties(products_cdf_jcdf PROPERTIES LABELS products TIMEOUT 120)
else()
  add_test(NAME products_cdf_jcdf COMMAND sh -c "echo 'SKIP: java, javac or /usr/share/java/jcdf.jar (libjcdf-java) missing'; exit 77")
  set_tests_properties(products_cdf_jcdf PROPERTIES SKIP_RETURN_CODE 77 LABELS products)
endif()

# `staff calibrate` to CSV, netCDF-4 and CDF across the 2016-12-31 leap second: equal samples bit
# for bit (CDF also through jcdf), compression changes nothing, ISTP attributes, UTC times.
find_program(STAFF_DEBIAN_PYTHON3_PRODUCTS python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(STAFF_DEBIAN_PYTHON3_PRODUCTS)
  set(_java_args "")
  if(STAFF_JAVA AND STAFF_JAVAC AND STAFF_JCDF_JAR)
    set(_java_args ${STAFF_JAVA} ${STAFF_JCDF_JAR} ${CMAKE_CURRENT_BINARY_DIR}/jcdf)
  endif()
  add_test(NAME products_calibrate_formats
           COMMAND ${STAFF_DEBIAN_PYTHON3_PRODUCTS} ${CMAKE_CURRENT_SOURCE_DIR}/check_products.py $<TARGET_FILE:staff>
                   ${CMAKE_CURRENT_BINARY_DIR}/formats ${_java_args})
  set_tests_properties(products_calibrate_formats PROPERTIES LABELS products TIMEOUT 300)
  if(_java_args)
    # CdfReadBack.class is compiled by products_cdf_jcdf (a fixture: ctest runs it first).
    set_tests_properties(products_cdf_jcdf PROPERTIES FIXTURES_SETUP jcdf_classes)
    set_tests_properties(products_calibrate_formats PROPERTIES FIXTURES_REQUIRED jcdf_classes)
  endif()
else()
  add_test(NAME products_calibrate_formats COMMAND sh -c "echo 'SKIP: /usr/bin/python3 not found'; exit 77")
  set_tests_properties(products_calibrate_formats PROPERTIES SKIP_RETURN_CODE 77 LABELS products)
endif()
