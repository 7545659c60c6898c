// teletune's command-line driver: the registry, parsing, errors, suggestions and exit codes, shared
// by the lean executable (main.cpp), the commands plug-in (plugin_entry.cpp) and in-process callers.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <iostream>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/version.hpp"
#include "teletune/plot/format.hpp"

namespace teletune::cli {
namespace {
std::string g_command_line;
}
const std::string& command_line() { return g_command_line; }
void set_command_line(int argc, char** argv) {
  g_command_line.clear();
  for (int i = 0; i < argc; ++i) {
    if (i) g_command_line += ' ';
    g_command_line += argv[i];
  }
}

void check_plot_extension(const std::string& path) {
  if (!path.empty()) plot::format_of(path);  // .png, .svg or .pdf
}

namespace {
std::string command_path(const CLI::App* a) {
  std::string path;
  for (; a && a->get_parent(); a = a->get_parent()) path = path.empty() ? a->get_name() : a->get_name() + " " + path;
  return path;
}

std::string error_prefix(const CLI::App* a) {
  const std::string path = command_path(a);
  return path.empty() ? "teletune: error: " : "teletune " + path + ": error: ";
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  // Damerau-Levenshtein (optimal string alignment): a swap of two neighbours costs 1.
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::string suggest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    const std::size_t dist = edit_distance(word, c);
    if (dist < best_d) {
      best_d = dist;
      best = c;
    }
  }
  // Close enough to be a typo: at most 2 edits, and at most a third of the word's letters.
  const std::size_t letters = word.size() - std::min(word.size(), word.find_first_not_of('-'));
  if (best.empty() || letters < 2 || best_d == 0 || best_d > 2 || 3 * best_d > std::max<std::size_t>(letters, 3)) return {};
  return best;
}

std::vector<std::string> option_names(const CLI::App* a) {
  std::vector<std::string> names;
  for (const CLI::Option* o : a->get_options()) {
    for (const auto& n : o->get_lnames()) names.push_back("--" + n);
    for (const auto& n : o->get_snames()) names.push_back("-" + n);
  }
  return names;
}

std::vector<std::string> subcommand_names(const CLI::App* a) {
  std::vector<std::string> names;
  for (const CLI::App* s : a->get_subcommands([](const CLI::App*) { return true; })) names.push_back(s->get_name());
  return names;
}

// "unknown option '--sytem' (did you mean --system?)" for each left-over argument, in command-line
// order; an unknown command word is reported alone (what follows it belongs to no command).
std::string describe_extras(const CLI::App* a, const std::vector<std::string>& extras) {
  const std::vector<std::string> subs = subcommand_names(a);
  std::vector<std::string> parts;
  for (const auto& x : extras) {
    const bool is_option = x.size() > 1 && x[0] == '-';
    const std::string word = is_option ? x.substr(0, x.find('=')) : x;
    if (!is_option && !subs.empty()) {
      const std::string s = suggest(word, subs);
      return fmt::format("unknown command '{}'{}", word, s.empty() ? "" : fmt::format(" (did you mean {}?)", s));
    }
    if (is_option) {
      const std::string s = suggest(word, option_names(a));
      parts.push_back(fmt::format("unknown option '{}'{}", word, s.empty() ? "" : fmt::format(" (did you mean {}?)", s)));
    } else {
      parts.push_back(fmt::format("unexpected argument '{}'", x));
    }
  }
  return fmt::format("{}", fmt::join(parts, "; "));
}
}  // namespace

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
  127  incomplete installation: a plug-in (the commands or plotting library) cannot be loaded;
       the message names its path
  128+N  interrupted by signal N (130 for Ctrl-C, 143 for SIGTERM), within 100 ms
Units are SI throughout: kg, N s/m, N/m, s, rad/s. Run 'teletune <command> --help' for details.)";
}

namespace teletune::cli {

int run_cli(int argc, char** argv) {
  // `teletune --version` alone is answered before the command tree (every light command's options
  // and validators) is built: as `git --version`, it then costs the process start only (issue 17,
  // fast start; reports/benchmarks.md section 5). Any other use of --version goes through CLI11.
  if (argc == 2 && std::string_view(argv[1]) == "--version") {
    std::cout << fmt::format("teletune {} ({})", kVersion, kGitRevision) << "\n";
    return 0;
  }
  CLI::App app{"teletune: stability, transparency and tuning of delayed bilateral teleoperation"};
  app.footer(kFooter);
  app.require_subcommand(0, 1);
  bool version = false;
  app.add_flag("--version", version, "Print the version and git revision, then exit");
  Registry reg;
  register_commands(app, reg);  // the whole set (commands_all.cpp) or the lean executable's (commands_lean.cpp)
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // The command being parsed: the deepest subcommand reached (its own option names are the
    // candidates for a suggestion; a command group's are its subcommands).
    CLI::App* at = &app;
    for (auto subs = at->get_subcommands(); !subs.empty(); subs = at->get_subcommands()) at = subs.front();
    std::vector<std::string> extras = at->remaining();
    // Left-over arguments are the likely cause, also of a "--log is required" (a misspelt --log).
    const bool extras_error = dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr;
    std::string msg = extras.empty() ? std::string(e.what()) : describe_extras(at, extras);
    if (!extras.empty() && !extras_error && subcommand_names(at).empty()) msg += fmt::format(" (and: {})", e.what());
    std::cerr << error_prefix(at) << msg << "\n";
    const std::string path = command_path(at);
    std::cerr << fmt::format("Run 'teletune {}--help' for usage.\n", path.empty() ? "" : path + " ");
    return static_cast<int>(ExitCode::kBadCommandLine);
  }
  if (version) {
    // version_line()'s text (provenance.cpp), from version.hpp: the lean executable links no OpenSSL.
    std::cout << fmt::format("teletune {} ({})", kVersion, kGitRevision) << "\n";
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
        std::cerr << error_prefix(c.app) << e.what() << "\n";
        return static_cast<int>(e.code());
      } catch (const std::exception& e) {
        std::cerr << error_prefix(c.app) << "internal error: " << e.what() << "\n";
        return static_cast<int>(ExitCode::kComputationFailure);
      }
    }
  }
  std::cout << app.help();
  std::cerr << "teletune: error: a command is required (one of " << fmt::format("{}", fmt::join(subcommand_names(&app), ", "))
            << ")\n";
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

