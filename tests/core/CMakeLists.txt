file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
teletune_test(test_core SOURCES ${_src} LIBS teletune::core PkgConfig::MATIO)
# test_mat_log.cpp writes its .mat fixtures with matio's write API: matio is private to
# teletune_core, so the test links it itself.
