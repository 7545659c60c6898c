# Out-of-tree consumer of an installed teletune (tests/install/test_install.sh): the in-tree
# examples/01_load_and_step.cpp (its path given as TELETUNE_EXAMPLE_SOURCE), built against
# find_package(teletune CONFIG) instead of the build tree's targets.
cmake_minimum_required(VERSION 3.25)
project(teletune_consumer LANGUAGES CXX)

if(TELETUNE_CONSUMER_ONLY_CONTROL)
  # teletune::control is Eigen-only: asking for it must load nothing else.
  find_package(teletune 0.1 CONFIG REQUIRED COMPONENTS control)
  foreach(_t teletune::core teletune::network teletune::control_io nlohmann_json::nlohmann_json
             fmt::fmt Ceres::ceres NLopt::nlopt OpenSSL::Crypto PkgConfig::MATIO)
    if(TARGET ${_t})
      message(FATAL_ERROR "find_package(teletune COMPONENTS control) also defined ${_t}")
    endif()
  endforeach()
  if(NOT TARGET teletune::control OR NOT TARGET Eigen3::Eigen)
    message(FATAL_ERROR "teletune::control or Eigen3::Eigen missing")
  endif()
  message(STATUS "teletune::control alone: OK")
  return()
endif()

find_package(teletune 0.1 CONFIG REQUIRED COMPONENTS control control_io)
foreach(_t Ceres::ceres NLopt::nlopt PkgConfig::FFTW3 PkgConfig::PLPLOT teletune::ident teletune::sim)
  if(TARGET ${_t})
    message(FATAL_ERROR "find_package(teletune COMPONENTS control control_io) also defined ${_t}")
  endif()
endforeach()
if(NOT TELETUNE_EXAMPLE_SOURCE OR NOT EXISTS "${TELETUNE_EXAMPLE_SOURCE}")
  message(FATAL_ERROR "TELETUNE_EXAMPLE_SOURCE must name examples/01_load_and_step.cpp "
                      "(got '${TELETUNE_EXAMPLE_SOURCE}')")
endif()
add_executable(load_and_step "${TELETUNE_EXAMPLE_SOURCE}")
target_link_libraries(load_and_step PRIVATE teletune::control teletune::control_io)
