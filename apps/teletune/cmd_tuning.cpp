#include "commands.hpp"
namespace teletune::cli {
void register_tuning_commands(CLI::App&, Registry&) {}
}  // namespace teletune::cli
