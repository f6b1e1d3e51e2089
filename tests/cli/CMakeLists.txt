# The staff subcommands as processes (files, sockets on loopback): services/staff.
staff_add_test(cli_tests SOURCES Commands_test.cpp
  DEPS staff::net staff::journal staff_test_support cppzmq LABELS cli)
target_compile_definitions(cli_tests PRIVATE STAFF_CLI="$<TARGET_FILE:staff>")
add_dependencies(cli_tests staff)
