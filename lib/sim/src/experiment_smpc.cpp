#include "experiments_common.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------------------------ 3 smpc
ExperimentResult smpc(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "smpc";
  e.title = "Sliding-mode MPC: fixed versus adaptive reaching function";
  e.reference = "thesis 3.8, Fig. 3.23-3.24";
  const double dur = 20.0, t_step = 10.0 * o.duration_scale;
  constexpr double kStep = 5.0, kK = 2.0, kPhi = 0.05, kVlow = -1.0, kVhigh = 1.0;
  for (bool adaptive : {false, true}) {
    TeleopScenario s = master_alone(o, dur);
    s.op.shape = ForceShape::kStep;
    s.op.amplitude = kStep;
    s.op.start = t_step;
    s.metrics_start = t_step;
    auto& c = s.master.controller;
    c.kind = ControllerKind::kSmpc;
    c.law.switching = tc::Switching::kSaturation;
    c.law.K = kK;
    c.law.phi = kPhi;
    c.law.v_low = kVlow;
    c.law.v_high = kVhigh;
    c.law.adaptive_reaching = adaptive;
    e.runs.push_back(teleop_run(adaptive ? "adaptive" : "fixed", s));
  }
  e.setup = fmt::format(
      "Table 3.1 master, {} N step of f_h at {} s, {} s, T = {} ms, QP (3.69) with the box {} <= v^eq <= {} m/s^2 (the box "
      "on v^eq, as in the text's simulation), sliding term -K sat(Sigma/phi), K = {} m/s^2, phi = {} m/s. Fixed: lambda = "
      "sigma(t0) (3.63); adaptive: lambda' = v^eq - v_imp (3.70). 'v' is the commanded acceleration v^eq + v^smc, "
      "'x''' the plant's.",
      num(kStep), num(t_step), num(dur * o.duration_scale), num(master_alone(o, dur).T * 1e3), num(kVlow), num(kVhigh), num(kK),
      num(kPhi));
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
                     "the plant's acceleration follows from the Table 3.1 errors (deviations): the limit binds the command"});
  const double tol = 0.02;
  e.claims.push_back({"adaptive SMPC keeps its control action v within [-1, 1] m/s^2; fixed ISMC violates it (Fig. 3.24a)",
                      vmax[1] <= 1.0 + tol && vmax[0] > 1.0 + tol,
                      "adaptive max |x''| " + g4(amax[1]) + ", max |v| " + g4(vmax[1]) + "; fixed max |v| " + g4(vmax[0]) +
                          " (tolerance " + g4(tol) + ")"});
  e.plots = {PlotSpec{"commanded acceleration v", "t [s]", "m/s^2", {{0, "v_m", "fixed"}, {1, "v_m", "adaptive"}}, {-1.0, 1.0}},
             PlotSpec{"position", "t [s]", "m", {{0, "xm", "fixed"}, {1, "xm", "adaptive"}, {0, "x_ideal", "ideal", "t", true}}, {}}};
  const DeviceSpec dv = table31_device();
  e.deviations = fmt::format(
      "The claim is on the commanded acceleration v (Fig. 3.24a's control action). The plant's own acceleration with the "
      "adaptive scheme reaches {} m/s^2: after inverse dynamics with the Table 3.1 errors x'' = {} v + {} x', and once "
      "lambda absorbs the constraint the sliding term no longer rejects that mismatch (the thesis notes the tracking "
      "degrades when the constraint is active). The box applies to v^eq as in the text's simulation; "
      "box_includes_smc applies it to the total as printed in (3.69)",
      g4(amax[1]), num(dv.controller.estimate.m_hat / dv.m), num((dv.controller.estimate.b_hat - dv.b) / dv.m));
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
