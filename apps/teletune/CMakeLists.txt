# The one CLI: git-style subcommands, each a thin layer over the libraries.
# teletune_cli: the command set (every source but entry.cpp), callable in-process through
# cli_run.hpp (the Python module); the executable is entry.cpp (main()) on top of it.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM _src ${CMAKE_CURRENT_SOURCE_DIR}/entry.cpp)
add_library(teletune_cli STATIC ${_src})
set_target_properties(teletune_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the Python module
target_include_directories(teletune_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teletune_cli PUBLIC teletune::core CLI11::CLI11 fmt::fmt Threads::Threads)
foreach(_lib plot network tuning ident control control_io sim haptic)
  if(TARGET teletune_${_lib})
    target_link_libraries(teletune_cli PUBLIC teletune::${_lib})
    string(TOUPPER ${_lib} _LIB)
    target_compile_definitions(teletune_cli PRIVATE TELETUNE_HAVE_${_LIB}=1)
  endif()
endforeach()
teletune_warnings(teletune_cli)
add_executable(teletune entry.cpp)
target_link_libraries(teletune PRIVATE teletune_cli)
teletune_warnings(teletune)
install(TARGETS teletune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
