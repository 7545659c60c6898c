#include "experiments_common.hpp"

namespace teletune::sim::detail {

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

}  // namespace teletune::sim::detail
