# Shared infrastructure: errors and exit codes, streaming CSV and MATLAB .mat logs, atomic output
# files, frequency grids and range specs, JSON helpers with JSON-path errors, SHA-256, version.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/teletune/core/version.hpp @ONLY)
teletune_library(core DEPS fmt::fmt nlohmann_json::nlohmann_json PRIVATE_DEPS OpenSSL::Crypto PkgConfig::MATIO)
target_include_directories(teletune_core PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
