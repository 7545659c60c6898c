# pytest files of the Python module, run by the interpreter the module was built for, against the
# build tree's module (PYTHONPATH) and CLI (TELETUNE_CLI: the tests compare with its output).
# Release tree only (the sanitizer and fuzz trees build without the module).
if(NOT TARGET teletune_python OR NOT CMAKE_BUILD_TYPE STREQUAL "Release")
  return()
endif()
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(_t ${_tests})
  get_filename_component(_n ${_t} NAME_WE)
  add_test(NAME python_${_n}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${_t}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_${_n} PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TELETUNE_CLI=$<TARGET_FILE:teletune>;TELETUNE_SOURCE_DIR=${CMAKE_SOURCE_DIR};OMP_NUM_THREADS=1")
endforeach()
