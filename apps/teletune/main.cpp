// teletune: analysis and tuning toolkit for bilateral teleoperation.
// main(): the lean executable (issue 17, fast start). It links only lib/core and
// lib/network; a command of the plug-in (command_table.cpp) hands the whole command line to
// teletune-commands.so before anything is parsed or installed here, and that plug-in runs it exactly
// as the one-piece executable did (plugin_entry.cpp). Plotting from the light commands loads the
// plotting plug-in on first use (lib/plot/src/lazy).
#include "command_table.hpp"
#include "commands.hpp"
#include "plugin_loader.hpp"
#include "teletune/core/error.hpp"

int main(int argc, char** argv) {
  teletune::cli::set_process_args(argc, argv);
  if (teletune::cli::is_plugin_command(teletune::cli::command_word(argc, argv))) return teletune::cli::run_in_plugin();
  teletune::cli::set_command_line(argc, argv);
  // First thing: from here on SIGINT/SIGTERM end every command within the watchdog's grace period
  // (25 ms) plus the clean-up, with exit 128 + N and no temporary output left.
  teletune::install_interrupt_watchdog();
  return teletune::cli::run_cli(argc, argv);
}
