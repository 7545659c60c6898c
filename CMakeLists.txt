cmake_minimum_required(VERSION 3.25)
project(teletune VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TELETUNE_BUILD_TESTS "Build unit and integration tests" ON)
option(TELETUNE_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(TELETUNE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TeletuneHelpers)

if(TELETUNE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(Ceres REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# Rigid-body dynamics of the generic N-DOF serial arm (lib/sim, private: kept out of public headers).
find_package(orocos_kdl REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# PLplot (cairo driver for PNG/SVG); its CMake config references Tcl files Debian does not ship.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
# MATLAB .mat logs (MAT5 and 7.3/HDF5) read by lib/core's CsvReader (private to lib/core).
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

# Version and git revision, baked in at configure time.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  OUTPUT_VARIABLE TELETUNE_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET RESULT_VARIABLE _git_rc)
if(NOT _git_rc EQUAL 0 OR TELETUNE_GIT_REVISION STREQUAL "")
  set(TELETUNE_GIT_REVISION "unknown")
endif()

add_subdirectory(lib)
add_subdirectory(apps)
# The Python module (python/): on by default when pybind11 and the Python 3 headers are found.
# The system interpreter (Debian's, with python3-numpy and python3-distributed) unless told otherwise.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 interpreter of the teletune module")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  option(TELETUNE_BUILD_PYTHON "Build the teletune Python module (pybind11)" ON)
else()
  option(TELETUNE_BUILD_PYTHON "Build the teletune Python module (pybind11)" OFF)
endif()
if(TELETUNE_BUILD_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(examples)
include(TeletunePackage)  # install: CMake package, pkg-config files

if(TELETUNE_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
