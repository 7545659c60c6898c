# The teletune Python module: python/teletune (pure Python: keyword arguments -> the CLI's
# options, errors, Dask sharding) over two native parts (src/inprocess.hpp):
#   teletune._core         what `import teletune` loads, light like the lean executable: the light
#                          commands in-process (cli_run.cpp over commands_lean.cpp's command set,
#                          plotting through the lazy shim, never reached: a --plot goes to _commands)
#   teletune._commands     every command (teletune_cli, as the CLI's plug-in teletune-commands.so)
#   teletune._controllers  the runtime controllers (control_io)
# The last two are imported on the first call that needs them.
# Built into <build>/python/teletune (PYTHONPATH=<build>/python), installed under the Python site
# path relative to the prefix. Each exports its PyInit_ only (python/src/module.map): their two
# copies of the teletune libraries never bind to each other.
set(_app ${PROJECT_SOURCE_DIR}/apps/teletune)
pybind11_add_module(teletune_python MODULE NO_EXTRAS  # NO_EXTRAS: no LTO (CI time)
  src/module.cpp ${_app}/cli_run.cpp ${_app}/commands_lean.cpp ${_app}/command_table.cpp
  ${_app}/plugin_loader.cpp ${_app}/log_options.cpp)
set_target_properties(teletune_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/teletune)
target_compile_definitions(teletune_python PRIVATE TELETUNE_PLUGIN_RELDIR="${TELETUNE_PLUGIN_RELDIR}")
target_link_libraries(teletune_python PRIVATE teletune_cli_base teletune_plot_lazy nlohmann_json::nlohmann_json
                      fmt::fmt ${CMAKE_DL_LIBS})
pybind11_add_module(teletune_python_commands MODULE NO_EXTRAS src/commands.cpp)
set_target_properties(teletune_python_commands PROPERTIES OUTPUT_NAME _commands
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/teletune)
target_link_libraries(teletune_python_commands PRIVATE teletune_cli)
pybind11_add_module(teletune_python_controllers MODULE NO_EXTRAS src/controllers.cpp)
set_target_properties(teletune_python_controllers PROPERTIES OUTPUT_NAME _controllers
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/teletune)
target_link_libraries(teletune_python_controllers PRIVATE teletune::control_io fmt::fmt)
foreach(_t teletune_python teletune_python_commands teletune_python_controllers)
  target_link_options(${_t} PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/module.map -Wl,--as-needed)
  set_property(TARGET ${_t} APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/module.map)
  teletune_warnings(${_t})
endforeach()
file(GLOB _py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/teletune/*.py)
set(_py_out "")
foreach(_f ${_py})
  get_filename_component(_n ${_f} NAME)
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/teletune/${_n}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_f} ${CMAKE_BINARY_DIR}/python/teletune/${_n}
    DEPENDS ${_f} VERBATIM)
  list(APPEND _py_out ${CMAKE_BINARY_DIR}/python/teletune/${_n})
endforeach()
add_custom_target(teletune_python_files ALL DEPENDS ${_py_out})
add_dependencies(teletune_python teletune_python_files teletune_python_commands teletune_python_controllers)

# <prefix>/lib/python3/dist-packages on Debian (the interpreter's platlib relative to its prefix;
# with prefix /usr on /usr/bin/python3's path).
if(NOT DEFINED TELETUNE_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c
    "import sysconfig; s = 'deb_system' if 'deb_system' in sysconfig.get_scheme_names() else None; print(sysconfig.get_path('platlib', s, vars={'platbase': '', 'base': ''}).lstrip('/'))"
    OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(TELETUNE_PYTHON_INSTALL_DIR ${_site} CACHE STRING "Install folder of the Python module, relative to the prefix")
endif()
install(TARGETS teletune_python teletune_python_commands teletune_python_controllers LIBRARY DESTINATION ${TELETUNE_PYTHON_INSTALL_DIR}/teletune)
install(FILES ${_py} DESTINATION ${TELETUNE_PYTHON_INSTALL_DIR}/teletune)
