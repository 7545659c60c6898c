#include "commands.hpp"
namespace teletune::cli {
void register_network_commands(CLI::App&, Registry&) {}
}  // namespace teletune::cli
