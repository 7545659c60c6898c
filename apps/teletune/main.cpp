// teletune: analysis and tuning toolkit for bilateral teleoperation.
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "commands.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/provenance.hpp"

namespace teletune::cli {
namespace {
std::string g_command_line;
}
const std::string& command_line() { return g_command_line; }

void check_plot_extension(const std::string& path) {
  if (path.empty()) return;
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".png" && ext != ".svg")
    throw UsageError(fmt::format("--plot {}: unknown plot format '{}' (expected .png or .svg)", path, ext));
}

CLI::App* command_group(CLI::App& root, const std::string& name, const std::string& description) {
  for (CLI::App* a : root.get_subcommands([](const CLI::App*) { return true; }))
    if (a->get_name() == name) return a;
  CLI::App* g = root.add_subcommand(name, description);
  g->require_subcommand(1);
  return g;
}
}  // namespace teletune::cli

namespace {
constexpr const char* kFooter = R"(Exit codes (all subcommands):
  0  success
  1  computation failure (no convergence, singular problem)
  2  bad command line (unknown option, bad or out-of-range value)
  3  bad file content (CSV, JSON)
  4  ran correctly but the verdict is negative (e.g. unstable)
  128+N  interrupted by signal N (130 for Ctrl-C, 143 for SIGTERM), within 100 ms
Units are SI throughout: kg, N s/m, N/m, s, rad/s. Run 'teletune <command> --help' for details.)";
}

namespace teletune::cli {

int run_cli(int argc, char** argv) {
  CLI::App app{"teletune: stability, transparency and tuning of delayed bilateral teleoperation"};
  app.footer(kFooter);
  app.require_subcommand(0, 1);
  bool version = false;
  app.add_flag("--version", version, "Print the version and git revision, then exit");
  Registry reg;
  register_network_commands(app, reg);
  register_margin_commands(app, reg);
  register_tuning_commands(app, reg);
  register_smc_commands(app, reg);
  register_actuator_commands(app, reg);
  register_friction_commands(app, reg);
  register_simulate_commands(app, reg);
  register_replay_commands(app, reg);
  register_pipeline_commands(app, reg);
  register_zwidth_commands(app, reg);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "teletune: " << e.what() << "\n";
    std::cerr << "Run 'teletune --help' (or 'teletune <command> --help') for usage.\n";
    return static_cast<int>(ExitCode::kBadCommandLine);
  }
  if (version) {
    std::cout << version_line() << "\n";
    return 0;
  }
  for (auto& c : reg) {
    if (c.app->parsed()) {
      try {
        return c.run();
      } catch (const Interrupted& e) {
        report_interrupted(e.signal());
        return 128 + e.signal();
      } catch (const Error& e) {
        std::cerr << "teletune " << c.app->get_name() << ": error: " << e.what() << "\n";
        return static_cast<int>(e.code());
      } catch (const std::exception& e) {
        std::cerr << "teletune " << c.app->get_name() << ": internal error: " << e.what() << "\n";
        return static_cast<int>(ExitCode::kComputationFailure);
      }
    }
  }
  std::cout << app.help();
  return static_cast<int>(ExitCode::kBadCommandLine);
}

int run_cli(const std::vector<std::string>& args) {
  const std::string saved = g_command_line;
  g_command_line.clear();
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) {
    if (!g_command_line.empty()) g_command_line += ' ';
    g_command_line += a;
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  const int rc = run_cli(static_cast<int>(copy.size()), argv.data());
  g_command_line = saved;
  return rc;
}

}  // namespace teletune::cli

int main(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    if (i) teletune::cli::g_command_line += ' ';
    teletune::cli::g_command_line += argv[i];
  }
  // First thing: from here on SIGINT/SIGTERM end every command within the watchdog's grace period
  // (25 ms) plus the clean-up, with exit 128 + N and no temporary output left.
  teletune::install_interrupt_watchdog();
  teletune::cli::install_csv_note_printer();
  return teletune::cli::run_cli(argc, argv);
}
