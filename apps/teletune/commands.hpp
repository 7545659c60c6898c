#pragma once
// Command registry: each command group registers its subcommands and a run function that
// returns the exit code. Errors are thrown as teletune::Error and mapped in cli_app.cpp.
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

/// The full command line as typed (for provenance); a pipeline step's own command line while
/// the step runs.
const std::string& command_line();
/// Sets command_line() from a process's argv (main(), the commands plug-in's entry).
void set_command_line(int argc, char** argv);

/// Registers the commands of this program: every command (commands_all.cpp: the plug-in, the
/// teletune::cli library) or the lean executable's light commands plus a stand-in for each
/// plug-in command (commands_lean.cpp), in the same order, so that help and suggestions agree.
void register_commands(CLI::App& root, Registry& reg);

/// Parses and runs one teletune command line (argv[0] is the program name) with a fresh set of
/// commands and returns its exit code; errors are printed on stderr as by the executable. The
/// pipeline runs its steps through this, so a step behaves exactly as the command typed alone.
int run_cli(int argc, char** argv);
int run_cli(const std::vector<std::string>& args);

/// Gets or creates a command group such as "identify" or "synth" (subcommands under it).
CLI::App* command_group(CLI::App& root, const std::string& name, const std::string& description);

/// Throws UsageError unless `path` (a --plot option) is empty or ends in .png, .svg or .pdf (any case):
/// checked before any work, so a typo costs nothing.
void check_plot_extension(const std::string& path);

}  // namespace teletune::cli
namespace teletune::tuning_file {
struct Tuning;
}
namespace teletune::cli {
/// --unchecked of the commands that take --tuning for analysis (simulate, replay).
CLI::Option* add_unchecked_option(CLI::App* a, bool& unchecked);
/// load_tuning(file) through the stability gate, or without it when `unchecked` (the gate's note
/// printed as "teletune <command>: warning: ...").
tuning_file::Tuning load_tuning_input(const std::string& file, bool unchecked, const std::string& command);

}  // namespace teletune::cli
namespace teletune {
enum class NonFinitePolicy : int;
}
namespace teletune::cli {
/// --nan error|drop|interpolate of every command reading a log (CsvReadOptions::nonfinite).
CLI::Option* add_nan_option(CLI::App* a, NonFinitePolicy& policy);
/// The CSV reader's notes (ignored columns, dropped/interpolated rows) go to stderr.
void install_csv_note_printer();

void register_network_commands(CLI::App& root, Registry& reg);  // stability transparency passivity sweep
void register_margin_commands(CLI::App& root, Registry& reg);  // margin
void register_tuning_commands(CLI::App& root, Registry& reg);   // tune check-config
void register_smc_commands(CLI::App& root, Registry& reg);      // smc-gains
void register_actuator_commands(CLI::App& root, Registry& reg); // identify actuator, synth actuator
void register_friction_commands(CLI::App& root, Registry& reg); // identify friction, synth friction
void register_simulate_commands(CLI::App& root, Registry& reg); // simulate
void register_replay_commands(CLI::App& root, Registry& reg);   // replay
void register_pipeline_commands(CLI::App& root, Registry& reg); // pipeline
void register_zwidth_commands(CLI::App& root, Registry& reg);   // zwidth

}  // namespace teletune::cli
