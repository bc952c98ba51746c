sabat_add_test(test_track test_telemetry.cpp test_tracker.cpp)
