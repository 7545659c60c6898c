# The tuning-file format (JSON): write, load into typed structs, validate. Kept apart from
# teletune::control so a real-time controller can embed the controllers without JSON.
teletune_library(control_io DEPS teletune::control teletune::core nlohmann_json::nlohmann_json)
