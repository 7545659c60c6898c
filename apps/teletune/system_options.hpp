#pragma once
// Shared CLI options: the PF-F system parameters (flags or --system FILE.json, flags override),
// the general hybrid matrix file, and frequency grids.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "teletune/core/json.hpp"
#include "teletune/network/hybrid.hpp"
#include "teletune/network/pff.hpp"

namespace teletune::cli {

struct SystemOptions {
  std::optional<double> mm, bm, km, ms, bs, ks, kp, kf, delay;
  std::string system_file;
  /// Adds --mm ... --delay and --system to `app`.
  void add(CLI::App* app, bool with_file = true);
  /// Resolves flags over the file; UsageError (exit 2) for missing or invalid values, InputError
  /// (exit 3) for a bad file. `required` lists the keys that must be given.
  /// `fill` supplies values for keys given neither as flags nor in the file (e.g. swept ones).
  network::PffParams resolve(const std::vector<std::string>& required = {"bm", "ms", "bs", "ks", "kp", "kf",
                                                                          "delay"},
                             const std::map<std::string, double>& fill = {}) const;
};

/// Reads a hybrid-matrix file: {"H11": {"num": [...], "den": [...], "delay": 0}, "H12": ..., ...}.
network::HybridMatrix load_hybrid_file(const std::string& path);

/// JSON object of the PF-F parameters (keys mm, bm, km, ms, bs, ks, kp, kf, delay).
Json pff_to_json(const network::PffParams& p);
/// The JSON echo of the network commands (issue 16): j["parameters"] = the inputs as used,
/// j["units"] = {field: unit} for the dimensioned parameters and results (the PF-F parameters'
/// units included when `pff`).
void json_echo(Json& j, Json parameters, Json units, bool pff);

/// The output file option of every command, -o/--out FILE. `deprecated` (e.g. "--output", the old
/// long name) stays a hidden alias that sets the same file and prints
/// "teletune <command>: warning: --output is deprecated, use -o/--out". `required`: one of them must
/// be given (a CLI parse error, exit 2, otherwise).
CLI::Option* add_out_option(CLI::App* app, std::string& file, const std::string& help,
                            const std::string& deprecated = "", bool required = false);

/// Frequency grid options --wmin --wmax --points --linear.
struct GridFlags {
  double wmin = 0, wmax = 0;
  int points = 0;
  bool linear = false;
  void add(CLI::App* app, const std::string& what);
  /// Grid with defaults filled in from (dwmin, dwmax, dpoints).
  std::vector<double> grid(double dwmin, double dwmax, int dpoints) const;
};

}  // namespace teletune::cli
