sabat_add_test(test_ensemble test_rng.cpp test_statistics.cpp)
