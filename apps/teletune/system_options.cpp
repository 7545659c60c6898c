#include "system_options.hpp"

#include <cmath>
#include <iostream>

#include <fmt/format.h>

#include "teletune/core/error.hpp"
#include "teletune/core/grid.hpp"

namespace teletune::cli {

CLI::Option* add_out_option(CLI::App* app, std::string& file, const std::string& help, const std::string& deprecated,
                            bool required) {
  CLI::Option* out = app->add_option("-o,--out", file, help);
  if (deprecated.empty()) {
    if (required) out->required();
    return out;
  }
  std::string path;
  for (const CLI::App* a = app; a && a->get_parent(); a = a->get_parent())
    path = path.empty() ? a->get_name() : a->get_name() + " " + path;
  CLI::Option* old = app->add_option(deprecated, file, "Deprecated alias of --out")->group("");
  old->each([path, deprecated](const std::string&) {
    std::cerr << "teletune " << path << ": warning: " << deprecated << " is deprecated, use -o/--out\n";
  });
  if (required)
    app->parse_complete_callback([out, old] {
      if (out->count() + old->count() == 0) throw CLI::RequiredError("-o/--out");
    });
  return out;
}

void SystemOptions::add(CLI::App* app, bool with_file) {
  auto opt = [&](const char* name, std::optional<double>& v, const char* help) {
    app->add_option(name, v, help)->group("System (PF-F scheme, 4.4-4.9)");
  };
  opt("--mm", mm, "Master mass mbar_m [kg] (default 1; does not affect stability)");
  opt("--bm", bm, "Master damping bbar_m [N s/m]");
  opt("--km", km, "Master stiffness kbar_m [N/m] (default 0; does not affect stability)");
  opt("--ms", ms, "Slave mass mbar_s [kg]");
  opt("--bs", bs, "Slave damping bbar_s [N s/m]");
  opt("--ks", ks, "Slave stiffness kbar_s [N/m]");
  opt("--kp", kp, "Position scaling kp [-]");
  opt("--kf", kf, "Force scaling kf [-]");
  opt("--delay", delay, "One-way channel delay d [s]");
  if (with_file)
    app->add_option("--system", system_file,
                    "JSON file with the same keys (mm bm km ms bs ks kp kf delay); flags override it")
        ->group("System (PF-F scheme, 4.4-4.9)");
}

network::PffParams SystemOptions::resolve(const std::vector<std::string>& required,
                                          const std::map<std::string, double>& fill) const {
  std::optional<double> file_vals[9];
  const char* keys[9] = {"mm", "bm", "km", "ms", "bs", "ks", "kp", "kf", "delay"};
  if (!system_file.empty()) {
    Json j = parse_json_file(system_file);
    JsonView v(j, system_file);
    v.only_keys({"mm", "bm", "km", "ms", "bs", "ks", "kp", "kf", "delay", "name", "description"});
    for (int i = 0; i < 9; ++i) file_vals[i] = v.optional_number(keys[i]);
  }
  const std::optional<double>* flags[9] = {&mm, &bm, &km, &ms, &bs, &ks, &kp, &kf, &delay};
  double vals[9] = {1.0, 0, 0.0, 0, 0, 0, 0, 0, 0};
  std::vector<std::string> missing;
  for (int i = 0; i < 9; ++i) {
    if (flags[i]->has_value()) vals[i] = **flags[i];
    else if (file_vals[i].has_value()) vals[i] = *file_vals[i];
    else if (auto it = fill.find(keys[i]); it != fill.end()) vals[i] = it->second;
    else if (std::find(required.begin(), required.end(), keys[i]) != required.end()) missing.push_back(keys[i]);
  }
  if (!missing.empty()) {
    std::string list;
    for (auto& m : missing) list += (list.empty() ? "--" : ", --") + m;
    throw UsageError(fmt::format("missing system parameter(s) {} (give them as flags or in --system FILE.json)", list));
  }
  network::PffParams p;
  p.mm = vals[0];
  p.bm = vals[1];
  p.km = vals[2];
  p.ms = vals[3];
  p.bs = vals[4];
  p.ks = vals[5];
  p.kp = vals[6];
  p.kf = vals[7];
  p.d = vals[8];
  if (std::string err = p.validate(); !err.empty()) {
    // Name where the bad value came from.
    for (int i = 0; i < 9; ++i)
      if (err.rfind(keys[i], 0) == 0 && err[std::string(keys[i]).size()] == ' ') {
        if (!flags[i]->has_value() && file_vals[i].has_value()) {
          InputLocation loc(system_file);
          loc.json_path = std::string("/") + keys[i];
          throw InputError(loc, err);
        }
        throw UsageError(fmt::format("--{}", err));
      }
    throw UsageError(err);
  }
  return p;
}

network::HybridMatrix load_hybrid_file(const std::string& path) {
  Json j = parse_json_file(path);
  JsonView v(j, path);
  v.only_keys({"H11", "H12", "H21", "H22", "name", "description"});
  network::HybridMatrix h;
  network::RationalTF* tfs[4] = {&h.h11, &h.h12, &h.h21, &h.h22};
  const char* names[4] = {"H11", "H12", "H21", "H22"};
  for (int i = 0; i < 4; ++i) {
    JsonView e = v.at(names[i]);
    e.only_keys({"num", "den", "delay"});
    tfs[i]->num = e.numbers("num");
    tfs[i]->den = e.numbers("den");
    tfs[i]->delay = e.optional_number("delay").value_or(0.0);
    if (std::string err = tfs[i]->validate(); !err.empty()) e.fail(err);
  }
  return h;
}

Json pff_to_json(const network::PffParams& p) {
  Json j;
  j["mm"] = p.mm;
  j["bm"] = p.bm;
  j["km"] = p.km;
  j["ms"] = p.ms;
  j["bs"] = p.bs;
  j["ks"] = p.ks;
  j["kp"] = p.kp;
  j["kf"] = p.kf;
  j["delay"] = p.d;
  return j;
}

void GridFlags::add(CLI::App* app, const std::string& what) {
  app->add_option("--wmin", wmin, "Lowest frequency of the " + what + " [rad/s] (default: derived)")
      ->check(CLI::PositiveNumber)->group("Frequency grid");
  app->add_option("--wmax", wmax, "Highest frequency of the " + what + " [rad/s] (default: derived)")
      ->check(CLI::PositiveNumber)->group("Frequency grid");
  app->add_option("--points", points, "Number of grid points (default: derived)")
      ->check(CLI::Range(2, 50'000'000))->group("Frequency grid");
  app->add_flag("--linear", linear, "Linear instead of logarithmic spacing")->group("Frequency grid");
}

std::vector<double> GridFlags::grid(double dwmin, double dwmax, int dpoints) const {
  const double a = wmin > 0 ? wmin : dwmin;
  const double b = wmax > 0 ? wmax : dwmax;
  const int n = points > 0 ? points : dpoints;
  if (!(b > a)) throw UsageError(fmt::format("--wmax ({}) must be greater than --wmin ({})", b, a));
  return linear ? linspace(a, b, static_cast<std::size_t>(n)) : logspace(a, b, static_cast<std::size_t>(n));
}

void json_echo(Json& j, Json parameters, Json units, bool pff) {
  j["parameters"] = std::move(parameters);
  if (pff)
    for (auto [k, u] : {std::pair{"mm", "kg"}, {"bm", "N s/m"}, {"km", "N/m"}, {"ms", "kg"}, {"bs", "N s/m"},
                        {"ks", "N/m"}, {"kp", "-"}, {"kf", "-"}, {"delay", "s"}})
      if (!units.contains(k)) units[k] = u;
  j["units"] = std::move(units);
}

}  // namespace teletune::cli
