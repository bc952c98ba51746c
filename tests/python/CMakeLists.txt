# The Python module sabat (src/python, docs/python.md) from a notebook-like
# script, against the sabat executable. Only when the module is built.
if(TARGET sabat_python)
  add_test(NAME python_module COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_module.py)
  set_tests_properties(python_module PROPERTIES
    ENVIRONMENT "PYTHONPATH=${SABAT_PYTHON_DIR};SABAT_BINARY=$<TARGET_FILE:sabat_cli>"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    TIMEOUT 300)
endif()
