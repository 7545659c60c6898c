# The installed CMake package (lib/cmake/teletune) and pkg-config files (lib/pkgconfig), from the
# components teletune_library() recorded. Included once, after every library is defined.
include(CMakePackageConfigHelpers)

get_property(_teletune_components GLOBAL PROPERTY TELETUNE_COMPONENTS)

# Transitive teletune dependencies of component <c> (not including <c>).
function(_teletune_closure c out)
  set(_acc "")
  get_property(_libs GLOBAL PROPERTY TELETUNE_COMPONENT_${c}_LIBS)
  foreach(_l ${_libs})
    _teletune_closure(${_l} _sub)
    list(APPEND _acc ${_l} ${_sub})
  endforeach()
  list(REMOVE_DUPLICATES _acc)
  set(${out} "${_acc}" PARENT_SCOPE)
endfunction()

# Dependency order: a component after everything it links.
set(_teletune_order "")
set(_pending ${_teletune_components})
while(_pending)
  set(_progress FALSE)
  foreach(_c ${_pending})
    get_property(_libs GLOBAL PROPERTY TELETUNE_COMPONENT_${_c}_LIBS)
    set(_ready TRUE)
    foreach(_l ${_libs})
      if(NOT _l IN_LIST _teletune_order)
        set(_ready FALSE)
      endif()
    endforeach()
    if(_ready)
      list(APPEND _teletune_order ${_c})
      list(REMOVE_ITEM _pending ${_c})
      set(_progress TRUE)
    endif()
  endforeach()
  if(NOT _progress)
    message(FATAL_ERROR "teletune: dependency cycle among components ${_pending}")
  endif()
endwhile()

set(TELETUNE_PACKAGE_COMPONENT_DATA "set(_teletune_order ${_teletune_order})\n")
foreach(_c ${_teletune_order})
  _teletune_closure(${_c} _cl)
  get_property(_pkgs GLOBAL PROPERTY TELETUNE_COMPONENT_${_c}_PKGS)
  set(_q "")
  foreach(_p ${_pkgs})
    string(APPEND _q " \"${_p}\"")
  endforeach()
  string(APPEND TELETUNE_PACKAGE_COMPONENT_DATA
    "set(_teletune_${_c}_closure ${_cl})\nset(_teletune_${_c}_packages${_q})\n")
endforeach()

set(TELETUNE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/teletune)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/teletuneConfig.cmake.in
  ${PROJECT_BINARY_DIR}/package/teletuneConfig.cmake INSTALL_DESTINATION ${TELETUNE_CMAKE_DIR})
# 0.x: minor versions may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/package/teletuneConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/package/teletuneConfig.cmake
              ${PROJECT_BINARY_DIR}/package/teletuneConfigVersion.cmake
        DESTINATION ${TELETUNE_CMAKE_DIR})

# pkg-config: teletune-<component>.pc, relocatable (paths relative to the .pc file).
set(_pcdir ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
file(RELATIVE_PATH _pc_to_prefix /${_pcdir} /)
string(REGEX REPLACE "/$" "" _pc_to_prefix "${_pc_to_prefix}")
foreach(_c ${_teletune_order})
  get_property(_libs GLOBAL PROPERTY TELETUNE_COMPONENT_${_c}_LIBS)
  get_property(_req GLOBAL PROPERTY TELETUNE_COMPONENT_${_c}_PC)
  get_property(_reqp GLOBAL PROPERTY TELETUNE_COMPONENT_${_c}_PC_PRIVATE)
  get_property(_pclibs GLOBAL PROPERTY TELETUNE_COMPONENT_${_c}_PC_LIBS)
  get_property(_pclibsp GLOBAL PROPERTY TELETUNE_COMPONENT_${_c}_PC_LIBS_PRIVATE)
  get_target_property(_type teletune_${_c} TYPE)
  set(_requires "")
  foreach(_l ${_libs})
    list(APPEND _requires teletune-${_l})
  endforeach()
  list(APPEND _requires ${_req})
  list(JOIN _requires ", " _requires)
  list(JOIN _reqp ", " _reqp)
  list(JOIN _pclibs " " _pclibs)
  list(JOIN _pclibsp " " _pclibsp)
  set(_libflag "")
  if(NOT _type STREQUAL "INTERFACE_LIBRARY")
    set(_libflag "-lteletune_${_c}")
  endif()
  file(WRITE ${PROJECT_BINARY_DIR}/package/teletune-${_c}.pc
"prefix=\${pcfiledir}/${_pc_to_prefix}
libdir=\${prefix}/${CMAKE_INSTALL_LIBDIR}
includedir=\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}

Name: teletune-${_c}
Description: teletune ${_c} library (bilateral teleoperation analysis and control)
Version: ${PROJECT_VERSION}
Requires: ${_requires}
Requires.private: ${_reqp}
Cflags: -I\${includedir}
Libs: -L\${libdir} ${_libflag} ${_pclibs}
Libs.private: ${_pclibsp}
")
  install(FILES ${PROJECT_BINARY_DIR}/package/teletune-${_c}.pc DESTINATION ${_pcdir})
endforeach()

# Debian package (cpack -G DEB in the build tree): the CLI, the libraries, headers, CMake package
# and pkg-config files under /usr. The CLI's run-time dependencies come from dpkg-shlibdeps
# (package dpkg-dev); building against the libraries needs the -dev packages recommended below.
set(CPACK_PACKAGE_NAME teletune)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "teletune maintainers <teletune@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Bilateral teleoperation analysis and tuning: CLI, runtime controllers and libraries")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # teletune_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
    "libeigen3-dev, nlohmann-json3-dev, libfmt-dev, libssl-dev, libmatio-dev, libboost-dev, pkg-config")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libceres-dev, libfftw3-dev, libnlopt-cxx-dev, libplplot-dev, liborocos-kdl-dev")
set(CPACK_GENERATOR DEB)
include(CPack)
