# `sabat forecast` against the local mirror (127.0.0.1) of tests/fetch.
add_test(NAME forecast_mirror COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_forecast.py)
set_tests_properties(forecast_mirror PROPERTIES
  ENVIRONMENT "SABAT_BINARY=$<TARGET_FILE:sabat_cli>"
  LABELS script
  TIMEOUT 600)
