sabat_add_test(test_physics test_properties.cpp test_geometry.cpp test_drag.cpp test_solar.cpp
               test_thermal.cpp test_cbrt.cpp test_atan2.cpp)
