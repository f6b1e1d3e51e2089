staff_add_test(core_tests SOURCES Time_test.cpp Vec3_test.cpp DEPS staff::core LABELS core)
