#include <numbers>
#include <stdexcept>

#include "experiments_common.hpp"
#include "teletune/sim/arm_scenario.hpp"
#include "teletune_sim_embedded.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------------------ 7-DOF arm (5.5)
// The scenario file data/scenarios/arm7_smc.json (compiled in) on data/arms/arm7.json: the
// decentralised joint impedance (5.4) with Bbar = I, Cbar = 10 I, gbar = 25 I by inverse dynamics
// whose n = C qd + g is the model's times nonlinear_scale (0.8, inertia exact), with and without
// the sliding term (super-twisting + ISMC as in the file; and a plain sign SMC for chattering).
namespace {

ArmScenario embedded_arm7_scenario() {
  const Json arm = parse_json_text(embedded::kArm7Json, embedded::kArm7Path);
  const Json doc = parse_json_text(embedded::kArm7SmcJson, embedded::kArm7SmcPath);
  return arm_scenario_from_json(doc, embedded::kArm7SmcPath, [&](const std::string& path) {
    if (path != embedded::kArm7Path) throw std::out_of_range(path);
    return arm_model_from_json(arm, embedded::kArm7Path);
  });
}

// RMS over samples k >= 1 of the torque increment tau(k) - tau(k-1), every joint [N m].
double torque_step_rms(const Trace& tr, int n, double t0) {
  const auto& t = tr["t"];
  double s = 0;
  std::size_t c = 0;
  for (int j = 1; j <= n; ++j) {
    const auto& u = tr[fmt::format("tau{}", j)];
    for (std::size_t k = std::max<std::size_t>(1, first_at(t, t0)); k < u.size(); ++k, ++c) s += (u[k] - u[k - 1]) * (u[k] - u[k - 1]);
  }
  return c ? std::sqrt(s / static_cast<double>(c)) : 0.0;
}

Run arm_run(const std::string& name, const ArmScenario& s, const ArmSimOptions& o, bool must) {
  ArmScenario r = s;
  r.options = o;
  r.name = name;
  ExperimentResult x = run_arm_scenario(r);
  Run run = std::move(x.runs.front());
  run.must_be_stable = must;
  return run;
}

}  // namespace

