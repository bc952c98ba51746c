sabat_add_test(test_io test_export.cpp)
