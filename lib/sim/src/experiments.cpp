#include "teletune/sim/experiments.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/control/task_smc.hpp"
#include "teletune/sim/arm2dof.hpp"

namespace teletune::sim {
namespace {

namespace tc = teletune::control;

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
std::string g4(double v) { return std::isfinite(v) ? fmt("%.4g", v) : std::string("inf"); }

// --- trace helpers
std::size_t first_at(const std::vector<double>& t, double t0) {
  return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t0 - 1e-12) - t.begin());
}
double rms_window(const Trace& tr, const std::vector<double>& y, double t0, double t1) {
  const auto& t = tr["t"];
  double s = 0;
  std::size_t n = 0;
  for (std::size_t i = first_at(t, t0); i < t.size() && t[i] <= t1; ++i, ++n) s += y[i] * y[i];
  return n ? std::sqrt(s / static_cast<double>(n)) : 0.0;
}
double std_window(const Trace& tr, const std::vector<double>& y, double t0, double t1) {
  const auto& t = tr["t"];
  double s = 0, s2 = 0;
  std::size_t n = 0;
  for (std::size_t i = first_at(t, t0); i < t.size() && t[i] <= t1; ++i, ++n) {
    s += y[i];
    s2 += y[i] * y[i];
  }
  if (n < 2) return 0.0;
  const double m = s / static_cast<double>(n);
  return std::sqrt(std::max(0.0, (s2 - static_cast<double>(n) * m * m) / static_cast<double>(n - 1)));
}
double max_abs_window(const Trace& tr, const std::vector<double>& y, double t0, double t1) {
  const auto& t = tr["t"];
  double m = 0;
  for (std::size_t i = first_at(t, t0); i < t.size() && t[i] <= t1; ++i) m = std::max(m, std::fabs(y[i]));
  return m;
}
std::vector<double> diff(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  return d;
}

Run teleop_run(const std::string& name, const TeleopScenario& s, bool must_be_stable = true) {
  TeleopResult r = simulate_teleop(s);
  Run run;
  run.name = name;
  run.trace = std::move(r.trace);
  run.metrics = metrics_json(r.metrics);
  if (!r.runtime_notes.empty()) run.metrics["runtime_controllers"] = r.runtime_notes;  // what the robot runs
  run.verdict = r.verdict;
  run.verdict_reason = r.verdict_reason;
  run.verdict_time = r.verdict_time;
  run.must_be_stable = must_be_stable;
  return run;
}

void finish(ExperimentResult& e) {
  e.verdict = Verdict::kStable;
  for (const auto& r : e.runs)
    if (r.must_be_stable && r.verdict == Verdict::kUnstable) {
      e.verdict = Verdict::kUnstable;
      e.verdict_reason += (e.verdict_reason.empty() ? "" : "; ") + r.name + ": " + r.verdict_reason;
    }
  if (e.verdict == Verdict::kStable)
    for (const auto& r : e.runs)
      if (r.must_be_stable && r.verdict == Verdict::kDrifted) {
        e.verdict = Verdict::kDrifted;
        e.verdict_reason += (e.verdict_reason.empty() ? "" : "; ") + r.name + ": " + r.verdict_reason;
      }
  if (e.verdict == Verdict::kStable) e.verdict_reason = "every run expected to be stable is stable";
}

// Table 3.1 master: real b = 2, m = 1; estimated b = 2.6, m = 1.2; desired 1, 4, 4.
DeviceSpec table31_device() {
  DeviceSpec d;
  d.m = 1.0;
  d.b = 2.0;
  d.controller.estimate = {1.2, 2.6};
  d.controller.target = {1.0, 4.0, 4.0};
  return d;
}

TeleopScenario master_alone(const ExperimentOptions& o, double duration) {
  TeleopScenario s;
  s.slave_enabled = false;
  s.duration = duration * o.duration_scale;
  s.substeps = o.substeps;
  s.master = table31_device();
  s.channel.kf = 0.0;
  return s;
}

