# Source style, checked on the whole tree (docs/architecture.md, "Source style"):
#  - style_function_length: no function in src/ or services/ over 80 lines without a comment
#    saying why.
#  - style_format: every C++ file under src/, services/, tests/ as clang-format makes it.
#  - style_checks_selftest: both checkers find what they must on made-up sources, and only that.
find_program(STAFF_STYLE_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(STAFF_CLANG_FORMAT clang-format)
if(STAFF_STYLE_PYTHON3)
  add_test(NAME style_function_length
           COMMAND ${STAFF_STYLE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.py
                   ${PROJECT_SOURCE_DIR} --limit 80 --roots src services)
  add_test(NAME style_checks_selftest
           COMMAND ${STAFF_STYLE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/checks_selftest.py)
  set_tests_properties(style_function_length style_checks_selftest PROPERTIES LABELS style TIMEOUT 120)
  if(STAFF_CLANG_FORMAT)
    add_test(NAME style_format
             COMMAND ${STAFF_STYLE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_format.py
                     ${PROJECT_SOURCE_DIR} --clang-format ${STAFF_CLANG_FORMAT})
    set_tests_properties(style_format PROPERTIES LABELS style TIMEOUT 120)
    set_property(TEST style_checks_selftest PROPERTY ENVIRONMENT "STAFF_CLANG_FORMAT=${STAFF_CLANG_FORMAT}")
  else()
    message(WARNING "clang-format not found: the style_format test is not defined")
  endif()
endif()
