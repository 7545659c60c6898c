#pragma once
// The commands that live in the commands plug-in (issue 17, fast start): the lean `teletune`
// executable holds the light commands (stability, transparency, passivity, sweep, margin: lib/network
// only) and, for each command below, a stand-in with the command's name and one-line help, so that
// `teletune --help` lists every command and a misspelt command still gets its "did you mean".
// Running one of these loads the plug-in (plugin_loader.hpp), which runs the whole command line.
// tests/cli/test_command_table.cpp checks this table against the commands' own registration.
#include <span>
#include <string_view>

namespace teletune::cli {

struct PluginCommand {
  std::string_view name;         ///< top-level command word ("identify" for identify actuator/friction)
  std::string_view description;  ///< its one-line help, exactly as the command registers it
};

/// In the order the full command set registers them (after the light commands).
std::span<const PluginCommand> plugin_commands();

/// The command word of a command line: the first argument that is not an option (the root has only
/// flags: --version, --help), or empty.
std::string_view command_word(int argc, char** argv);

/// True if `word` names a command of the plug-in.
bool is_plugin_command(std::string_view word);

}  // namespace teletune::cli
