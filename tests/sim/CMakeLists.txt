# One test executable per file, so a test file being written does not block the others.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(_f ${_src})
  get_filename_component(_n ${_f} NAME_WE)
  string(REGEX REPLACE "^test_" "" _name ${_n})
  teletune_test(sim_${_name} SOURCES ${_f} LIBS teletune::sim)
endforeach()
