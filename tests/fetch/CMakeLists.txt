sabat_add_test(test_fetch test_fetch.cpp)
# `sabat fetch` against a local mirror (127.0.0.1) of the providers' layouts.
add_test(NAME fetch_mirror COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_fetch.py)
set_tests_properties(fetch_mirror PROPERTIES
  ENVIRONMENT "SABAT_BINARY=$<TARGET_FILE:sabat_cli>"
  LABELS script
  TIMEOUT 600)
