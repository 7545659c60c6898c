#include "experiments_common.hpp"

namespace teletune::sim::detail {

// ----------------------------------------------------------------------------- 6 predictive SMC
ExperimentResult predictive(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "predictive-smc";
  e.title = "Predictive SMC against a 12 ms actuator delay";
  e.reference = "thesis 5.6, Fig. 5.11-5.13";
  const double dur = 10.0;
  constexpr double kK = 10.0, kStep = 5.0, kStart = 1.0;
  struct V {
    const char* name;
    double delay;
    int D;
  };
  const V vs[] = {{"no_delay", 0.0, 0}, {"delay_plain_smc", 0.012, 0}, {"delay_predictive_smc", 0.012, 3}};
  for (const V& v : vs) {
    TeleopScenario s = master_alone(o, dur);
    s.op.shape = ForceShape::kStep;
    s.op.amplitude = kStep;
    s.op.start = kStart * o.duration_scale;
    auto& c = s.master.controller;
    c.kind = ControllerKind::kPredictiveSmc;
    c.law.switching = tc::Switching::kSign;
    c.law.K = kK;
    c.law.delay_steps = v.D;
    s.master.actuator.delay = v.delay;
    e.runs.push_back(teleop_run(v.name, s, v.D > 0 || v.delay == 0.0));  // plain SMC with delay: shown to cycle
  }
  const TeleopScenario sc = master_alone(o, dur);
  const double T = sc.T, window = std::min(sc.verdict.window, 0.25 * sc.duration);  // teleop.cpp's p-p window
  e.setup = fmt::format(
      "Table 3.1 master, sign SMC K = {} m/s^2, {} N step at {} s, {} s, T = {} ms; the actuator applies the force {} ms "
      "= {} samples late. Predictive SMC switches on Sigma_hat(k+{}|k) (5.43), the D-step predictor re-derived for "
      "D = {} (predictive_smc.hpp). Limit-cycle amplitude: peak-to-peak of Sigma and of x - x_ideal over the last "
      "{} s.",
      num(kK), num(kStep), num(kStart * o.duration_scale), num(dur * o.duration_scale), num(T * 1e3), num(vs[1].delay * 1e3),
      std::lround(vs[1].delay / T), vs[2].D, vs[2].D, num(window));
  double spp[3], epp[3];
  for (auto& r : e.runs) {  // sigma' by backward difference, for the phase plane of Fig. 5.11
    const auto& sg = r.trace["sigma_m"];
    std::vector<double> rate(sg.size(), 0.0);
    for (std::size_t k = 1; k < sg.size(); ++k) rate[k] = (sg[k] - sg[k - 1]) / T;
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
  e.claims.push_back({"the " + num(vs[1].delay * 1e3) + " ms delay creates a limit cycle; predictive SMC shrinks it (Fig. 5.13)",
                      spp[1] > 2 * spp[0] && spp[2] < 0.5 * spp[1],
                      "p-p Sigma: no delay " + g4(spp[0]) + ", plain " + g4(spp[1]) + ", predictive " + g4(spp[2])});
  e.plots = {PlotSpec{"sliding variable phase plane (Fig. 5.11)", "Sigma [m/s]", "Sigma' [m/s^2]",
                      {{1, "sigma_rate", "plain SMC", "sigma_m"}, {2, "sigma_rate", "predictive SMC", "sigma_m"}}, {}},
             PlotSpec{"sliding variable", "t [s]", "m/s", {{1, "sigma_m", "plain SMC"}, {2, "sigma_m", "predictive SMC"}}, {}}};
  e.deviations = fmt::format(
      "None in kind. The printed 2-step predictor (5.49)-(5.51) has inconsistent indices and powers of T; the "
      "runtime controller's D-step predictor is re-derived (predictive_smc.hpp) and used with D = {} ({} ms / {} ms). The "
      "plain-SMC run with delay is a sustained limit cycle, hence 'unstable' by the verdict rule (not required stable)",
      vs[2].D, num(vs[2].delay * 1e3), num(T * 1e3));
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
