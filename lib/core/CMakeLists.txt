# Shared infrastructure: errors and exit codes, streaming CSV and MATLAB .mat logs, atomic output
# files, frequency grids and range specs, JSON helpers with JSON-path errors, SHA-256, version.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/teletune/core/version.hpp @ONLY)
teletune_library(core DEPS fmt::fmt nlohmann_json::nlohmann_json PRIVATE_DEPS OpenSSL::Crypto PkgConfig::MATIO
                 PACKAGES "fmt" "nlohmann_json 3.10" PRIVATE_PACKAGES "OpenSSL COMPONENTS Crypto" "PKGCONFIG MATIO matio"
                 PC_REQUIRES fmt nlohmann_json PC_REQUIRES_PRIVATE libcrypto matio)
target_include_directories(teletune_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/teletune/core/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/teletune/core)
# matio_lazy.cpp opens matio on first use (for mat_log.cpp and frd.cpp), by its SONAME (issue 17, fast start: libmatio brings HDF5,
# curl and Kerberos); matio stays a private dependency for its header.
find_library(TELETUNE_MATIO_LIBRARY NAMES matio HINTS ${MATIO_LIBRARY_DIRS})
set(_matio_soname "")
if(TELETUNE_MATIO_LIBRARY AND CMAKE_OBJDUMP)
  execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${TELETUNE_MATIO_LIBRARY} OUTPUT_VARIABLE _od ERROR_QUIET)
  if(_od MATCHES "SONAME +([^\n ]+)")
    set(_matio_soname ${CMAKE_MATCH_1})
  endif()
endif()
if(NOT _matio_soname)
  message(FATAL_ERROR "teletune: cannot read the SONAME of matio (${TELETUNE_MATIO_LIBRARY}) with objdump")
endif()
set_property(SOURCE src/matio_lazy.cpp APPEND PROPERTY COMPILE_DEFINITIONS TELETUNE_MATIO_SONAME="${_matio_soname}")
target_link_libraries(teletune_core PRIVATE ${CMAKE_DL_LIBS})
