// teletune: the executable's entry point. What belongs to a process of its own (signal handling)
// is set up here only; the command set (main.cpp, cmd_*.cpp) is the library teletune_cli, also
// called in-process by the Python module (cli_run.hpp).
#include <string>
#include <vector>

#include "commands.hpp"
#include "teletune/core/error.hpp"

int main(int argc, char** argv) {
  // First thing: from here on SIGINT/SIGTERM end every command within the watchdog's grace period
  // (25 ms) plus the clean-up, with exit 128 + N and no temporary output left.
  teletune::install_interrupt_watchdog();
  teletune::cli::install_csv_note_printer();
  // The vector form records the command line (provenance) as typed.
  return teletune::cli::run_cli(std::vector<std::string>(argv, argv + argc));
}
