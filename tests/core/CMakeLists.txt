sabat_add_test(test_core test_time.cpp)
