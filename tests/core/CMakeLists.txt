staff_add_test(core_tests SOURCES Sha256_test.cpp Time_test.cpp Vec3_test.cpp DEPS staff::core LABELS core)