// ------------------------------------------------------------------------------ 1 chattering
ExperimentResult chattering(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "chattering";
  e.title = "Chattering comparison on the Table 3.1 master";
  e.reference = "thesis 3.6, Tables 3.2-3.3, Fig. 3.17-3.19";
  const double dur = 20.0, t_step = 10.0 * o.duration_scale;
  TeleopScenario base = master_alone(o, dur);
  base.op.shape = ForceShape::kStep;
  base.op.amplitude = 5.0;
  base.op.start = t_step;
  base.metrics_start = t_step;
  struct V {
    const char* name;
    ControllerKind kind;
    tc::Switching sw;
    bool chatter;
  };
  const V vs[] = {{"sigmoid_smc", ControllerKind::kSmc, tc::Switching::kSigmoid, false},
                  {"sta", ControllerKind::kSta, tc::Switching::kSign, false},
                  {"suboptimal", ControllerKind::kSuboptimal, tc::Switching::kSign, false},
                  {"sign_smc", ControllerKind::kSmc, tc::Switching::kSign, true}};
  for (const V& v : vs) {
    TeleopScenario s = base;
    s.name = v.name;
    auto& c = s.master.controller;
    c.kind = v.kind;
    c.law.switching = v.sw;
    c.law.K = 2.0;
    c.law.phi = 0.01;
    c.law.k1 = 5.0;
    c.law.k2 = 20.0;
    c.law.u_max = 10.0;
    c.law.alpha_star = 0.5;
    e.runs.push_back(teleop_run(v.name, s));
  }
  {  // sampled nominal reference: the impedance law at T = 4 ms on an exactly known plant
    TeleopScenario s = base;
    s.master.controller.kind = ControllerKind::kImpedance;
    s.master.controller.estimate = {s.master.m, s.master.b};
    e.runs.push_back(teleop_run("nominal_reference", s));
  }
  e.setup =
      "Master (3.5) with Table 3.1 (m = 1 kg, b = 2 N s/m; estimates 1.2, 2.6; desired 1, 4, 4), T = 4 ms, "
      "ISMC on, 5 N step of f_h at 10 s, 20 s. The thesis gives no gains; ours: sigmoid SMC K = 2 m/s^2, "
      "phi = 0.01 m/s; STA k1 = 5, k2 = 20; suboptimal U_max = 10, alpha* = 0.5 (Levant order 1 on Sigma); "
      "sign SMC K = 2. K = 2 exceeds the bound (3.48) ~ (eta_max + 0.2 v_eq,max)/1.2 ~ 1.3 m/s^2 for this step "
      "(|eta| = 0.6 |x'| <= 0.55, |v_eq| <= 5). RMS error over 10-20 s against the 'nominal_reference' run: the "
      "desired impedance as the same 4 ms impedance controller realises it on an exactly known plant (the "
      "sampling alone puts ~5e-4 m RMS between the continuous ideal and any 4 ms loop; that figure is reported "
      "too, as rms_error_continuous_ideal). Control std of f_m over 15-20 s (after the transient).";
  const double tq = 15.0 * o.duration_scale, tend = dur * o.duration_scale;
  std::vector<double> rms(4), sd(4);
  for (std::size_t i = 0; i < 4; ++i) {
    const Trace& tr = e.runs[i].trace;
    rms[i] = rms_window(tr, diff(tr["xm"], e.runs[4].trace["xm"]), t_step, tend);
    sd[i] = std_window(tr, tr["fm"], tq, tend);
    e.runs[i].metrics["rms_error_step"] = rms[i];
    e.runs[i].metrics["rms_error_continuous_ideal"] = rms_window(tr, diff(tr["xm"], tr["x_ideal"]), t_step, tend);
    e.runs[i].metrics["control_std_after_transient"] = sd[i];
  }
  const char* thesis_rms[] = {"1.3534e-4", "6.4577e-5", "4.5434e-4", "(not tabulated; Fig. 3.10 shows chattering)"};
  const char* thesis_std[] = {"4.7595e-5", "0.0151", "0.0282", "(not tabulated)"};
  for (std::size_t i = 0; i < 4; ++i) {
    e.table.push_back({std::string("RMS error [m], ") + vs[i].name, thesis_rms[i], g4(rms[i]), ""});
    e.table.push_back({std::string("control std [N], ") + vs[i].name, thesis_std[i], g4(sd[i]), ""});
  }
  e.claims.push_back({"STA tracks best: RMS(STA) < RMS(sigmoid) < RMS(suboptimal) (Table 3.2)",
                      rms[1] < rms[0] && rms[0] < rms[2],
                      "STA " + g4(rms[1]) + ", sigmoid " + g4(rms[0]) + ", suboptimal " + g4(rms[2]) + " m"});
  e.claims.push_back({"control std: sigmoid < STA < suboptimal (Table 3.3)", sd[0] < sd[1] && sd[1] < sd[2],
                      "sigmoid " + g4(sd[0]) + ", STA " + g4(sd[1]) + ", suboptimal " + g4(sd[2]) + " N"});
  e.claims.push_back({"plain sign SMC at T = 4 ms chatters: its control std exceeds every continuous law's",
                      sd[3] > std::max({sd[0], sd[1], sd[2]}), "sign SMC " + g4(sd[3]) + " N"});
  PlotSpec p1{"position error against the sampled nominal impedance", "t [s]", "m", {}, {}};
  PlotSpec p2{"control force f_m", "t [s]", "N", {}, {}};
  for (std::size_t i = 0; i < 4; ++i) {
    e.runs[i].trace.add("err");
    e.runs[i].trace["err"] = diff(e.runs[i].trace["xm"], e.runs[4].trace["xm"]);
    p1.series.push_back({i, "err", vs[i].name});
    p2.series.push_back({i, "fm", vs[i].name});
  }
  e.plots = {p1, p2};
  e.deviations =
      "The ordering of Tables 3.2 and 3.3 is reproduced; absolute values differ. The thesis does not give its gains, "
      "its reference trajectory or the window of its RMS, so ours are choices: against the continuous ideal every 4 ms "
      "loop carries ~5e-4 m RMS of pure sampling lag (rms_error_continuous_ideal), which is why the error is measured "
      "against the sampled nominal loop. Our RMS values are 2-4x the thesis's; the sigmoid's control std (4.7e-5 N) "
      "matches Table 3.3 (4.76e-5 N), STA's and the suboptimal's are 3-5x larger (their ripple scales with k2 and "
      "U_max, chosen here for tracking)";
  finish(e);
  return e;
}

// ------------------------------------------------------------------------------------ 2 ismc
ExperimentResult ismc(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "ismc";
  e.title = "Integral sliding mode removes the reaching phase";
  e.reference = "thesis 3.7, Fig. 3.20-3.21";
  const double dur = 6.0;
  for (bool on : {false, true}) {
    TeleopScenario s = master_alone(o, dur);
    s.master.x0 = 1.0;
    auto& c = s.master.controller;
    c.kind = ControllerKind::kSmc;
    c.law.switching = tc::Switching::kSigmoid;
    c.law.K = 2.0;
    c.law.phi = 0.05;
    c.integral_sliding = on;
    e.runs.push_back(teleop_run(on ? "ismc" : "standard_smc", s));
  }
  e.setup =
      "Table 3.1 master from x(0) = [1 0], f_h = 0, sigmoid SMC K = 2 m/s^2, phi = 0.05 m/s, T = 4 ms; standard "
      "surface sigma (3.29) against the integral surface Sigma = sigma - sigma(t0) (3.63). x_ideal is the desired "
      "impedance from the same initial state.";
  double reach[2] = {0, 0}, maxerr[2] = {0, 0}, s0[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const Trace& tr = e.runs[static_cast<std::size_t>(i)].trace;
    const auto& sg = tr["sigma_m"];
    const auto& t = tr["t"];
    s0[i] = sg.empty() ? 0.0 : std::fabs(sg[0]);
    // reaching time: first time |Sigma| falls below 2 phi
    reach[i] = 0.0;
    for (std::size_t k = 0; k < sg.size(); ++k)
      if (std::fabs(sg[k]) < 0.1) {
        reach[i] = t[k];
        break;
      }
    maxerr[i] = max_abs_window(tr, diff(tr["xm"], tr["x_ideal"]), 0.0, dur);
    e.runs[static_cast<std::size_t>(i)].metrics["reaching_time"] = reach[i];
    e.runs[static_cast<std::size_t>(i)].metrics["sigma_at_t0"] = s0[i];
    e.runs[static_cast<std::size_t>(i)].metrics["max_error_to_ideal"] = maxerr[i];
  }
  e.table.push_back({"|Sigma(t0)| [m/s], standard / ISMC", "> 0 / 0 (Fig. 3.21a)", g4(s0[0]) + " / " + g4(s0[1]), ""});
  e.table.push_back({"reaching time [s], standard / ISMC", "visible reaching phase / none (Fig. 3.21a)",
                     g4(reach[0]) + " / " + g4(reach[1]), "first time |Sigma| < 0.1 m/s"});
  e.table.push_back({"max |x - x_ideal| [m], standard / ISMC", "ISMC tracks the ideal from t0 (Fig. 3.20)",
                     g4(maxerr[0]) + " / " + g4(maxerr[1]), ""});
  e.claims.push_back({"ISMC starts on the surface (Sigma(t0) = 0) and follows the ideal impedance from t0",
                      s0[1] < 1e-9 && maxerr[1] < 0.1 * maxerr[0],
                      "max error ISMC " + g4(maxerr[1]) + " m vs standard " + g4(maxerr[0]) + " m"});
  e.plots = {PlotSpec{"position", "t [s]", "m", {{0, "xm", "standard SMC"}, {1, "xm", "ISMC"}, {1, "x_ideal", "ideal", "t", true}}, {}},
             PlotSpec{"sliding variable", "t [s]", "m/s", {{0, "sigma_m", "standard sigma"}, {1, "sigma_m", "ISMC Sigma"}}, {0.0}},
             PlotSpec{"phase plane", "x [m]", "x' [m/s]", {{0, "vm", "standard", "xm"}, {1, "vm", "ISMC", "xm"}}, {}}};
  e.deviations =
      "None in kind: the thesis shows the effect in figures only; the reaching time depends on K (sigma(t0) / K for the "
      "sign law)";
  finish(e);
  return e;
}

