include(GNUInstallDirs)

# Warnings are errors for the project's own code.
function(teletune_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
endfunction()

# Dependencies of each installed component, recorded for the CMake package (teletuneConfig.cmake
# finds exactly these for the components asked for) and for the pkg-config files.
#   TELETUNE_COMPONENTS            every library, in dependency order
#   TELETUNE_COMPONENT_<n>_LIBS    teletune libraries <n> links (by component name)
#   TELETUNE_COMPONENT_<n>_PKGS    external packages: find_dependency() arguments, ';'-free ('|')
#   TELETUNE_COMPONENT_<n>_PC      pkg-config modules for Requires / Requires.private
set_property(GLOBAL PROPERTY TELETUNE_COMPONENTS "")

# teletune_library(<name> DEPS <deps...> [PRIVATE_DEPS <deps...>] [BUILD_ONLY_DEPS <deps...>]
#                  [PACKAGES <spec>...] [PRIVATE_PACKAGES <spec>...]
#                  [PC_REQUIRES <module>...] [PC_REQUIRES_PRIVATE <module>...]
#                  [PC_LIBS <flags>...] [PC_LIBS_PRIVATE <flags>...])
# Builds lib/<name>/src/*.cpp into target teletune_<name> with alias teletune::<name>;
# public headers live in lib/<name>/include/teletune/<name>/. Installed as component <name> of the
# CMake package (teletune::<name>) and as teletune-<name>.pc (cmake/TeletunePackage.cmake).
# PACKAGES: what a consumer must find for the public dependencies, one find_dependency() argument
# string each ("Eigen3 3.4 NO_MODULE", or "PKGCONFIG <PREFIX> <module>" for a PkgConfig:: target);
# PRIVATE_PACKAGES: the same for PRIVATE_DEPS, needed by consumers only of a static library.
# BUILD_ONLY_DEPS: private header-only dependencies (Boost::headers), not in the installed link
# interface.
function(teletune_library name)
  cmake_parse_arguments(TL "" ""
    "DEPS;PRIVATE_DEPS;BUILD_ONLY_DEPS;PACKAGES;PRIVATE_PACKAGES;PC_REQUIRES;PC_REQUIRES_PRIVATE;PC_LIBS;PC_LIBS_PRIVATE" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  set(_libs "")
  foreach(_d ${TL_DEPS})
    if(_d MATCHES "^teletune::(.*)$")
      list(APPEND _libs ${CMAKE_MATCH_1})
    endif()
  endforeach()
  set_property(GLOBAL APPEND PROPERTY TELETUNE_COMPONENTS ${name})
  set_property(GLOBAL PROPERTY TELETUNE_COMPONENT_${name}_LIBS "${_libs}")
  set(_pkgs ${TL_PACKAGES})
  if(NOT BUILD_SHARED_LIBS)  # a static library's consumers link its private dependencies too
    list(APPEND _pkgs ${TL_PRIVATE_PACKAGES})
  endif()
  set_property(GLOBAL PROPERTY TELETUNE_COMPONENT_${name}_PKGS "${_pkgs}")
  set_property(GLOBAL PROPERTY TELETUNE_COMPONENT_${name}_PC_LIBS "${TL_PC_LIBS}")
  set_property(GLOBAL PROPERTY TELETUNE_COMPONENT_${name}_PC "${TL_PC_REQUIRES}")
  set_property(GLOBAL PROPERTY TELETUNE_COMPONENT_${name}_PC_PRIVATE "${TL_PC_REQUIRES_PRIVATE}")
  set_property(GLOBAL PROPERTY TELETUNE_COMPONENT_${name}_PC_LIBS_PRIVATE "${TL_PC_LIBS_PRIVATE}")
  if(NOT _src)  # header-only so far
    add_library(teletune_${name} INTERFACE)
    add_library(teletune::${name} ALIAS teletune_${name})
    target_include_directories(teletune_${name} INTERFACE
      $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(teletune_${name} INTERFACE ${TL_DEPS})
    target_compile_features(teletune_${name} INTERFACE cxx_std_20)
  else()
    # STATIC unless BUILD_SHARED_LIBS=ON.
    add_library(teletune_${name} ${_src})
    add_library(teletune::${name} ALIAS teletune_${name})
    target_include_directories(teletune_${name}
      PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    set(_bo "")
    foreach(_d ${TL_BUILD_ONLY_DEPS})
      list(APPEND _bo $<BUILD_INTERFACE:${_d}>)
    endforeach()
    target_link_libraries(teletune_${name} PUBLIC ${TL_DEPS} PRIVATE ${TL_PRIVATE_DEPS} ${_bo})
    target_compile_features(teletune_${name} PUBLIC cxx_std_20)  # the headers are C++20
    # Static by default, and position-independent so that a user can link it into a shared
    # object (a ROS controller plug-in). 0.x: the ABI may change with every minor version, so a
    # shared build's SONAME carries major.minor (libteletune_control.so.0.1).
    set_target_properties(teletune_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON
      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
    teletune_warnings(teletune_${name})
  endif()
  set_target_properties(teletune_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS teletune_${name} EXPORT teletune-${name}-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT teletune-${name}-targets NAMESPACE teletune::
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/teletune)
endfunction()

# Extra compile options of the test executables only (not the libraries or the CLI they test):
# CI's sanitizer build compiles the tests at -O1, the code under test at -O2 (.ci/run).
set(TELETUNE_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options for the GoogleTest executables")

# teletune_test(<name> SOURCES... LIBS...): one GoogleTest executable, tests discovered by ctest.
function(teletune_test name)
  cmake_parse_arguments(TT "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${TT_SOURCES})
  target_link_libraries(${name} PRIVATE ${TT_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    TELETUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TELETUNE_BINARY_DIR="${PROJECT_BINARY_DIR}"
    TELETUNE_REFERENCE_DIR="${PROJECT_SOURCE_DIR}/tests/reference")
  teletune_warnings(${name})
  target_compile_options(${name} PRIVATE ${TELETUNE_TEST_COMPILE_OPTIONS})
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# Issue 17, fast start: the CLI's plug-ins (the commands, plotting) live in <libdir>/teletune and
# are found relative to the executable: TELETUNE_PLUGIN_RELDIR is that folder relative to the
# binary folder (../lib/teletune), the same in the build tree (bin/ and lib/teletune/ under the
# build folder), the install tree and the .deb.
set(TELETUNE_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/teletune)
file(RELATIVE_PATH TELETUNE_PLUGIN_RELDIR /prefix/${CMAKE_INSTALL_BINDIR} /prefix/${TELETUNE_PLUGIN_INSTALL_DIR})
cmake_path(ABSOLUTE_PATH TELETUNE_PLUGIN_RELDIR BASE_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} NORMALIZE
           OUTPUT_VARIABLE TELETUNE_PLUGIN_BUILD_DIR)
