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

void register_network_commands(CLI::App& root, Registry& reg);  // stability transparency passivity sweep

}  // namespace teletune::cli
