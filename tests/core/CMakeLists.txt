file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
teletune_test(test_core SOURCES ${_src} LIBS teletune::core)
