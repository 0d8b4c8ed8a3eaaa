clothmix_add_test(core_tests SOURCES error_test.cpp memory_test.cpp rng_test.cpp LIBS clothmix_core)
