sabat_add_test(test_ensemble test_rng.cpp test_statistics.cpp test_config.cpp test_runner.cpp
                            test_scratch.cpp test_run_buffer.cpp test_accuracy.cpp test_catalog.cpp
                            test_spread_split.cpp test_grid_weather.cpp test_drag_sampling.cpp
                            test_statistics_mcse.cpp test_targets.cpp test_sobol.cpp
                            test_datasets.cpp)
sabat_add_test(test_sampling_bounds test_sampling_bounds.cpp)
sabat_add_test(test_sensitivity test_sensitivity.cpp)
