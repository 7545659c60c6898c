#include "experiments_common.hpp"

namespace teletune::sim::detail {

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

namespace {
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

}  // namespace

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
  {
    const auto& mc = s.master.controller;
    const auto& sc = s.slave.controller;
    e.setup = fmt::format(
        "Table 3.1 devices for master and slave (m = {} kg, b = {} N s/m; estimates {}, {}), sigmoid SMC (K = {}, phi = {}) "
        "on both, master impedance {}, {}, {}, slave {}, {}, {}, kp = {}, kf = {}, d = {}, T = {} ms, RK4 at {} ms; wall "
        "(2.10) at {} m, {} N/m, {} N s/m; operator {} N sine at {} rad/s, {} s. Run 'filtered_force_sensor' measures f_e "
        "through {}/(s + {}); 'ideal_force_sensor' samples the raw wall force.",
        num(s.master.m), num(s.master.b), num(mc.estimate.m_hat), num(mc.estimate.b_hat), num(mc.law.K), num(mc.law.phi),
        num(mc.target.mbar), num(mc.target.bbar), num(mc.target.kbar), num(sc.target.mbar), num(sc.target.bbar),
        num(sc.target.kbar), num(s.channel.kp), num(s.channel.kf), num(s.channel.delay), num(s.T * 1e3),
        num(s.T / s.substeps * 1e3), num(s.wall.position), num(s.wall.stiffness), num(s.wall.damping), num(s.op.amplitude),
        num(s.op.frequency), num(s.duration), num(s.slave.force_sensor_bandwidth), num(s.slave.force_sensor_bandwidth));
  }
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
  e.deviations = fmt::format(
      "With the raw wall force sampled at {} ms (run ideal_force_sensor) the contact is {}: the slave law feeds "
      "f_e back through a zero-order hold (its -f_e/mbar_s term and the k_f f_e^dd of (3.12)), and a {} kg slave on a "
      "{} N/m wall rings at sqrt(ke/ms) = {} rad/s, against the Nyquist rate pi/T = {} rad/s of the loop; the sampled "
      "feedback is active and the bounces kick the master (kf = {}) without end. The thesis's statement (absolute "
      "stability without delay) comes from the continuous-time network analysis, which ignores sampling. Measuring f_e "
      "through a {} rad/s first-order sensor filter gives a {} contact; the first impact still shows a train of small "
      "rebounds ({} counted)",
      num(s.T * 1e3), to_string(e.runs[1].verdict), num(s.slave.m), num(s.wall.stiffness),
      g4(std::sqrt(s.wall.stiffness / s.slave.m)), g4(M_PI / s.T), num(s.channel.kf), num(s.slave.force_sensor_bandwidth),
      to_string(e.runs[0].verdict), m0["bounces"].get<int>());
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