// ------------------------------------------------------------------------------------ 3 smpc
ExperimentResult smpc(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "smpc";
  e.title = "Sliding-mode MPC: fixed versus adaptive reaching function";
  e.reference = "thesis 3.8, Fig. 3.23-3.24";
  const double dur = 20.0, t_step = 10.0 * o.duration_scale;
  for (bool adaptive : {false, true}) {
    TeleopScenario s = master_alone(o, dur);
    s.op.shape = ForceShape::kStep;
    s.op.amplitude = 5.0;
    s.op.start = t_step;
    s.metrics_start = t_step;
    auto& c = s.master.controller;
    c.kind = ControllerKind::kSmpc;
    c.law.switching = tc::Switching::kSaturation;
    c.law.K = 2.0;
    c.law.phi = 0.05;
    c.law.v_low = -1.0;
    c.law.v_high = 1.0;
    c.law.adaptive_reaching = adaptive;
    e.runs.push_back(teleop_run(adaptive ? "adaptive" : "fixed", s));
  }
  e.setup =
      "Table 3.1 master, 5 N step of f_h at 10 s, QP (3.69) with the box -1 <= v^eq <= 1 m/s^2 (the box on v^eq, "
      "as in the text's simulation), sliding term -K sat(Sigma/phi), K = 2 m/s^2, phi = 0.05 m/s. Fixed: lambda = "
      "sigma(t0) (3.63); adaptive: lambda' = v^eq - v_imp (3.70). 'v' is the commanded acceleration v^eq + v^smc, "
      "'x''' the plant's.";
  double vmax[2], amax[2];
  for (int i = 0; i < 2; ++i) {
    const Trace& tr = e.runs[static_cast<std::size_t>(i)].trace;
    vmax[i] = max_abs_window(tr, tr["v_m"], t_step, dur * o.duration_scale);
    amax[i] = max_abs_window(tr, tr["am"], t_step, dur * o.duration_scale);
    e.runs[static_cast<std::size_t>(i)].metrics["max_abs_v"] = vmax[i];
    e.runs[static_cast<std::size_t>(i)].metrics["max_abs_acceleration"] = amax[i];
  }
  e.table.push_back({"max |v| after the step [m/s^2], fixed", "exceeds 1 (Fig. 3.24a)", g4(vmax[0]), ""});
  e.table.push_back({"max |v| after the step [m/s^2], adaptive", "within [-1, 1] (Fig. 3.24a)", g4(vmax[1]), ""});
  e.table.push_back({"max |x''| [m/s^2], fixed / adaptive", "(not shown)", g4(amax[0]) + " / " + g4(amax[1]),
                     "the plant's acceleration is 1.2 v + 0.6 x' (Table 3.1 errors): the limit binds the command"});
  const double tol = 0.02;
  e.claims.push_back({"adaptive SMPC keeps its control action v within [-1, 1] m/s^2; fixed ISMC violates it (Fig. 3.24a)",
                      vmax[1] <= 1.0 + tol && vmax[0] > 1.0 + tol,
                      "adaptive max |x''| " + g4(amax[1]) + ", max |v| " + g4(vmax[1]) + "; fixed max |v| " + g4(vmax[0]) +
                          " (tolerance " + g4(tol) + ")"});
  e.plots = {PlotSpec{"commanded acceleration v", "t [s]", "m/s^2", {{0, "v_m", "fixed"}, {1, "v_m", "adaptive"}}, {-1.0, 1.0}},
             PlotSpec{"position", "t [s]", "m", {{0, "xm", "fixed"}, {1, "xm", "adaptive"}, {0, "x_ideal", "ideal", "t", true}}, {}}};
  e.deviations =
      "The claim is on the commanded acceleration v (Fig. 3.24a's control action). The plant's own acceleration with the "
      "adaptive scheme reaches 1.18 m/s^2: after inverse dynamics with the Table 3.1 errors x'' = 1.2 v + 0.6 x', and once "
      "lambda absorbs the constraint the sliding term no longer rejects that mismatch (the thesis notes the tracking "
      "degrades when the constraint is active). The box applies to v^eq as in the text's simulation; "
      "box_includes_smc applies it to the total as printed in (3.69)";
  finish(e);
  return e;
}

// -------------------------------------------------------------------------------- 4 wall contact
TeleopScenario wall_contact_scenario(const ExperimentOptions& o) {
  TeleopScenario s;
  s.name = "wall-contact";
  s.description = "Fig. 4.3: no delay, SMC on both devices, 5 N sine at 0.2 rad/s, wall at 0.1 m (6e5 N/m, 100 N s/m)";
  s.duration = 40.0 * o.duration_scale;
  s.substeps = o.substeps;
  s.master = table31_device();
  s.slave = table31_device();
  for (DeviceSpec* d : {&s.master, &s.slave}) {
    d->controller.kind = ControllerKind::kSmc;
    d->controller.law.switching = tc::Switching::kSigmoid;
    d->controller.law.K = 2.0;
    d->controller.law.phi = 0.05;
  }
  s.slave.controller.target = {1.0, 20.0, 100.0};
  s.slave.force_sensor_bandwidth = 30.0;
  s.channel.kp = 1.0;
  s.channel.kf = 1.0;
  s.wall.enabled = true;
  s.wall.position = 0.1;
  s.wall.stiffness = 6e5;
  s.wall.damping = 100.0;
  s.op.shape = ForceShape::kSine;
  s.op.amplitude = 5.0;
  s.op.frequency = 0.2;
  return s;
}

double free_motion_rms(const Trace& tr, double kp, double xe) {
  double s = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < tr.rows(); ++i)
    if (tr["xs"][i] < xe - 0.01 && tr["xm_d"][i] * kp < xe - 0.01) {
      const double e = tr["xs"][i] - kp * tr["xm_d"][i];
      s += e * e;
      ++n;
    }
  return n ? std::sqrt(s / static_cast<double>(n)) : 0.0;
}

