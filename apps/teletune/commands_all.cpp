// The whole command set: the commands plug-in (plugin_entry.cpp) and in-process callers of
// teletune::cli link this registration; the lean executable has its own (commands_lean.cpp).
#include "commands.hpp"

namespace teletune::cli {

void register_commands(CLI::App& root, Registry& reg) {
  register_network_commands(root, reg);  // light: also in the lean executable, registered there first
  register_margin_commands(root, reg);   // light
  register_tuning_commands(root, reg);   // the rest: command_table.cpp lists them in this order
  register_smc_commands(root, reg);
  register_actuator_commands(root, reg);
  register_friction_commands(root, reg);
  register_simulate_commands(root, reg);
  register_replay_commands(root, reg);
  register_pipeline_commands(root, reg);
  register_zwidth_commands(root, reg);
}

}  // namespace teletune::cli
