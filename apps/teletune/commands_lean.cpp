// The lean executable's commands: the light ones (lib/network only) in full, and a stand-in for each
// plug-in command (name and one-line help from command_table.cpp) in the full set's order.
#include "command_table.hpp"
#include "commands.hpp"
#include "plugin_loader.hpp"

namespace teletune::cli {

void register_commands(CLI::App& root, Registry& reg) {
  register_network_commands(root, reg);
  register_margin_commands(root, reg);
  for (const PluginCommand& c : plugin_commands()) {
    CLI::App* a = root.add_subcommand(std::string(c.name), std::string(c.description));
    // main() hands a plug-in command's line to the plug-in before parsing; should a command line
    // reach a stand-in all the same, its arguments are kept for the plug-in to parse.
    a->prefix_command();
    a->allow_extras();
    reg.push_back({a, [] { return run_in_plugin(); }});
  }
}

}  // namespace teletune::cli