ExperimentResult wall_contact(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "wall-contact";
  e.title = "Wall contact without delay";
  e.reference = "thesis 4.2.1, Fig. 4.3";
  TeleopScenario s = wall_contact_scenario(o);
  e.runs.push_back(teleop_run("filtered_force_sensor", s));
  TeleopScenario raw = s;
  raw.slave.force_sensor_bandwidth = kInf;
  e.runs.push_back(teleop_run("ideal_force_sensor", raw, false));
  e.setup =
      "Table 3.1 devices for master and slave, sigmoid SMC (K = 2, phi = 0.05) on both, master impedance 1, 4, 4, "
      "slave 1, 20, 100, kp = kf = 1, d = 0, T = 4 ms, RK4 at 0.4 ms; wall (2.10) at 0.1 m, 6e5 N/m, 100 N s/m; "
      "operator 5 N sine at 0.2 rad/s, 40 s. Run 'filtered_force_sensor' measures f_e through 30/(s + 30); "
      "'ideal_force_sensor' samples the raw wall force.";
  for (auto& r : e.runs) r.metrics["free_motion_tracking_rms"] = free_motion_rms(r.trace, s.channel.kp, s.wall.position);
  const auto& m0 = e.runs[0].metrics;
  const auto& m1 = e.runs[1].metrics;
  e.table.push_back({"verdict (filtered sensor)", "no oscillation on master or slave", to_string(e.runs[0].verdict),
                     e.runs[0].verdict_reason});
  e.table.push_back({"free-motion tracking RMS [m]", "negligible", g4(m0["free_motion_tracking_rms"].get<double>()), ""});
  e.table.push_back({"max penetration [m]", "(figure only)", g4(m0["max_penetration"].get<double>()), ""});
  e.table.push_back({"bounces after the first impact", "none visible", std::to_string(m0["bounces"].get<int>()), ""});
  e.table.push_back({"verdict (ideal sampled sensor)", "(not simulated)", to_string(e.runs[1].verdict),
                     e.runs[1].verdict_reason + "; bounces " + std::to_string(m1["bounces"].get<int>())});
  e.claims.push_back({"without delay the contact is stable and free-motion tracking is negligible",
                      e.runs[0].verdict == Verdict::kStable && m0["free_motion_tracking_rms"].get<double>() < 0.01,
                      "filtered-sensor run " + std::string(to_string(e.runs[0].verdict))});
  e.plots = {PlotSpec{"positions", "t [s]", "m", {{0, "xm", "master"}, {0, "xs", "slave"}}, {0.1}},
             PlotSpec{"contact force", "t [s]", "N", {{0, "fe", "f_e (filtered sensor)"}, {1, "fe", "f_e (ideal sensor)", "t", true}}, {}}};
  e.deviations =
      "With the raw wall force sampled at 4 ms (run ideal_force_sensor) the contact is not stable: the slave law feeds "
      "f_e back through a zero-order hold (its -f_e/mbar_s term and the k_f f_e^dd of (3.12)), and a 1 kg slave on a "
      "6e5 N/m wall rings at 775 rad/s, at the Nyquist rate of a 4 ms loop; the sampled feedback is active and the "
      "bounces kick the master (kf = 1) without end. The thesis's statement (absolute stability without delay) comes "
      "from the continuous-time network analysis, which ignores sampling. Measuring f_e through a 30 rad/s first-order "
      "sensor filter restores a stable contact; the first impact still shows a train of small rebounds (counted with a "
      "0.2 mm gap)";
  finish(e);
  return e;
}

// ------------------------------------------------------------------------- 5 variable impedance
ExperimentResult variable_impedance(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "variable-impedance";
  e.title = "Variable slave impedance with d = 1 s";
  e.reference = "thesis 4.5, Fig. 4.20-4.23";
  TeleopScenario s = wall_contact_scenario(o);
  s.name = "variable-impedance";
  s.duration = 40.0 * o.duration_scale;
  s.channel.delay = 1.0;
  s.channel.kf = 0.3;
  for (DeviceSpec* d : {&s.master, &s.slave}) {
    d->controller.kind = ControllerKind::kImpedance;
    d->controller.estimate = {d->m, d->b};
  }
  s.master.controller.target = {1.0, 4.0, 4.0};
  const tc::ImpedanceProfile L{1.0, 20.0, 20.0}, H{1.0, 60.0, 400.0};
  auto& va = s.adaptation;
  va.two_state.H = va.continuous.H = H;
  va.two_state.L = va.continuous.L = L;
  // Thesis 4.5: d constant and known, so a centralised observer of the non-conservative energy
  // (4.4.2) with the trend of 4.4.1. Ebar = 1.2 J: the middle of the band [1.0, 1.3] J where, for
  // every trend tau in [0.5, 4] s and dwell in [0, 1] s, all four claims below hold (sweep in the
  // deviations); H renders the contact for about 0.45 s, and L is in place before the 1 s-delayed
  // force throws the master back.
  va.observer = AdaptationObserver::kNonConservative;
  va.two_state.E_bar = 1.2;
  va.two_state.dwell = 0.2;
  va.trend_tau = 1.0;
  struct V {
    const char* name;
    AdaptationMode mode;
    const tc::ImpedanceProfile* fixed;
    bool must;
  };
  const V vs[] = {{"fixed_L", AdaptationMode::kFixed, &L, true},
                  {"fixed_H", AdaptationMode::kFixed, &H, false},
                  {"continuous", AdaptationMode::kContinuous, nullptr, false},
                  {"two_state", AdaptationMode::kTwoState, nullptr, true}};
  for (const V& v : vs) {
    TeleopScenario r = s;
    r.adaptation.mode = v.mode;
    if (v.fixed) r.slave.controller.target = {v.fixed->ms, v.fixed->bs, v.fixed->ks};
    e.runs.push_back(teleop_run(v.name, r, v.must));
  }
  e.setup =
      "Wall-contact world of Fig. 4.3 with a constant known delay d = 1 s, kp = 1, kf = 0.3, ideal impedance "
      "devices (inverse dynamics with exact estimates, as chapter 4's network model assumes), master 1, 4, 4, "
      "f_e sensor 30/(s + 30). The thesis gives no profile values; ours: L = {1, 20, 20} (stable), "
      "H = {1, 60, 400} (scaled up for transparency). Observer (4.5: d known, hence centralised): trend "
      "(leaky peak, tau = 1 s) of the non-conservative energy E_nc = E^m + E^s - E_c^m - E_c^s (4.33)-(4.37), "
      "E_c^s with the slave's current profile and x~_s = x_s - kp x_m^d; two-state Ebar = 1.2 J, dwell 0.2 s; "
      "continuous: rho from max(0, -trend) with the defaults of ContinuousAdaptationConfig.";
  int bounces[4];
  double peak[4];
  for (std::size_t i = 0; i < 4; ++i) {
    bounces[i] = e.runs[i].metrics["bounces"].get<int>();
    peak[i] = e.runs[i].metrics["peak_contact_force"].get<double>();
    e.table.push_back({std::string("bounces / peak f_e [N] / verdict, ") + vs[i].name,
                       i == 0   ? "smooth, stable, poor rendering"
                       : i == 1 ? "renders the impact, then bounces"
                       : i == 2 ? "stable but passive/active oscillation"
                                : "renders the impact, then no bounces",
                       std::to_string(bounces[i]) + " / " + g4(peak[i]) + " / " + to_string(e.runs[i].verdict), ""});
  }
  // Fixed H goes unstable and its run stops there: compare the bounces over the same time span.
  const double window = std::min(e.runs[1].verdict_time, s.duration);
  int ts_in_window = 0;
  for (const auto& t : e.runs[3].metrics["bounce_times"]) ts_in_window += t.get<double>() < window ? 1 : 0;
  e.claims.push_back({"two-state contact force bounces fewer times than fixed H over the same time (Fig. 4.22)",
                      ts_in_window < bounces[1],
                      fmt::format("over [0, {:.4g}] s (fixed H {}): two-state {}, fixed H {}; two-state {} over the "
                                  "whole {:.4g} s run",
                                  window, std::isfinite(e.runs[1].verdict_time) ? "left its bounds there" : "full run",
                                  ts_in_window, bounces[1], bounces[3], s.duration)});
  e.claims.push_back({"two-state renders the impact more sharply than fixed L (higher peak force)", peak[3] > peak[0],
                      "two-state " + g4(peak[3]) + " N, fixed L " + g4(peak[0]) + " N"});
  e.claims.push_back({"two-state stays stable where fixed H does not (Fig. 4.22: H bounces, two-state settles)",
                      e.runs[3].verdict == Verdict::kStable && e.runs[1].verdict == Verdict::kUnstable,
                      std::string("two-state ") + to_string(e.runs[3].verdict) + ", fixed H " + to_string(e.runs[1].verdict) +
                          (e.runs[1].verdict == Verdict::kUnstable ? " (" + e.runs[1].verdict_reason + ")" : "")});
  e.claims.push_back({"fixed L and two-state are stable", e.runs[0].verdict == Verdict::kStable &&
                                                              e.runs[3].verdict == Verdict::kStable,
                      std::string(to_string(e.runs[0].verdict)) + ", " + to_string(e.runs[3].verdict)});
  PlotSpec pf{"contact force", "t [s]", "N", {}, {}};
  for (std::size_t i = 0; i < 4; ++i) pf.series.push_back({i, "fe", vs[i].name});
  e.plots = {pf,
             PlotSpec{"positions (two-state)", "t [s]", "m", {{3, "xm", "master"}, {3, "xs", "slave"}}, {0.1}},
             PlotSpec{"profile (0 = H, 1 = L)", "t [s]", "-", {{3, "profile", "two-state"}, {2, "profile", "continuous rho"}}, {}}};
  e.deviations =
      "Ebar, tau and the observer are ours (the thesis gives none). With the slave-side observer of the total energy "
      "(E^m(t - d) + E^s(t), the master's energy as received through the channel) no Ebar in [0.005, 0.5] J, tau in "
      "[0.25, 4] s or dwell in [0, 1] s gives two-state fewer bounces than fixed H over [0, 10.46] s (6 or 7 against "
      "5): that energy only falls once the 1 s-delayed force has thrown the master back, so L comes too late. The "
      "thesis's own choice for 4.5, a centralised observer of the non-conservative energy (4.4.2) with d known, sees "
      "the coupling term -int kp f_e xm'^d grow from the first contact. Sweep of Ebar (two-state bounces over [0, "
      "10.46] s, all four claims held?): 0.05-0.1 J: 1 bounce but L comes before H has rendered the force (peak "
      "below fixed L's); 0.2-0.4 J: 4-5; 0.5-0.9 J: depends on tau/dwell; 1.0-1.3 J: 2-3 bounces and all claims "
      "hold for every tau in {0.5, 1, 2, 4} s and dwell in {0, 0.2, 0.5, 1} s; 1.5-3 J: fails for short tau or "
      "large Ebar. Ebar = 1.2 J is the middle of that band: H holds about 0.45 s of contact, then L; the master "
      "swings to about -1.2 m instead of -8 m. The peak force of every run is that of a re-impact after a swing (the "
      "first impact peaks alike, about 120 N, whatever the profile). Continuous adaptation (our law: the thesis "
      "describes it only in words) is driven by the same observer: stable, but it bounces 17 times in 40 s";
  finish(e);
  return e;
}

