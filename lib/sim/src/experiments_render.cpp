// The registry of built-in reproductions, scenario runs and the renderers (JSON, Markdown).
#include <stdexcept>

#include "experiments_common.hpp"

namespace teletune::sim {

using namespace detail;

const std::vector<BuiltinInfo>& builtin_experiments() {
  static const std::vector<BuiltinInfo> v = {
      {"chattering", "3.6, Tables 3.2-3.3", "sigmoid SMC, STA, suboptimal and sign SMC on the Table 3.1 master"},
      {"ismc", "3.7, Fig. 3.20-3.21", "reaching phase from x(0) = 1 m with and without ISMC"},
      {"smpc", "3.8, Fig. 3.23-3.24", "SMPC, fixed versus adaptive reaching function, |v^eq| <= 1 m/s^2"},
      {"wall-contact", "4.2.1, Fig. 4.3", "no-delay teleoperation against a 6e5 N/m wall"},
      {"variable-impedance", "4.5, Fig. 4.20-4.23", "d = 1 s: fixed L, fixed H, continuous and two-state adaptation"},
      {"predictive-smc", "5.6, Fig. 5.11-5.13", "12 ms actuator delay: limit cycle with and without prediction"},
      {"arm-2dof", "5.4, Fig. 5.5-5.7", "2-DOF arm, operational-space SMC, redundancy with the null-space surface"},
      {"arm-7dof", "5.5, Fig. 5.9-5.10", "7-DOF arm, joint SMC (STA + ISMC) against a 20 % error in C qd + g (inertia exact)"},
      {"differentiators", "App. A.4, Table A.2", "linear and Levant differentiators with and without noise"},
      {"stability-analysis", "4.2.1-4.2.3, Fig. 4.6-4.10", "sensitivity of w2, envelope conservatism, the (4.23) optimum (analysis)"},
      {"transparency", "4.3, Fig. 4.12-4.13", "Zt and Kt of tune's profiles L and H against Ze = 100 + 6e5/s (analysis)"},
  };
  return v;
}

bool is_builtin(const std::string& name) {
  for (const auto& b : builtin_experiments())
    if (b.name == name) return true;
  return false;
}

ExperimentResult run_builtin(const std::string& name, const ExperimentOptions& opt) {
  if (!(opt.duration_scale > 0.0 && opt.duration_scale <= 1.0))
    throw std::invalid_argument("duration_scale must be in (0, 1]");
  if (name == "chattering") return chattering(opt);
  if (name == "ismc") return ismc(opt);
  if (name == "smpc") return smpc(opt);
  if (name == "wall-contact") return wall_contact(opt);
  if (name == "variable-impedance") return variable_impedance(opt);
  if (name == "predictive-smc") return predictive(opt);
  if (name == "arm-2dof") return arm_2dof(opt);
  if (name == "arm-7dof") return arm_7dof(opt);
  if (name == "differentiators") return differentiators(opt);
  if (name == "stability-analysis") return stability_analysis(opt);
  if (name == "transparency") return transparency(opt);
  throw std::invalid_argument("unknown built-in scenario '" + name + "'");
}

ExperimentResult run_scenario(const TeleopScenario& s) {
  ExperimentResult e;
  e.name = s.name;
  e.title = s.description.empty() ? s.name : s.description;
  e.reference = "scenario file";
  e.runs.push_back(teleop_run(s.name, s));
  PlotSpec pos{"positions", "t [s]", "m", {{0, "xm", "master x_m"}}, {}};
  PlotSpec frc{"forces", "t [s]", "N", {{0, "fh", "operator f_h"}}, {}};
  if (s.slave_enabled) {
    pos.series.push_back({0, "xs", "slave x_s"});
    frc.series.push_back({0, "fe", "environment f_e"});
  } else {
    pos.series.push_back({0, "x_ideal", "ideal impedance", "t", true});
    frc.series.push_back({0, "fm", "control f_m"});
  }
  if (s.wall.enabled) pos.hlines.push_back(s.wall.position);
  e.plots = {pos, frc, PlotSpec{"network energy (operator in - environment out)", "t [s]", "J", {{0, "E_net", "E_net"}}, {0.0}}};
  if (s.adaptation.mode != AdaptationMode::kFixed)
    e.plots.push_back(PlotSpec{"slave profile (0 = H, 1 = L)", "t [s]", "-", {{0, "profile", "profile"}}, {}});
  finish(e);
  return e;
}

Json metrics_json(const TeleopMetrics& m) {
  Json j;
  j["tracking_rms"] = json_number(m.tracking_rms);
  j["ideal_rms_master"] = json_number(m.ideal_rms_master);
  j["ideal_max_master"] = json_number(m.ideal_max_master);
  j["control_std_master"] = json_number(m.control_std_master);
  j["control_std_slave"] = json_number(m.control_std_slave);
  j["sigma_pp_master"] = json_number(m.sigma_pp_master);
  j["error_pp_master"] = json_number(m.error_pp_master);
  j["max_abs_v_master"] = json_number(m.max_abs_v_master);
  j["max_abs_accel_master"] = json_number(m.max_abs_accel_master);
  j["max_penetration"] = json_number(m.max_penetration);
  j["first_impact"] = json_number(m.first_impact);
  j["peak_contact_force"] = json_number(m.peak_contact_force);
  j["settled_contact_force"] = json_number(m.settled_contact_force);
  j["contact_force_overshoot"] = json_number(m.contact_force_overshoot);
  j["bounces"] = m.bounces;
  j["bounce_times"] = m.bounce_times;
  j["contact_losses"] = m.contact_losses;
  j["energy"] = {{"operator", json_number(m.energy_operator)},
                 {"environment", json_number(m.energy_environment)},
                 {"network", json_number(m.energy_network)},
                 {"network_min", json_number(m.energy_network_min)}};
  j["profile_switches"] = m.profile_switches;
  j["time_in_L"] = json_number(m.time_in_L);
  j["contact_force_step_std"] = json_number(m.contact_force_step_std);
  j["wall_force_step_std"] = json_number(m.wall_force_step_std);
  j["friction_work_slave"] = json_number(m.friction_work_slave);
  if (m.oscillating) {
    const Oscillation& o = m.oscillation;
    const bool force = o.signal == "fe" || o.signal == "fe_wall";
    j["oscillation"] = {{"signal", o.signal},          {"frequency_hz", json_number(o.frequency)},
                        {"amplitude", json_number(o.amplitude)}, {"threshold_peak_to_peak", json_number(o.threshold)},
                        {"unit", force ? "N" : "m"},   {"start", json_number(o.start)},
                        {"reversals", o.reversals}};
  } else {
    j["oscillation"] = nullptr;
  }
  return j;
}

Json experiment_json(const ExperimentResult& r) {
  Json j;
  j["scenario"] = r.name;
  j["title"] = r.title;
  j["reference"] = r.reference;
  j["verdict"] = to_string(r.verdict);
  j["verdict_reason"] = r.verdict_reason;
  j["setup"] = r.setup;
  j["deviations"] = r.deviations;
  Json runs = Json::array();
  for (const auto& run : r.runs)
    runs.push_back({{"name", run.name},
                    {"verdict", to_string(run.verdict)},
                    {"verdict_reason", run.verdict_reason},
                    {"must_be_stable", run.must_be_stable},
                    {"metrics", run.metrics}});
  j["runs"] = runs;
  Json table = Json::array();
  for (const auto& c : r.table) table.push_back({{"quantity", c.quantity}, {"thesis", c.thesis}, {"ours", c.ours}, {"note", c.note}});
  j["comparison"] = table;
  Json claims = Json::array();
  for (const auto& c : r.claims) claims.push_back({{"claim", c.text}, {"reproduced", c.holds}, {"evidence", c.evidence}});
  j["claims"] = claims;
  j["units"] = "SI: m, m/s, m/s^2, N, J, s";
  return j;
}

std::string experiment_markdown(const ExperimentResult& r, const std::string& figure) {
  auto cell = [](std::string c) {
    for (std::size_t i = 0; (i = c.find('|', i)) != std::string::npos; i += 2) c.replace(i, 1, "\\|");
    return c;
  };
  std::string md = "## " + r.title + "\n\n";
  md += "Built-in `" + r.name + "`, thesis reference: " + r.reference + ".\n\n";
  if (!r.setup.empty()) md += "**Setup.** " + r.setup + "\n\n";
  md += "| quantity | thesis | ours | note |\n|---|---|---|---|\n";
  for (const auto& c : r.table)
    md += "| " + cell(c.quantity) + " | " + cell(c.thesis) + " | " + cell(c.ours) + " | " + cell(c.note) + " |\n";
  md += "\n";
  for (const auto& c : r.claims)
    md += std::string("- ") + (c.holds ? "**reproduced**: " : "**not reproduced**: ") + c.text +
          (c.evidence.empty() ? "" : " (" + c.evidence + ")") + "\n";
  md += "\nRuns: ";
  for (std::size_t i = 0; i < r.runs.size(); ++i)
    md += (i ? ", " : "") + std::string("`") + r.runs[i].name + "` " + to_string(r.runs[i].verdict) +
          (r.runs[i].must_be_stable ? "" : " (not required stable)");
  md += ". Verdict: **" + std::string(to_string(r.verdict)) + "**.\n\n";
  if (!r.deviations.empty()) md += "**Deviations.** " + r.deviations + "\n\n";
  if (!figure.empty()) md += "![" + r.name + "](" + figure + ")\n\n";
  return md;
}

}  // namespace teletune::sim
