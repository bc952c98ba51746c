# Python tests of sabat-plot and sabat export; they run the sabat binary on
# short flights and a small ensemble, then check the plotted data.
set(_plot_tests
  flight_plots:test_flight_plots.py
  ensemble_plots:test_ensemble_plots.py
  window_plots:test_window_plots.py
  terminate_plots:test_terminate_plots.py
  export:test_export.py
  schema:test_schema.py
  december_script:test_december_script.py)
foreach(entry ${_plot_tests})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 script)
  add_test(NAME plots_${name} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/${script})
  set_tests_properties(plots_${name} PROPERTIES
    ENVIRONMENT "SABAT_BINARY=$<TARGET_FILE:sabat_cli>;MPLBACKEND=Agg"
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    LABELS script
    TIMEOUT 300)
endforeach()
