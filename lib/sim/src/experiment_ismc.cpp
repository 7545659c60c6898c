#include "experiments_common.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------------------------ 2 ismc
ExperimentResult ismc(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "ismc";
  e.title = "Integral sliding mode removes the reaching phase";
  e.reference = "thesis 3.7, Fig. 3.20-3.21";
  const double dur = 6.0;
  constexpr double kX0 = 1.0, kK = 2.0, kPhi = 0.05;
  for (bool on : {false, true}) {
    TeleopScenario s = master_alone(o, dur);
    s.master.x0 = kX0;
    auto& c = s.master.controller;
    c.kind = ControllerKind::kSmc;
    c.law.switching = tc::Switching::kSigmoid;
    c.law.K = kK;
    c.law.phi = kPhi;
    c.integral_sliding = on;
    e.runs.push_back(teleop_run(on ? "ismc" : "standard_smc", s));
  }
  {
    TeleopScenario s = master_alone(o, dur);  // the runs' scenario, for the setup's numbers
    const DeviceSpec& dv = s.master;
    e.setup = fmt::format(
        "Table 3.1 master (m = {} kg, b = {} N s/m; estimates {}, {}; desired {}, {}, {}) from x(0) = [{} 0], f_h = 0, "
        "sigmoid SMC K = {} m/s^2, phi = {} m/s, T = {} ms, {} s; standard surface sigma (3.29) against the integral "
        "surface Sigma = sigma - sigma(t0) (3.63). x_ideal is the desired impedance from the same initial state.",
        num(dv.m), num(dv.b), num(dv.controller.estimate.m_hat), num(dv.controller.estimate.b_hat),
        num(dv.controller.target.mbar), num(dv.controller.target.bbar), num(dv.controller.target.kbar), num(kX0), num(kK),
        num(kPhi), num(s.T * 1e3), num(s.duration));
  }
  double reach[2] = {0, 0}, maxerr[2] = {0, 0}, s0[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const Trace& tr = e.runs[static_cast<std::size_t>(i)].trace;
    const auto& sg = tr["sigma_m"];
    const auto& t = tr["t"];
    s0[i] = sg.empty() ? 0.0 : std::fabs(sg[0]);
    // reaching time: first time |Sigma| falls below 2 phi
    reach[i] = 0.0;
    for (std::size_t k = 0; k < sg.size(); ++k)
      if (std::fabs(sg[k]) < 2.0 * kPhi) {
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
                     g4(reach[0]) + " / " + g4(reach[1]), "first time |Sigma| < 2 phi = " + num(2.0 * kPhi) + " m/s"});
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

}  // namespace teletune::sim::detail
