# The tuning-file format (JSON): write, load into typed structs, validate. Kept apart from
# teletune::control so a real-time controller can embed the controllers without JSON.
# teletune::network gives the loader its stability gate (stability_check.hpp: the Llewellyn
# analysis of profile L at d + T, the same check as `teletune check-config`); teletune::control
# itself stays Eigen-only.
teletune_library(control_io DEPS teletune::control teletune::network teletune::core nlohmann_json::nlohmann_json
                 PACKAGES "nlohmann_json 3.10" PC_REQUIRES nlohmann_json)
