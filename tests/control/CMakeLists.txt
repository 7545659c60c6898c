file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(_src)
  teletune_test(test_control SOURCES ${_src} LIBS teletune::control NLopt::nlopt)
endif()