ExperimentResult arm_7dof(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "arm-7dof";
  e.title = "7-DOF arm: decentralised joint SMC with the model's C and g underestimated by 20 %";
  e.reference = "thesis 5.5, Fig. 5.9-5.10";
  ArmScenario s = embedded_arm7_scenario();
  ArmSimOptions base = s.options;
  base.duration *= o.duration_scale;
  base.substeps = o.substeps;
  const int n = static_cast<int>(s.plant.links.size());
  ArmSimOptions no_smc = base, sign = base;
  no_smc.controller = ArmControllerKind::kJointImpedance;
  sign.controller = ArmControllerKind::kJointSmc;
  sign.smc_law = ArmSlidingLaw::kFirstOrder;
  sign.smc_switching = tc::Switching::kSign;
  e.runs.push_back(arm_run("no_smc", s, no_smc, false));
  e.runs.push_back(arm_run("sta_ismc", s, base, true));
  e.runs.push_back(arm_run("sign_smc", s, sign, false));

  // The controller's model as the run builds it, at the initial pose: B exact, n scaled.
  const KdlArm plant(s.plant), model_arm(s.model);
  const KdlRobotModel<7, 3> kdl(model_arm);
  const NonlinearScaledModel<7, 3> ctrl(kdl, base.model_nonlinear_scale);
  Eigen::Matrix<double, 7, 1> q0 = s.center, qd0 = 2.0 * std::numbers::pi * s.frequency * s.amplitude, n_ctrl, n_true;
  Eigen::Matrix<double, 7, 7> B_ctrl;
  Eigen::MatrixXd B_true(7, 7);
  Eigen::VectorXd nt(7);
  ctrl.inertia(q0, B_ctrl);
  ctrl.nonlinear_terms(q0, qd0, n_ctrl);
  plant.inertia(q0, B_true);
  plant.nonlinear_terms(q0, qd0, nt);
  n_true = nt;
  const double B_err = (B_ctrl - B_true).cwiseAbs().maxCoeff();
  const double n_ratio_err = (n_ctrl - base.model_nonlinear_scale * n_true).cwiseAbs().maxCoeff();
  e.runs[1].metrics["model_check"] = {{"max_abs_B_error", B_err}, {"max_abs_n_minus_scaled_n", n_ratio_err}};

  // Per joint: max |q_ref - q| (the ideal is the reference: the impedance (5.4) with no external
  // torque, started on it), over the whole run and after the initial transient.
  const double t_tr = 0.5 * o.duration_scale, tend = base.duration;
  auto per_joint = [&](const Run& r, double t0) {
    std::vector<double> v;
    for (int j = 1; j <= n; ++j) v.push_back(max_abs_window(r.trace, r.trace[fmt::format("e{}", j)], t0, tend));
    return v;
  };
  const std::vector<double> e_no = per_joint(e.runs[0], 0.0), e_sta = per_joint(e.runs[1], 0.0),
                            e_sta_tr = per_joint(e.runs[1], t_tr), e_sign = per_joint(e.runs[2], 0.0);
  auto list = [](const std::vector<double>& v) {
    std::string r;
    for (std::size_t i = 0; i < v.size(); ++i) r += (i ? ", " : "") + g4(v[i]);
    return r;
  };
  const double max_no = *std::max_element(e_no.begin(), e_no.end()), max_sta_tr = *std::max_element(e_sta_tr.begin(), e_sta_tr.end());
  int drifting = 0;
  for (double x : e_no) drifting += x > 0.01;
  const double du_no = torque_step_rms(e.runs[0].trace, n, t_tr), du_sta = torque_step_rms(e.runs[1].trace, n, t_tr),
               du_sign = torque_step_rms(e.runs[2].trace, n, t_tr);
  std::vector<double> tau_max;
  for (int j = 1; j <= n; ++j)
    tau_max.push_back(max_abs_window(e.runs[1].trace, e.runs[1].trace[fmt::format("tau{}", j)], 0.0, tend));
  for (std::size_t i = 0; i < 3; ++i) e.runs[i].metrics["torque_step_rms_after_transient"] = i == 0 ? du_no : i == 1 ? du_sta : du_sign;

  e.table.push_back({"controller's model", "n_hat = 0.8 n (C qd + g), B exact", fmt::format(
                         "n_hat = {} n, inertial scale {}: max |B_hat - B| = {}, max |n_hat - {} n| = {} at q0",
                         num(s.nonlinear_scale), num(s.inertial_scale), g4(B_err), num(base.model_nonlinear_scale), g4(n_ratio_err)),
                     "from the scenario file"});
  e.table.push_back({"max |q_ref - q| per joint [rad], no SMC", "drift on joints 1-4 and 6, not 5 and 7 (Fig. 5.9)", list(e_no),
                     "a different arm (see setup)"});
  e.table.push_back({"the same, STA + ISMC", "\"almost identical\" to the ideal but a short transient", list(e_sta), ""});
  e.table.push_back({fmt::format("the same after {} s, STA + ISMC", num(t_tr)), "", list(e_sta_tr), ""});
  e.table.push_back({"the same, sign SMC K = " + num(sign.smc_K), "(not in the thesis)", list(e_sign), "chattering reference"});
  e.table.push_back({fmt::format("RMS torque increment per sample after {} s [N m], no SMC / STA / sign", num(t_tr)),
                     "STA \"almost chattering free\" (Fig. 5.10)", g4(du_no) + " / " + g4(du_sta) + " / " + g4(du_sign), ""});
  e.table.push_back({"max |tau| per joint [N m], STA + ISMC", "inside the joint torque limits", list(tau_max),
                     "the model file states no torque limits: not checked"});

  e.claims.push_back({"without SMC the 20 % error in n makes the joints drift from the ideal impedance (taken as: max error > 0.01 rad "
                      "on most joints)",
                      2 * drifting > n, fmt::format("{} of {} joints beyond 0.01 rad, largest {} rad", drifting, n, g4(max_no))});
  e.claims.push_back({fmt::format("with STA + ISMC the joints follow the ideal impedance but a short initial transient (taken as: after "
                                  "{} s every joint's error below 10 % of the no-SMC run's largest)",
                                  num(t_tr)),
                      max_sta_tr < 0.1 * max_no, "largest " + g4(max_sta_tr) + " rad against " + g4(max_no) + " rad"});
  e.claims.push_back({"the STA torques are almost chattering free (taken as: RMS torque increment within 3x the smooth no-SMC "
                      "controller's and below the sign SMC's)",
                      du_sta < 3.0 * du_no && du_sta < du_sign,
                      "no SMC " + g4(du_no) + ", STA " + g4(du_sta) + ", sign " + g4(du_sign) + " N m"});

  const ArmLink& l7 = s.plant.links.back();
  e.setup = fmt::format(
      "Scenario file `{}` (compiled into the built-in; `teletune simulate {}` runs the same) on `{}` ({} joints, {}). "
      "The controller's model: nonlinear_scale {} (n_hat = {} (C qd + g)) and inertial_scale {} (B exact), viscous joint "
      "friction ({} N m s/rad on joint 7) compensated with the exact model. Joint impedance (5.4) Bbar = {} I, Cbar = {} I, "
      "gbar = {} I, T = {} ms, RK4 at T/{}; reference: sines of {} Hz about [{}] with amplitudes [{}] rad, started on the "
      "reference. Runs: `no_smc` (v = v^eq of (5.7), the thesis's 'without SMC'), `sta_ismc` (the file: super-twisting "
      "k1 = {}, k2 = {} on Sigma = sigma - sigma(t0), ISMC {}), `sign_smc` (sign law, K = {} rad/s^2, chattering reference). "
      "The ideal response is the reference itself (no external torque, started on it).",
      embedded::kArm7SmcPath, embedded::kArm7SmcPath, embedded::kArm7Path, n, s.plant.name, num(s.nonlinear_scale),
      num(s.nonlinear_scale), num(s.inertial_scale), num(l7.friction), num(base.smc_Bbar), num(base.smc_Cbar), num(base.smc_gbar),
      num(base.T * 1e3), base.substeps, num(s.frequency), list(std::vector<double>(s.center.data(), s.center.data() + n)),
      list(std::vector<double>(s.amplitude.data(), s.amplitude.data() + n)), num(base.smc_k1), num(base.smc_k2),
      base.smc_integral_sliding ? "on" : "off", num(sign.smc_K));
  e.deviations = fmt::format(
      "The thesis's arm is the ABB YuMi right arm (its data omitted there); ours is `{}` ({}), so the per-joint pattern "
      "of Fig. 5.9 (which joints drift) is not comparable, only the with/without-SMC contrast. The thesis gives neither "
      "its STA gains nor its reference; ours are the file's. The model error is the thesis's (n_hat = {} n, B exact). "
      "At T = {} ms the discrete STA leaves a torque ripple: its RMS increment per sample is {}x the smooth no-SMC "
      "controller's (and {}x below the sign SMC's); lower k1, k2 smooth the torque at the cost of tracking (the "
      "gains are a choice: the thesis states none)",
      embedded::kArm7Path, s.plant.name, num(s.nonlinear_scale), num(base.T * 1e3), g4(du_sta / du_no), g4(du_sign / du_sta));
  PlotSpec pe{"joint tracking error q_ref - q", "t [s]", "rad", {}, {}};
  PlotSpec pt{"joint torques, STA + ISMC", "t [s]", "N m", {}, {}};
  for (int j = 1; j <= n; ++j) {
    pe.series.push_back({0, fmt::format("e{}", j), fmt::format("no SMC, joint {}", j), "t", true});
    pe.series.push_back({1, fmt::format("e{}", j), fmt::format("STA, joint {}", j)});
    pt.series.push_back({1, fmt::format("tau{}", j), fmt::format("joint {}", j)});
  }
  e.plots = {pe, pt};
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
