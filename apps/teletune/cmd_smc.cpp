// teletune smc-gains: sliding-mode gains from the uncertainty bounds, written as the "smc" section.
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "commands.hpp"
#include "system_options.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/control_io/smc_section.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/control_io/tuning_file.hpp"
#include "teletune/core/error.hpp"

namespace teletune::cli {
namespace {

using tuning_file::SmcDevice;
using tuning_file::SmcLaw;

/// One device's design inputs (shared values, or --master-*/--slave-* overrides).
struct DesignInputs {
  std::string law = "saturation";
  double m_hat = std::numeric_limits<double>::quiet_NaN();  // required
  double b_hat = 0.0;
  double zeta_min = 0.8, zeta_max = 1.2;
  double disturbance = 0.0;  // eta_max
  double veq_max = 10.0;
  double mu = 0.1;
  double rho_rate = 0.0;  // C
  double phi = 0.01;
  double alpha_star = 0.5;
  double integral_limit = std::numeric_limits<double>::infinity();
  int delay_samples = -1;  // < 0: not predictive
  bool delay_from_actuator = false;  // predictive, D = the actuator section's dead time [controller samples]
  int diff_order = 0;      // 0: no velocity differentiator
  double diff_lipschitz = std::numeric_limits<double>::quiet_NaN();
};

struct NumOpt {
  const char* name;
  double DesignInputs::*field;
  const char* help;
};
constexpr NumOpt kNumOpts[] = {
    {"m-hat", &DesignInputs::m_hat, "Estimated mass m_hat used by the controller [kg] (required)"},
    {"b-hat", &DesignInputs::b_hat, "Estimated damping b_hat [N s/m] (default 0)"},
    {"zeta-min", &DesignInputs::zeta_min, "Lower bound of zeta = m_hat/m [-] (default 0.8)"},
    {"zeta-max", &DesignInputs::zeta_max, "Upper bound of zeta = m_hat/m [-] (default 1.2)"},
    {"disturbance", &DesignInputs::disturbance, "Disturbance bound eta_max of (3.21) [m/s^2] (default 0)"},
    {"veq-max", &DesignInputs::veq_max, "Bound on |v_eq| [m/s^2] (default 10)"},
    {"mu", &DesignInputs::mu, "mu-reachability margin of (3.46) [m/s^2] (default 0.1)"},
    {"rho-rate", &DesignInputs::rho_rate,
     "C: bound on the perturbation's rate [m/s^3] (super_twisting, suboptimal; required > 0 there)"},
    {"phi", &DesignInputs::phi, "Boundary layer of saturation/sigmoid [m/s] (default 0.01)"},
    {"alpha-star", &DesignInputs::alpha_star, "alpha* of the suboptimal algorithm (default 0.5)"},
    {"integral-limit", &DesignInputs::integral_limit, "Anti-windup |iota| bound [m/s] (default: none)"},
};

struct SmcGainsCmd {
  std::string in_file, out_file, devices = "master,slave";
  double safety = 1.5;
  bool no_ismc = false, json = false, quiet = false;
  DesignInputs shared, master, slave;
  CLI::App* app = nullptr;

  DesignInputs resolve(const std::string& dev) const {
    DesignInputs r = shared;
    const DesignInputs& o = dev == "master" ? master : slave;
    auto given = [&](const std::string& n) { return app->count("--" + dev + "-" + n) > 0; };
    for (const NumOpt& n : kNumOpts)
      if (given(n.name)) r.*n.field = o.*n.field;
    if (given("law")) r.law = o.law;
    if (given("delay-samples")) r.delay_samples = o.delay_samples;
    if (given("delay-from-actuator")) r.delay_from_actuator = o.delay_from_actuator;
    if (given("diff-order")) r.diff_order = o.diff_order;
    if (given("diff-lipschitz")) r.diff_lipschitz = o.diff_lipschitz;
    return r;
  }

