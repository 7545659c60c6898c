# Warnings are errors for the project's own code.
function(teletune_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
endfunction()

# teletune_library(<name> [HEADER_ONLY] DEPS <deps...>)
# Builds lib/<name>/src/*.cpp into target teletune_<name> with alias teletune::<name>;
# public headers live in lib/<name>/include/teletune/<name>/.
function(teletune_library name)
  cmake_parse_arguments(TL "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  if(NOT _src)  # header-only so far
    add_library(teletune_${name} INTERFACE)
    add_library(teletune::${name} ALIAS teletune_${name})
    target_include_directories(teletune_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(teletune_${name} INTERFACE ${TL_DEPS})
    return()
  endif()
  add_library(teletune_${name} STATIC ${_src})
  add_library(teletune::${name} ALIAS teletune_${name})
  target_include_directories(teletune_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                              PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(teletune_${name} PUBLIC ${TL_DEPS} PRIVATE ${TL_PRIVATE_DEPS})
  teletune_warnings(teletune_${name})
endfunction()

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
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
