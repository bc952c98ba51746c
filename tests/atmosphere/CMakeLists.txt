sabat_add_test(test_atmosphere test_us76.cpp test_readers.cpp test_profile.cpp test_hostile.cpp
                               test_blend.cpp test_grid.cpp test_grid_window.cpp)
