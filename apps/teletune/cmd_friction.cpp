#include "commands.hpp"
namespace teletune::cli {
void register_friction_commands(CLI::App&, Registry&) {}
}  // namespace teletune::cli