// ----------------------------------------------------------------------------- 6 predictive SMC
ExperimentResult predictive(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "predictive-smc";
  e.title = "Predictive SMC against a 12 ms actuator delay";
  e.reference = "thesis 5.6, Fig. 5.11-5.13";
  const double dur = 10.0;
  struct V {
    const char* name;
    double delay;
    int D;
  };
  const V vs[] = {{"no_delay", 0.0, 0}, {"delay_plain_smc", 0.012, 0}, {"delay_predictive_smc", 0.012, 3}};
  for (const V& v : vs) {
    TeleopScenario s = master_alone(o, dur);
    s.op.shape = ForceShape::kStep;
    s.op.amplitude = 5.0;
    s.op.start = 1.0 * o.duration_scale;
    auto& c = s.master.controller;
    c.kind = ControllerKind::kPredictiveSmc;
    c.law.switching = tc::Switching::kSign;
    c.law.K = 10.0;
    c.law.delay_steps = v.D;
    s.master.actuator.delay = v.delay;
    e.runs.push_back(teleop_run(v.name, s, v.D > 0 || v.delay == 0.0));  // plain SMC with delay: shown to cycle
  }
  e.setup =
      "Table 3.1 master, sign SMC K = 10 m/s^2, 5 N step at 1 s, 10 s; the actuator applies the force 12 ms = 3 "
      "samples late. Predictive SMC switches on Sigma_hat(k+3|k) (5.43), the D-step predictor re-derived for "
      "D = 3 (predictive_smc.hpp). Limit-cycle amplitude: peak-to-peak of Sigma and of x - x_ideal over the last "
      "2 s.";
  double spp[3], epp[3];
  for (auto& r : e.runs) {  // sigma' by backward difference, for the phase plane of Fig. 5.11
    const auto& sg = r.trace["sigma_m"];
    std::vector<double> rate(sg.size(), 0.0);
    for (std::size_t k = 1; k < sg.size(); ++k) rate[k] = (sg[k] - sg[k - 1]) / 0.004;
    r.trace.add("sigma_rate");
    r.trace["sigma_rate"] = rate;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    spp[i] = e.runs[i].metrics["sigma_pp_master"].get<double>();
    epp[i] = e.runs[i].metrics["error_pp_master"].get<double>();
    e.table.push_back({std::string("limit cycle p-p Sigma [m/s] / x error [m], ") + vs[i].name,
                       i == 0 ? "(reference)" : i == 1 ? "limit cycle (Fig. 5.11)" : "almost removed (Fig. 5.13)",
                       g4(spp[i]) + " / " + g4(epp[i]), ""});
  }
  e.claims.push_back({"the 12 ms delay creates a limit cycle; predictive SMC shrinks it (Fig. 5.13)",
                      spp[1] > 2 * spp[0] && spp[2] < 0.5 * spp[1],
                      "p-p Sigma: no delay " + g4(spp[0]) + ", plain " + g4(spp[1]) + ", predictive " + g4(spp[2])});
  e.plots = {PlotSpec{"sliding variable phase plane (Fig. 5.11)", "Sigma [m/s]", "Sigma' [m/s^2]",
                      {{1, "sigma_rate", "plain SMC", "sigma_m"}, {2, "sigma_rate", "predictive SMC", "sigma_m"}}, {}},
             PlotSpec{"sliding variable", "t [s]", "m/s", {{1, "sigma_m", "plain SMC"}, {2, "sigma_m", "predictive SMC"}}, {}}};
  e.deviations =
      "None in kind. The printed 2-step predictor (5.49)-(5.51) has inconsistent indices and powers of T; the "
      "runtime controller's D-step predictor is re-derived (predictive_smc.hpp) and used with D = 3 (12 ms / 4 ms). The "
      "plain-SMC run with delay is a sustained limit cycle, hence 'unstable' by the verdict rule (not required stable)";
  finish(e);
  return e;
}

