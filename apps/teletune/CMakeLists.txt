# The CLI, in parts (issue 17, fast start: `teletune --version` and the light commands load none of
# Ceres, NLopt, FFTW, KDL, PLplot, matio/HDF5):
#   teletune_cli_base   objects: the command-line driver (cli_app.cpp: parsing, errors, suggestions) and
#                       the light commands (stability transparency passivity sweep margin: lib/network)
#   teletune            the lean executable: main.cpp, teletune_cli_base, stand-ins for the other commands
#                       (command_table.cpp) and plotting through the lazy shim (lib/plot/src/lazy)
#   teletune_cli        static, teletune::cli: every command (teletune_cli_base's objects and all other
#                       sources here, one archive: the driver calls register_commands() of
#                       commands_all.cpp), for in-process callers (the Python module) and the plug-in
#   teletune_commands   the plug-in teletune-commands.so: teletune_cli behind one C entry point
#                       (plugin_entry.cpp), loaded by the executable for a command of the table
set(_here ${CMAKE_CURRENT_SOURCE_DIR})
set(_base_src ${_here}/cli_app.cpp ${_here}/cmd_network.cpp ${_here}/cmd_margin.cpp ${_here}/system_options.cpp)
set(_exe_src ${_here}/main.cpp ${_here}/commands_lean.cpp ${_here}/command_table.cpp ${_here}/plugin_loader.cpp)
set(_plugin_src ${_here}/plugin_entry.cpp)
file(GLOB _cli_src CONFIGURE_DEPENDS ${_here}/*.cpp)
list(REMOVE_ITEM _cli_src ${_base_src} ${_exe_src} ${_plugin_src})

add_library(teletune_cli_base OBJECT ${_base_src})
target_include_directories(teletune_cli_base PUBLIC ${_here} ${PROJECT_SOURCE_DIR}/lib/plot/include)
target_link_libraries(teletune_cli_base PUBLIC teletune::core teletune::network CLI11::CLI11 fmt::fmt Threads::Threads)
set_target_properties(teletune_cli_base PROPERTIES POSITION_INDEPENDENT_CODE ON)
teletune_warnings(teletune_cli_base)

add_library(teletune_cli STATIC ${_cli_src})
add_library(teletune::cli ALIAS teletune_cli)
target_link_libraries(teletune_cli PUBLIC teletune_cli_base)
foreach(_lib plot network tuning ident control control_io sim haptic)
  if(TARGET teletune_${_lib})
    target_link_libraries(teletune_cli PUBLIC teletune::${_lib})
  endif()
endforeach()
set_target_properties(teletune_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)
teletune_warnings(teletune_cli)

add_library(teletune_commands MODULE ${_plugin_src})
target_link_libraries(teletune_commands PRIVATE teletune_cli)
target_link_options(teletune_commands PRIVATE -Wl,--version-script=${_here}/plugin.map)
set_target_properties(teletune_commands PROPERTIES PREFIX "" OUTPUT_NAME teletune-commands
  LIBRARY_OUTPUT_DIRECTORY ${TELETUNE_PLUGIN_BUILD_DIR} LINK_DEPENDS ${_here}/plugin.map)
teletune_warnings(teletune_commands)

add_executable(teletune ${_exe_src})
# --as-needed: no library the lean executable does not call is loaded at start-up.
target_link_libraries(teletune PRIVATE teletune_cli_base teletune_plot_lazy ${CMAKE_DL_LIBS})
target_link_options(teletune PRIVATE -Wl,--as-needed)
target_compile_definitions(teletune PRIVATE TELETUNE_PLUGIN_RELDIR="${TELETUNE_PLUGIN_RELDIR}")
# Exports its symbols: the plotting plug-in binds to this executable's lib/core.
set_target_properties(teletune PROPERTIES ENABLE_EXPORTS ON)
# Building teletune builds its plug-ins (the CLI tests run the executable only).
add_dependencies(teletune teletune_commands teletune_plot_backend)
teletune_warnings(teletune)
install(TARGETS teletune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS teletune_commands LIBRARY DESTINATION ${TELETUNE_PLUGIN_INSTALL_DIR})