  // The actuator section's dead time in controller samples (the loader converted it from the
  // log's samples: ActuatorJoint::delay_samples is at the file's sample_time); nullopt without a
  // section or when its joints disagree (a 1-DOF device has one actuator delay).
  static std::optional<int> actuator_dead_time(const tuning_file::Tuning& t) {
    if (t.actuator.empty()) return std::nullopt;
    const int D = t.actuator.front().delay_samples;
    for (const auto& a : t.actuator)
      if (a.delay_samples != D) return std::nullopt;
    return D;
  }

  SmcDevice design(const std::string& dev, Json& report, const tuning_file::Tuning& t) const {
    DesignInputs in = resolve(dev);
    auto bad = [&](const std::string& what) { throw UsageError(fmt::format("{}: {}", dev, what)); };
    const std::optional<int> dead_time = actuator_dead_time(t);
    if (in.delay_from_actuator) {
      if (in.delay_samples >= 0) bad("give --delay-samples or --delay-from-actuator, not both");
      if (t.actuator.empty())
        bad(fmt::format("--delay-from-actuator: {} has no \"actuator\" section (run teletune identify actuator "
                        "--tuning first)", in_file));
      if (!dead_time)
        bad(fmt::format("--delay-from-actuator: the joints of {}'s actuator section have different dead times: "
                        "give --delay-samples", in_file));
      in.delay_samples = *dead_time;
    } else if (in.delay_samples >= 0 && dead_time && in.delay_samples != *dead_time && !quiet) {
      std::cerr << fmt::format("teletune smc-gains: warning: {}: predictive delay {} samples differs from the "
                               "actuator section's dead time {} controller samples ({:.6g} s at T = {:.6g} s)\n",
                               dev, in.delay_samples, *dead_time, *dead_time * t.sample_time, t.sample_time);
    }
    const auto law = tuning_file::smc_law_from_string(in.law);
    if (!law) bad(fmt::format("--law must be sign, saturation, sigmoid, super_twisting or suboptimal, got '{}'", in.law));
    if (!(in.m_hat > 0) || !std::isfinite(in.m_hat)) bad("--m-hat (or --" + dev + "-m-hat) is required and must be > 0 kg");
    if (!(in.b_hat >= 0) || !std::isfinite(in.b_hat)) bad("--b-hat must be >= 0");
    if (!(in.zeta_min > 0) || !(in.zeta_max >= in.zeta_min) || !std::isfinite(in.zeta_max))
      bad("need 0 < --zeta-min <= --zeta-max");
    for (double v : {in.disturbance, in.veq_max, in.mu, in.rho_rate})
      if (!(v >= 0) || !std::isfinite(v)) bad("--disturbance, --veq-max, --mu and --rho-rate must be finite and >= 0");
    if (!(in.integral_limit >= 0)) bad("--integral-limit must be >= 0");
    if (in.delay_samples > tuning_file::kMaxPredictiveDelay)
      bad(fmt::format("--delay-samples must be at most {}", tuning_file::kMaxPredictiveDelay));

    SmcDevice d;
    d.law = *law;
    d.estimate = {in.m_hat, in.b_hat};
    d.uncertainty = {in.zeta_min, in.zeta_max, in.disturbance, in.veq_max, in.mu, in.rho_rate};
    d.ismc = !no_ismc;
    d.integral_limit = in.integral_limit;
    if (in.delay_samples >= 0) d.predictive_delay = in.delay_samples;
    if (in.diff_order != 0) {
      if (in.diff_order < 1 || in.diff_order > 5) bad(fmt::format("--diff-order must be 1..5, got {}", in.diff_order));
      if (!(in.diff_lipschitz > 0) || !std::isfinite(in.diff_lipschitz))
        bad("--diff-order needs --diff-lipschitz L > 0 (L >= sup |x^(n+1)| of the device position)");
      d.differentiator = tuning_file::SmcDifferentiator{in.diff_order, in.diff_lipschitz, 1};
    } else if (std::isfinite(in.diff_lipschitz)) {
      bad("--diff-lipschitz needs --diff-order");
    }
    Json dj{{"tool", "teletune smc-gains"}, {"safety_factor", safety}};
    if (in.delay_from_actuator)
      dj["predictive_delay"] = fmt::format("D = {} controller samples: the actuator section's dead time ({:.6g} s at "
                                           "T = {:.6g} s)",
                                           in.delay_samples, in.delay_samples * t.sample_time, t.sample_time);
    const double C = in.rho_rate, zm = in.zeta_min;
    if (tuning_file::is_first_order(d.law)) {
      if (d.law != SmcLaw::kSign && !(in.phi > 0)) bad("--phi must be > 0");
      const double b = control::smc_gain_bound(in.mu, in.disturbance, zm, in.zeta_max, in.veq_max);
      if (!(b > 0)) bad("the bound (3.48) is 0: give --mu > 0 or a disturbance/uncertainty");
      d.K = safety * b;
      d.phi = in.phi;
      dj["rule"] = "K = safety_factor x bound (3.48)";
      dj["bound_K"] = b;
    } else if (d.law == SmcLaw::kSuperTwisting) {
      if (!(C > 0)) bad("super_twisting needs --rho-rate > 0 (the bound C on the perturbation's rate)");
      d.k2 = safety * control::sta_k2_bound(C, zm);
      const double b1 = control::sta_k1_bound(d.k2, C, zm, in.zeta_max);
      d.k1 = safety * b1;
      dj["rule"] = "k2 = safety_factor x C/zeta_min; k1 = safety_factor x its bound at that k2 (Levant 1993, "
                   "zeta_min and zeta_max)";
      dj["bound_k2"] = C / zm;
      dj["bound_k1"] = b1;
    } else {
      if (!(C > 0)) bad("suboptimal needs --rho-rate > 0 (H0 of (3.58))");
      const double b = control::suboptimal_umax_bound(C, zm, in.zeta_max, in.alpha_star);
      if (!std::isfinite(b))
        bad(fmt::format("(3.58) needs 0 < --alpha-star < min(1, 3 zeta_min/zeta_max = {:.6g}), got {}",
                        3 * zm / in.zeta_max, in.alpha_star));
      d.u_max = safety * b;
      d.alpha_star = in.alpha_star;
      dj["rule"] = "u_max = safety_factor x bound (3.58)";
      dj["bound_u_max"] = b;
    }
    d.design = dj;
    report[dev] = dj;
    return d;
  }