// ------------------------------------------------------------------------------------ 7 2-DOF arm
enum class YProfile { kNone, kZero, kTrapezoid };

// Trapezoidal-velocity profile of y: from 0 to `amp` between t0 and t0 + 4 ta (accelerate ta,
// cruise 2 ta, decelerate ta).
void trapezoid(double t, double t0, double ta, double amp, double& y, double& yd, double& ydd) {
  const double vmax = amp / (3.0 * ta), a = vmax / ta;
  const double s = t - t0;
  if (s <= 0) {
    y = yd = ydd = 0;
  } else if (s < ta) {
    y = 0.5 * a * s * s;
    yd = a * s;
    ydd = a;
  } else if (s < 3 * ta) {
    y = 0.5 * a * ta * ta + vmax * (s - ta);
    yd = vmax;
    ydd = 0;
  } else if (s < 4 * ta) {
    const double r = 4 * ta - s;
    y = amp - 0.5 * a * r * r;
    yd = a * r;
    ydd = -a;
  } else {
    y = amp;
    yd = ydd = 0;
  }
}

struct ArmRun {
  bool redundant = false, smc = true, null_space = false;
  YProfile y = YProfile::kNone;
  double duration = 10.0, T = 0.004;
  int substeps = 10;
};

Run arm_run(const std::string& name, const ArmRun& a) {
  const TwoLinkParams real = table51_nominal(), est = table51_estimated();
  Eigen::Vector2d q(-0.5, 1.0), qd = Eigen::Vector2d::Zero();
  const Eigen::Vector2d goal(2.0, -2.0);
  Eigen::Vector2d x0;
  two_link_fk(real, q, x0);
  TwoLinkArm<2> model2(est);
  TwoLinkArm<1> model1(est);
  tc::TaskSmcConfig<2, 2> c2;
  c2.Mbar.setConstant(1.0);
  c2.Dbar.setConstant(4.0);
  c2.Kbar.setConstant(4.0);
  c2.K.setZero();  // the super-twisting law below acts on sigma
  c2.T = a.T;
  c2.mode = tc::EquivalentControl::kInverse;
  tc::TaskSmcConfig<2, 1> c1;
  c1.Mbar.setConstant(1.0);
  c1.Dbar.setConstant(4.0);
  c1.Kbar.setConstant(4.0);
  c1.K.setZero();
  c1.T = a.T;
  c1.mode = tc::EquivalentControl::kQp;
  c1.qp.rows = 1;
  c1.null_space_surface = a.null_space;
  c1.w0 = 1.0;
  tc::TaskSmc<2, 2> smc2(c2, model2);
  tc::TaskSmc<2, 1> smc1(c1, model1);
  tc::SuperTwisting sta[2] = {tc::SuperTwisting({5.0, 40.0}, a.T, "sta1"), tc::SuperTwisting({5.0, 40.0}, a.T, "sta2")};
  const double chi1 = 10.0, chi2 = 10.0;

  Run run;
  run.name = name;
  Trace& tr = run.trace;
  for (const char* c : {"t", "q1", "q2", "x", "y", "x_ideal", "y_ideal", "y_ref", "sigma1", "sigma2", "v1", "v2",
                        "veq1", "veq2", "tau1", "tau2"})
    tr.add(c);
  const long N = static_cast<long>(std::floor(a.duration / a.T + 1e-9));
  const double h = a.T / a.substeps;
  bool diverged = false;
  for (long k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * a.T;
    Eigen::Vector2d x, v, sigma, veq;
    two_link_fk(real, q, x);
    double yp = 0, ydp = 0, yddp = 0;
    if (a.y == YProfile::kTrapezoid) trapezoid(t, 1.0, 1.0, -1.0, yp, ydp, yddp);
    if (!a.redundant) {
      tc::TaskSmcInput<2, 2> in;
      in.q = q;
      in.qd = qd;
      in.x_d = goal;
      smc2.step(in, v);
      sigma = smc2.sigma();
      veq = smc2.v_eq();
    } else {
      Eigen::Matrix2d J;
      Eigen::Vector2d Jdqd;
      two_link_jacobian(est, q, J);
      two_link_jdot_qd(est, q, qd, Jdqd);
      const double bound = tc::gronwall_row_bound(x(1), J.row(1).dot(qd), Jdqd(1), yp, ydp, yddp, chi1, chi2);  // (5.42)
      const Eigen::RowVector2d row = J.row(1);
      smc1.qp().set_row(0, row, bound, bound);
      tc::TaskSmcInput<2, 1> in;
      in.q = q;
      in.qd = qd;
      in.x_d(0) = goal(0);
      smc1.step(in, v);
      sigma = smc1.sigma();
      veq = smc1.v_eq();
    }
    if (a.smc)
      for (int i = 0; i < 2; ++i) v(i) += sta[i].step(sigma(i));
    Eigen::Vector2d tau;
    const Eigen::Vector2d no_ext = Eigen::Vector2d::Zero();
    tc::inverse_dynamics(model2, q, qd, v, no_ext, tau);  // estimated model, no friction
    // ideal: each task coordinate of (5.37) from rest, critically damped (wn = 2)
    const double f = (1.0 + 2.0 * t) * std::exp(-2.0 * t);
    tr["t"].push_back(t);
    tr["q1"].push_back(q(0));
    tr["q2"].push_back(q(1));
    tr["x"].push_back(x(0));
    tr["y"].push_back(x(1));
    tr["x_ideal"].push_back(goal(0) + (x0(0) - goal(0)) * f);
    tr["y_ideal"].push_back(a.redundant ? yp : goal(1) + (x0(1) - goal(1)) * f);
    tr["y_ref"].push_back(yp);
    tr["sigma1"].push_back(sigma(0));
    tr["sigma2"].push_back(sigma(1));
    tr["v1"].push_back(v(0));
    tr["v2"].push_back(v(1));
    tr["veq1"].push_back(veq(0));
    tr["veq2"].push_back(veq(1));
    tr["tau1"].push_back(tau(0));
    tr["tau2"].push_back(tau(1));
    if (!std::isfinite(q.sum() + qd.sum() + tau.sum()) || qd.norm() > 100.0) {
      diverged = true;
      run.verdict = Verdict::kUnstable;
      run.verdict_reason = "joint velocity beyond 100 rad/s (or NaN) at t = " + g4(t) + " s";
      break;
    }
    for (int i = 0; i < a.substeps; ++i) two_link_rk4(real, q, qd, tau, h);
  }
  if (!diverged) run.verdict_reason = "bounded (|qd| <= 100 rad/s)";
  const std::size_t n = tr.rows();
  const double tend = a.duration;
  run.metrics["final_x"] = n ? tr["x"].back() : 0.0;
  run.metrics["final_y"] = n ? tr["y"].back() : 0.0;
  run.metrics["rms_x_to_ideal"] = rms_window(tr, diff(tr["x"], tr["x_ideal"]), 0.0, tend);
  run.metrics["rms_y_to_ideal"] = rms_window(tr, diff(tr["y"], tr["y_ideal"]), 0.0, tend);
  run.metrics["max_abs_y_violation"] = a.redundant ? max_abs_window(tr, diff(tr["y"], tr["y_ref"]), 0.0, tend) : 0.0;
  run.metrics["rms_y_violation"] = a.redundant ? rms_window(tr, diff(tr["y"], tr["y_ref"]), 0.0, tend) : 0.0;
  run.metrics["max_abs_tau"] = std::max(max_abs_window(tr, tr["tau1"], 0, tend), max_abs_window(tr, tr["tau2"], 0, tend));
  return run;
}

