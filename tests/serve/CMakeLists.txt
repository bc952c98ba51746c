# `sabat serve` (docs/serve.md): the Tawhiri module (GoogleTest), the HTTP
# API against a running server, a bounded load test and the page in
# headless Chromium (Python, urllib; skipped, exit 77, without chromium).
sabat_add_test(test_serve test_tawhiri.cpp test_cancel.cpp)
target_link_libraries(test_serve PRIVATE sabat::serve)

foreach(t api load browser)
  add_test(NAME Serve.${t}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_serve_${t}.py
                   $<TARGET_FILE:sabat_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(Serve.${t} PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)
endforeach()
set_tests_properties(Serve.browser PROPERTIES LABELS script)
