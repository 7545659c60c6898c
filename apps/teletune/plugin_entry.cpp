// The commands plug-in's entry point: the whole command set (teletune::cli) run on the process's
// command line, as the one-piece executable's main() did. Loaded by the lean executable
// (plugin_loader.cpp) for the commands of command_table.cpp.
#include "commands.hpp"
#include "teletune/core/error.hpp"

extern "C" __attribute__((visibility("default"))) int teletune_commands_main(int argc, char** argv) {
  teletune::cli::set_command_line(argc, argv);
  // First thing: from here on SIGINT/SIGTERM end every command within the watchdog's grace period
  // (25 ms) plus the clean-up, with exit 128 + N and no temporary output left.
  teletune::install_interrupt_watchdog();
  teletune::cli::install_csv_note_printer();
  return teletune::cli::run_cli(argc, argv);
}