ExperimentResult arm_2dof(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "arm-2dof";
  e.title = "2-DOF planar arm: operational-space impedance with and without SMC, redundancy";
  e.reference = "thesis 5.4, Fig. 5.5-5.7, Table 5.1";
  ArmRun base;
  base.duration = 10.0 * o.duration_scale;
  base.substeps = o.substeps;
  ArmRun a = base;
  a.smc = false;
  e.runs.push_back(arm_run("no_smc", a));
  a.smc = true;
  e.runs.push_back(arm_run("sta_ismc", a));
  for (YProfile y : {YProfile::kZero, YProfile::kTrapezoid})
    for (bool ns : {false, true}) {
      ArmRun r = base;
      r.redundant = true;
      r.y = y;
      r.null_space = ns;
      e.runs.push_back(arm_run(std::string(y == YProfile::kZero ? "y_zero" : "y_trapezoid") + (ns ? "_sigma0" : "_no_sigma0"), r));
    }
  e.setup =
      "Arm (5.31)-(5.33) with Table 5.1: real m = 5, 3 kg, I = 1.5, 1 kg m^2, C_fric = diag(18, 18); the controller "
      "knows m = 4, 4, I = 1, 0.7 and no friction. Coriolis matrix: Siciliano et al. (7.83) (same C qd as the printed "
      "(5.31), which is not the skew-symmetric form). q0 = [-0.5, 1] rad, T = 4 ms, RK4 at 0.4 ms, 10 s. Task "
      "impedance Mbar = I, Dbar = 4 I, Kbar = 4 I (5.37) to x* = [2, -2]; inverse dynamics with the estimated "
      "model. SMC: STA k1 = 5, k2 = 40 per joint on sigma_op = J' (S - S(t0)) (5.35). Redundant runs: task x only "
      "(x* = 2) with the QP equivalent control (5.39) and the equality (5.42) on y (chi1 = chi2 = 10), y = 0 or a "
      "trapezoidal profile 0 -> -1 m over 1-5 s; STA on, with or without the null-space term w0 P sigma_0 "
      "(5.27)-(5.30), w0 = 1.";
  const auto& m0 = e.runs[0].metrics;
  const auto& m1 = e.runs[1].metrics;
  e.table.push_back({"final pose without SMC [m]", "[1.608, -0.977]",
                     "[" + g4(m0["final_x"].get<double>()) + ", " + g4(m0["final_y"].get<double>()) + "]", ""});
  e.table.push_back({"final pose with STA + ISMC [m]", "goal [2, -2] tracked (Fig. 5.5)",
                     "[" + g4(m1["final_x"].get<double>()) + ", " + g4(m1["final_y"].get<double>()) + "]", ""});
  e.table.push_back({"RMS (x, y) to the ideal impedance [m], no SMC / STA",
                     "drift / accurate",
                     g4(m0["rms_x_to_ideal"].get<double>()) + ", " + g4(m0["rms_y_to_ideal"].get<double>()) + " / " +
                         g4(m1["rms_x_to_ideal"].get<double>()) + ", " + g4(m1["rms_y_to_ideal"].get<double>()),
                     ""});
  double viol[4];
  for (std::size_t i = 0; i < 4; ++i) {
    viol[i] = e.runs[2 + i].metrics["rms_y_violation"].get<double>();
    e.table.push_back({"RMS / max |y - y_p| [m], " + e.runs[2 + i].name,
                       i % 2 == 0 ? (i < 2 ? "drift (Fig. 5.7a)" : "significant violation (Fig. 5.7b)")
                                  : "much smaller with sigma_0",
                       g4(viol[i]) + " / " + g4(e.runs[2 + i].metrics["max_abs_y_violation"].get<double>()), ""});
  }
  const double err_no = std::hypot(m0["final_x"].get<double>() - 2.0, m0["final_y"].get<double>() + 2.0);
  const double err_sta = std::hypot(m1["final_x"].get<double>() - 2.0, m1["final_y"].get<double>() + 2.0);
  e.claims.push_back({"without SMC the final pose has a large static error; STA + ISMC reaches the goal",
                      err_no > 0.1 && err_sta < 0.1 * err_no,
                      "|x - x*| no SMC " + g4(err_no) + " m, STA " + g4(err_sta) + " m"});
  e.claims.push_back({"the null-space surface sigma_0 reduces the y-constraint violation (both profiles)",
                      viol[1] < viol[0] && viol[3] < viol[2],
                      "y = 0: " + g4(viol[0]) + " -> " + g4(viol[1]) + "; trapezoid: " + g4(viol[2]) + " -> " + g4(viol[3])});
  e.plots = {PlotSpec{"end effector x", "t [s]", "m", {{0, "x", "no SMC"}, {1, "x", "STA + ISMC"}, {1, "x_ideal", "ideal", "t", true}}, {}},
             PlotSpec{"end effector y", "t [s]", "m", {{0, "y", "no SMC"}, {1, "y", "STA + ISMC"}, {1, "y_ideal", "ideal", "t", true}}, {}},
             PlotSpec{"redundancy: y against its constraint", "t [s]", "m",
                      {{2, "y", "y=0, no sigma0"}, {3, "y", "y=0, sigma0"}, {4, "y", "TVP, no sigma0"}, {5, "y", "TVP, sigma0"},
                       {4, "y_ref", "TVP", "t", true}}, {}}};
  e.deviations =
      "Final pose without SMC [1.699, -1.057] against the thesis's [1.608, -0.977]: same direction and size of static "
      "error; the thesis does not state its run length, the ideal-profile time constant or how the estimated model "
      "enters (we use the estimated B, C, g in the inverse dynamics, friction unknown to the controller). The "
      "Coriolis choice does not matter for the motion (same C qd). Redundancy: sigma_0 cuts the y violation by two "
      "orders for both profiles; in our runs the violation without sigma_0 is dominated by the initial transient, so "
      "the trapezoidal profile does not show a larger violation than y = 0 as Fig. 5.7b does";
  finish(e);
  return e;
}

