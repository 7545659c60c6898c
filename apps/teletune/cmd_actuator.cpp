#include "commands.hpp"
namespace teletune::cli {
void register_actuator_commands(CLI::App&, Registry&) {}
}  // namespace teletune::cli
