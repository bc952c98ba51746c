sabat_add_test(test_window test_risk.cpp test_geo.cpp test_window.cpp test_window_grid.cpp
               test_importance.cpp)