// ------------------------------------------------------------------------------ 8 differentiators
ExperimentResult differentiators(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "differentiators";
  e.title = "Differentiator comparison on f = sin t + 0.01 cos 10t";
  e.reference = "thesis App. A.4, (A.7)-(A.13), Table A.2";
  const double T = 0.004, dur = 10.0 * o.duration_scale, t_conv = std::min(1.0, 0.5 * dur);
  const double noise_power = 1e-5;  // band-limited white noise block: variance = power / sample time
  const double sd = std::sqrt(noise_power / T);
  const char* names[] = {"low_bandwidth", "high_bandwidth", "levant_1", "levant_2"};
  const char* thesis[2][4] = {{"0.4975", "0.0100", "0.0184", "0.0026"}, {"0.5033", "4.5472", "0.1745", "0.1635"}};
  double rmsv[2][4];
  for (int noisy = 0; noisy < 2; ++noisy) {
    tc::DirtyDerivative lf({1.0, T}), hf({100.0, T});
    tc::LevantDifferentiator l1({1, 10.0, T, 1}), l2({2, 10.0, T, 1});
    std::mt19937 rng(42);
    std::normal_distribution<double> nd(0.0, sd);
    Run run;
    run.name = noisy ? "noise" : "no_noise";
    Trace& tr = run.trace;
    for (const char* c : {"t", "f", "df", "low_bandwidth", "high_bandwidth", "levant_1", "levant_2"}) tr.add(c);
    const long N = static_cast<long>(std::floor(dur / T + 1e-9)) + 1;
    for (long k = 0; k < N; ++k) {
      const double t = static_cast<double>(k) * T;
      const double f = std::sin(t) + 0.01 * std::cos(10 * t) + (noisy ? nd(rng) : 0.0);  // (A.7)
      lf.step(f);
      hf.step(f);
      l1.step(f);
      l2.step(f);
      tr["t"].push_back(t);
      tr["f"].push_back(f);
      tr["df"].push_back(std::cos(t) - 0.1 * std::sin(10 * t));  // (A.8)
      tr["low_bandwidth"].push_back(lf.derivative());
      tr["high_bandwidth"].push_back(hf.derivative());
      tr["levant_1"].push_back(l1.estimate(1));
      tr["levant_2"].push_back(l2.estimate(1));
    }
    for (int i = 0; i < 4; ++i) {
      rmsv[noisy][i] = rms_window(tr, diff(tr[names[i]], tr["df"]), t_conv, dur);  // (A.13)
      run.metrics[std::string("rms_") + names[i]] = rmsv[noisy][i];
      run.metrics[std::string("rms_from_0_") + names[i]] = rms_window(tr, diff(tr[names[i]], tr["df"]), 0.0, dur);
    }
    run.verdict_reason = "open loop";
    e.runs.push_back(std::move(run));
  }
  e.setup =
      "f(t) = sin t + 0.01 cos 10t sampled at 4 ms for 10 s; RMS (A.13) of the first-derivative estimate against "
      "(A.8) over 1-10 s, after the differentiators' convergence transient from a zero derivative state (the RMS from "
      "t = 0 is in rms_from_0_*). Linear: Tustin dirty derivatives with pole 1 rad/s (A.10) and 100 rad/s (A.9). "
      "Levant: orders 1 and 2 with L = 10 and Levant's standard coefficients (levant.hpp; Table A.1 lists them in "
      "the opposite order), state started at z0 = f(0), derivatives 0. Noise: Simulink 'band-limited white "
      "noise' of power 1e-5 at 4 ms, i.e. white Gaussian with variance 1e-5/0.004 (sd 0.05), seed 42.";
  for (int i = 0; i < 4; ++i)
    e.table.push_back({std::string("RMS error, ") + names[i] + ", no noise / noise", std::string(thesis[0][i]) + " / " + thesis[1][i],
                       g4(rmsv[0][i]) + " / " + g4(rmsv[1][i]), ""});
  e.claims.push_back({"without noise: Levant 2 < high-bandwidth ~ Levant 1 << low-bandwidth",
                      rmsv[0][3] < rmsv[0][2] && rmsv[0][2] < 0.1 * rmsv[0][0] && rmsv[0][1] < 0.1 * rmsv[0][0], ""});
  e.claims.push_back({"with noise: the high-bandwidth filter is worst; both Levant differentiators beat both linear filters",
                      rmsv[1][1] > std::max({rmsv[1][0], rmsv[1][2], rmsv[1][3]}) &&
                          std::max(rmsv[1][2], rmsv[1][3]) < std::min(rmsv[1][0], rmsv[1][1]),
                      ""});
  e.plots = {PlotSpec{"derivative estimates, no noise", "t [s]", "-",
                      {{0, "df", "exact", "t", true}, {0, "low_bandwidth", "low bw"}, {0, "high_bandwidth", "high bw"}, {0, "levant_1", "Levant 1"}, {0, "levant_2", "Levant 2"}}, {}},
             PlotSpec{"derivative estimates, noise", "t [s]", "-",
                      {{1, "levant_1", "Levant 1"}, {1, "levant_2", "Levant 2"}, {1, "low_bandwidth", "low bw"}, {1, "df", "exact", "t", true}}, {}}};
  e.deviations =
      "RMS over 1-10 s: from t = 0 the Levant estimates start at zero derivative and their convergence transient "
      "dominates (rms_from_0_*). Low- and high-bandwidth filters match Table A.2 (0.501 vs 0.4975, 0.0100 vs 0.0100; "
      "noise 4.69 vs 4.55). Levant order 1 is 2x the thesis's error without noise and order 2 is 7x smaller: we use "
      "Levant's published coefficients (Table A.1 prints them in the opposite order) and the discretisation of "
      "levant.hpp (Euler with Taylor terms); with noise both are within 25 % of Table A.2";
  finish(e);
  return e;
}

}  // namespace

const std::vector<BuiltinInfo>& builtin_experiments() {
  static const std::vector<BuiltinInfo> v = {
      {"chattering", "3.6, Tables 3.2-3.3", "sigmoid SMC, STA, suboptimal and sign SMC on the Table 3.1 master"},
      {"ismc", "3.7, Fig. 3.20-3.21", "reaching phase from x(0) = 1 m with and without ISMC"},
      {"smpc", "3.8, Fig. 3.23-3.24", "SMPC, fixed versus adaptive reaching function, |v^eq| <= 1 m/s^2"},
      {"wall-contact", "4.2.1, Fig. 4.3", "no-delay teleoperation against a 6e5 N/m wall"},
      {"variable-impedance", "4.5, Fig. 4.20-4.23", "d = 1 s: fixed L, fixed H, continuous and two-state adaptation"},
      {"predictive-smc", "5.6, Fig. 5.11-5.13", "12 ms actuator delay: limit cycle with and without prediction"},
      {"arm-2dof", "5.4, Fig. 5.5-5.7", "2-DOF arm, operational-space SMC, redundancy with the null-space surface"},
      {"differentiators", "App. A.4, Table A.2", "linear and Levant differentiators with and without noise"},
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
  if (name == "differentiators") return differentiators(opt);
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
