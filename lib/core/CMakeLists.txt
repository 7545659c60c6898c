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
