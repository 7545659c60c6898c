#pragma once
// Command registry: each command group registers its subcommands and a run function that
// returns the exit code. Errors are thrown as teletune::Error and mapped in main.cpp.
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace teletune::cli {

struct Command {
  CLI::App* app;
  std::function<int()> run;
};
using Registry = std::vector<Command>;

/// The full command line as typed (for provenance).
const std::string& command_line();

/// Gets or creates a command group such as "identify" or "synth" (subcommands under it).
CLI::App* command_group(CLI::App& root, const std::string& name, const std::string& description);

void register_network_commands(CLI::App& root, Registry& reg);  // stability transparency passivity sweep
void register_tuning_commands(CLI::App& root, Registry& reg);   // tune check-config
void register_smc_commands(CLI::App& root, Registry& reg);      // smc-gains
void register_actuator_commands(CLI::App& root, Registry& reg); // identify actuator, synth actuator
void register_friction_commands(CLI::App& root, Registry& reg); // identify friction, synth friction
void register_simulate_commands(CLI::App& root, Registry& reg); // simulate

}  // namespace teletune::cli
