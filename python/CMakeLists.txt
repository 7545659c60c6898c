# The teletune Python module: python/teletune (pure Python: keyword arguments -> the CLI's
# options, errors, Dask sharding) over teletune._core (pybind11: the CLI's command set in-process,
# apps/teletune/cli_run.hpp, and the runtime controllers). Built into <build>/python/teletune
# (PYTHONPATH=<build>/python), installed under the Python site path relative to the prefix.
pybind11_add_module(teletune_python MODULE NO_EXTRAS src/module.cpp)  # NO_EXTRAS: no LTO (CI time)
set_target_properties(teletune_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/teletune)
target_link_libraries(teletune_python PRIVATE teletune_cli teletune::control_io nlohmann_json::nlohmann_json fmt::fmt)
teletune_warnings(teletune_python)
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
add_dependencies(teletune_python teletune_python_files)

# <prefix>/lib/python3/dist-packages on Debian (the interpreter's platlib relative to its prefix;
# with prefix /usr on /usr/bin/python3's path).
if(NOT DEFINED TELETUNE_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c
    "import sysconfig; s = 'deb_system' if 'deb_system' in sysconfig.get_scheme_names() else None; print(sysconfig.get_path('platlib', s, vars={'platbase': '', 'base': ''}).lstrip('/'))"
    OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(TELETUNE_PYTHON_INSTALL_DIR ${_site} CACHE STRING "Install folder of the Python module, relative to the prefix")
endif()
install(TARGETS teletune_python LIBRARY DESTINATION ${TELETUNE_PYTHON_INSTALL_DIR}/teletune)
install(FILES ${_py} DESTINATION ${TELETUNE_PYTHON_INSTALL_DIR}/teletune)