  int run() {
    if (!(safety > 1) || !std::isfinite(safety)) throw UsageError("--safety-factor must be > 1");
    std::vector<std::string> devs;
    {
      std::stringstream ss(devices);
      for (std::string d; std::getline(ss, d, ',');) {
        if (d != "master" && d != "slave") throw UsageError(fmt::format("--devices: expected master and/or slave, got '{}'", d));
        devs.push_back(d);
      }
      if (devs.empty()) throw UsageError("--devices: expected master and/or slave");
    }
    // Loaded through the gate: gains are designed only for a file whose profile L may run.
    const tuning_file::Tuning t = tuning_file::load_tuning(in_file);
    if (!quiet)
      for (const auto& n : t.notes)
        if (n.kind == tuning_file::LoadNote::Kind::kDeprecatedKey)
          std::cerr << "teletune smc-gains: warning: " << n.message << "\n";
    tuning_file::SmcSection sec = tuning_file::smc_section(t, in_file);  // keeps a device not redesigned
    Json report = Json::object();
    for (const auto& d : devs) (d == "master" ? sec.master : sec.slave) = design(d, report, t);
    const auto checks = tuning_file::check_smc_gains(sec);
    tuning_file::add_section(in_file, out_file, "smc", tuning_file::smc_section_to_json(sec), command_line());
    if (json) {
      Json j{{"output", out_file}, {"smc", tuning_file::smc_section_to_json(sec)}};
      Json cj = Json::array();
      for (const auto& c : checks)
        cj.push_back({{"device", c.device}, {"id", c.id}, {"gain", c.gain}, {"value", c.value},
                      {"bound", json_number(c.bound)}, {"holds", c.holds}});
      j["checks"] = cj;
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("SMC gains (safety factor {}), written to {}\n", safety, out_file);
      for (const auto& c : checks)
        fmt::print("  {:<6} {:<16} {} = {:.6g} (bound {:.6g}): {}\n", c.device, c.id, c.gain, c.value, c.bound,
                   c.holds ? "holds" : "does not hold");
    }
    if (!quiet) std::cerr << "teletune smc-gains: wrote " << out_file << "\n";
    return 0;
  }
};

}  // namespace

void register_smc_commands(CLI::App& root, Registry& reg) {
  auto cmd = std::make_shared<SmcGainsCmd>();
  CLI::App* a = root.add_subcommand("smc-gains", "Sliding-mode gains from the uncertainty bounds: the \"smc\" section");
  cmd->app = a;
  a->footer(
      "First-order laws: K = safety x bound (3.48) = [mu + eta_max + max(zeta_max - 1, 1 - zeta_min) veq_max] /\n"
      "zeta_min. super_twisting: k2 = safety x C/zeta_min, k1 = safety x sqrt(4 C (zeta_max k2 + C)/(zeta_min k2 - C))\n"
      "/ zeta_min (Levant 1993's sufficient conditions). suboptimal: u_max = safety x bound (3.58) with H0 = C,\n"
      "P1 = zeta_min, P2 = zeta_max. Every --X applies to both devices; --master-X / --slave-X override it.\n"
      "A device not in --devices keeps its entry from the input file. Example:\n"
      "  teletune smc-gains --tuning tuning.json -o tuning_smc.json --m-hat 1.2 --b-hat 2.6 --zeta-min 0.8 \\\n"
      "    --zeta-max 1.25 --disturbance 1 --slave-law super_twisting --rho-rate 5");
  a->add_option("--tuning", cmd->in_file, "Input tuning file")->required();
  add_out_option(a, cmd->out_file, "Output tuning file with the \"smc\" section (required)", "--output", true);
  a->add_option("--devices", cmd->devices, "master,slave (default both)");
  a->add_option("--safety-factor", cmd->safety, "Factor > 1 applied to every bound (default 1.5)");
  a->add_flag("--no-ismc", cmd->no_ismc, "Plain sliding surface instead of ISMC (3.63)");
  a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
  a->add_flag("-q,--quiet", cmd->quiet, "No message on stderr");
  for (const char* dev : {"", "master-", "slave-"}) {
    DesignInputs& in = std::string(dev).empty() ? cmd->shared : (std::string(dev) == "master-" ? cmd->master : cmd->slave);
    const std::string group = std::string(dev).empty() ? "Both devices" : (std::string(dev) == "master-" ? "Master" : "Slave");
    a->add_option(fmt::format("--{}law", dev), in.law, "sign, saturation (default), sigmoid, super_twisting, suboptimal")
        ->group(group);
    for (const NumOpt& n : kNumOpts) a->add_option(fmt::format("--{}{}", dev, n.name), in.*n.field, n.help)->group(group);
    a->add_option(fmt::format("--{}delay-samples", dev), in.delay_samples,
                  fmt::format("Predictive SMC (5.6) against D samples of actuator delay, 0..{}",
                              tuning_file::kMaxPredictiveDelay))
        ->group(group);
    a->add_flag(fmt::format("--{}delay-from-actuator", dev), in.delay_from_actuator,
                "Predictive SMC (5.6) with D = the actuator section's dead time, in controller samples at the "
                "file's sample_time (as converted by identify actuator)")
        ->group(group);
    a->add_option(fmt::format("--{}diff-order", dev), in.diff_order,
                  "Levant differentiator (appendix A) estimating the velocity from the position: order 1..5")
        ->group(group);
    a->add_option(fmt::format("--{}diff-lipschitz", dev), in.diff_lipschitz,
                  "Its Lipschitz constant L >= sup |x^(n+1)| [m/s^(n+1)]")
        ->group(group);
  }
  reg.push_back({a, [cmd] { return cmd->run(); }});
}

}  // namespace teletune::cli
