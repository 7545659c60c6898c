#include <array>

#include "experiments_common.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/tuning/profiles.hpp"
#include "teletune/tuning/tuner.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------------- 5 variable impedance
// Thesis 4.5 (Fig. 4.19-4.23, d = 1 s): the slave switches from a transparent profile H to the
// stable profile L when the passivity observer's energy trend falls below -Ebar in contact. Here L
// and H are what `teletune tune` writes for this very problem (lib/tuning in-process: L the
// default robust optimum of (4.23), H = S L with S from force fidelity (4.31)), and the scheduler
// is the runtime ImpedanceScheduler with its slave-side observer (master signals from the delayed
// packet). The two-state parameters are the CLI defaults of `tune --switch-*`; a robustness map
// over Ebar, tau and dwell says where the thesis's claims hold.
namespace {

constexpr double kSharper = 0.05;

struct Claims {
  std::array<bool, 4> holds{};
  int two_state_in_window = 0;
  double window = 0;
  bool all() const { return holds[0] && holds[1] && holds[2] && holds[3]; }
};

// The four claims of Fig. 4.20-4.23 from the runs fixed L, fixed H and two-state.
Claims evaluate(const Run& fixed_L, const Run& fixed_H, const Run& two_state, double duration) {
  Claims c;
  c.window = std::min(fixed_H.verdict_time, duration);
  for (const auto& t : two_state.metrics["bounce_times"]) c.two_state_in_window += t.get<double>() < c.window ? 1 : 0;
  c.holds[0] = c.two_state_in_window < fixed_H.metrics["bounces"].get<int>();
  // "sharper": a peak at least kSharper above fixed L's (a 0.1 % difference is the same impact)
  c.holds[1] = two_state.metrics["peak_contact_force"].get<double>() >
               (1.0 + kSharper) * fixed_L.metrics["peak_contact_force"].get<double>();
  c.holds[2] = two_state.verdict == Verdict::kStable && fixed_H.verdict == Verdict::kUnstable;
  c.holds[3] = fixed_L.verdict == Verdict::kStable && two_state.verdict == Verdict::kStable;
  return c;
}

std::string list(const std::vector<double>& v) {
  std::string r;
  for (std::size_t i = 0; i < v.size(); ++i) r += (i ? ", " : "") + num(v[i]);
  return r;
}

}  // namespace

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
  // The design problem of this scenario, solved as `teletune tune` solves it.
  tuning::TuneOptions to;
  to.kp = s.channel.kp;
  to.kf = s.channel.kf;
  to.d = s.channel.delay;
  to.mm = 1.0;
  to.km = 4.0;
  to.gate_delay = s.T;  // as tune does: the file's loader checks L at d + T
  const tuning::TuneResult tr = tuning::tune(to);
  tuning::ProfileOptions po;
  po.env.be = s.wall.damping;
  po.env.ke = s.wall.stiffness;
  const tuning::ProfilesResult pr = tuning::make_profiles(tr.params, po);
  s.master.controller.target = {pr.L.mm, pr.L.bm, pr.L.km};
  const tc::ImpedanceProfile L{pr.L.ms, pr.L.bs, pr.L.ks}, H{pr.H.ms, pr.H.bs, pr.H.ks};
  const tuning_file::SwitchingParams cli{};  // the defaults of tune --switch-energy/--switch-dwell
  auto& va = s.adaptation;
  va.two_state.H = va.continuous.H = H;
  va.two_state.L = va.continuous.L = L;
  // The thesis's observer for 4.5 is the non-conservative energy (4.4.2) with the trend of 4.4.1;
  // the runtime scheduler computes it at the slave from the delayed packet. The scheduler's
  // default observer (total energy as received, slave_received) runs beside it.
  va.observer = AdaptationObserver::kNonConservative;
  va.two_state.E_bar = cli.energy_threshold;
  va.two_state.recover_fraction = cli.recover_fraction;
  va.two_state.dwell = cli.dwell;
  struct V {
    const char* name;
    AdaptationMode mode;
    const tc::ImpedanceProfile* fixed;
    bool must;
    AdaptationObserver obs;
  };
  const AdaptationObserver nc = AdaptationObserver::kNonConservative, sr = AdaptationObserver::kSlaveReceived;
  const V vs[] = {{"fixed_L", AdaptationMode::kFixed, &L, true, nc},
                  {"fixed_H", AdaptationMode::kFixed, &H, false, nc},
                  {"continuous", AdaptationMode::kContinuous, nullptr, false, nc},
                  {"two_state", AdaptationMode::kTwoState, nullptr, true, nc},
                  {"two_state_slave_received", AdaptationMode::kTwoState, nullptr, false, sr}};
  for (const V& v : vs) {
    TeleopScenario r = s;
    r.adaptation.mode = v.mode;
    r.adaptation.observer = v.obs;
    if (v.fixed) r.slave.controller.target = {v.fixed->ms, v.fixed->bs, v.fixed->ks};
    e.runs.push_back(teleop_run(v.name, r, v.must));
  }
  const network::StabilityBand& bL = pr.metrics_L.band;
  const network::StabilityBand& bH = pr.metrics_H.band;
  e.setup = fmt::format(
      "Wall-contact world of Fig. 4.3 ({} N/m, {} N s/m at {} m) with a constant delay d = {} s, kp = {}, kf = {}, "
      "ideal impedance devices (inverse dynamics with exact estimates, as chapter 4's network model assumes), f_e "
      "sensor {}/(s + {}). Profiles: what `teletune tune --delay {} --kp {} --kf {}` designs for this problem "
      "(lib/tuning in-process; objective {}, bm <= {}, ms >= {}, master mass {} kg and stiffness {} N/m carried, "
      "margin and curve constraint at d + T): master {{{}, {}, {}}}, L = {{ms {}, bs {}, ks {}}} (band [{}, {}] "
      "rad/s, (4.19) bound {} N/m), H = S L with S = {} from force fidelity (4.31, {} within {} dB over [{}, {}] "
      "rad/s; achieved {} dB{}): H = {{{}, {}, {}}} (band at d: [{}, {}] rad/s). Scheduler: the runtime "
      "ImpedanceScheduler, master signals from the delayed packet: observer '{}' (the thesis's non-conservative energy "
      "(4.33)-(4.37) of 4.4.2, computed at the slave; runs fixed_L ... two_state) and, in run two_state_slave_received, "
      "its default 'slave_received' (total energy E^m(t - d) + E^s(t)); trend tau = {} s; two-state with the CLI defaults of `tune` "
      "(--switch-energy Ebar = {} J, recover fraction {}, --switch-dwell {} s); continuous: the defaults of "
      "ContinuousAdaptationConfig.",
      num(s.wall.stiffness), num(s.wall.damping), num(s.wall.position), num(s.channel.delay), num(s.channel.kp),
      num(s.channel.kf), num(s.slave.force_sensor_bandwidth), num(s.slave.force_sensor_bandwidth), num(to.d),
      num(to.kp), num(to.kf), tuning::to_string(to.objective), num(to.bm_max), num(to.ms_min), num(to.mm), num(to.km),
      num(pr.L.mm), num(pr.L.bm), num(pr.L.km), num(pr.L.ms), num(pr.L.bs), num(pr.L.ks), g4(bL.w1), g4(bL.w2),
      g4(bL.ks_bound), g4(pr.scale), tuning::to_string(po.fidelity), num(po.tolerance_db), num(po.wlo), num(po.whi),
      g4(pr.metrics_H.kt_deviation_db), pr.target_met ? "" : ", target NOT met", num(H.ms), num(H.bs), num(H.ks),
      g4(bH.w1), g4(bH.w2), to_string(va.observer), num(va.trend_tau), num(va.two_state.E_bar),
      num(va.two_state.recover_fraction), num(va.two_state.dwell));
  int bounces[5];
  double peak[5];
  for (std::size_t i = 0; i < 5; ++i) {
    bounces[i] = e.runs[i].metrics["bounces"].get<int>();
    peak[i] = e.runs[i].metrics["peak_contact_force"].get<double>();
    e.table.push_back({std::string("bounces / peak f_e [N] / verdict, ") + vs[i].name,
                       i == 0   ? "smooth, stable, poor rendering"
                       : i == 1 ? "renders the impact, then bounces"
                       : i == 2 ? "stable but passive/active oscillation"
                       : i == 3 ? "renders the impact, then no bounces (centralised observer)"
                                : "(the thesis's observer is centralised)",
                       std::to_string(bounces[i]) + " / " + g4(peak[i]) + " / " + to_string(e.runs[i].verdict),
                       e.runs[i].verdict == Verdict::kStable ? "" : e.runs[i].verdict_reason});
  }
  e.table.push_back({"profile switches / time in L [s], two_state", "H until the energy trend falls, then L",
                     std::to_string(e.runs[3].metrics["profile_switches"].get<int>()) + " / " +
                         g4(e.runs[3].metrics["time_in_L"].get<double>()),
                     ""});
  const Claims c = evaluate(e.runs[0], e.runs[1], e.runs[3], s.duration);
  e.claims.push_back({"two-state contact force bounces fewer times than fixed H over the same time (Fig. 4.22)", c.holds[0],
                      fmt::format("over [0, {}] s (fixed H {}): two-state {}, fixed H {}; two-state {} over the whole {} s run",
                                  g4(c.window), std::isfinite(e.runs[1].verdict_time) ? "left its bounds there" : "full run",
                                  c.two_state_in_window, bounces[1], bounces[3], num(s.duration))});
  e.claims.push_back({"two-state renders the impact more sharply than fixed L (peak force at least " + num(100 * kSharper) +
                          " % higher)",
                      c.holds[1],
                      "two-state " + g4(peak[3]) + " N, fixed L " + g4(peak[0]) + " N"});
  e.claims.push_back({"two-state stays stable where fixed H does not (Fig. 4.22: H bounces, two-state settles)", c.holds[2],
                      std::string("two-state ") + to_string(e.runs[3].verdict) + ", fixed H " + to_string(e.runs[1].verdict) +
                          (e.runs[1].verdict == Verdict::kUnstable ? " (" + e.runs[1].verdict_reason + ")" : "")});
  e.claims.push_back({"fixed L and two-state are stable", c.holds[3],
                      std::string(to_string(e.runs[0].verdict)) + ", " + to_string(e.runs[3].verdict)});
  const Claims csr = evaluate(e.runs[0], e.runs[1], e.runs[4], s.duration);
  {
    std::string failed;
    const char* names[4] = {"fewer bounces than fixed H", "sharper than fixed L", "stable where fixed H is not",
                            "stable"};
    for (int i = 0; i < 4; ++i)
      if (!csr.holds[static_cast<std::size_t>(i)]) failed += (failed.empty() ? "" : ", ") + std::string(names[i]);
    e.claims.push_back({"the same four claims with the scheduler's default observer slave_received", csr.all(),
                        failed.empty() ? "all four hold"
                                       : "fails: " + failed + " (two-state " + std::to_string(csr.two_state_in_window) +
                                             " bounces in the window, " + to_string(e.runs[4].verdict) + ")"});
  }

  // Robustness map: the four claims together, over Ebar x tau x dwell, for both slave-side observers.
  std::string map_text;
  if (o.sweeps) {
    const std::vector<double> ebar = {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0};
    const std::vector<double> taus = {0.25, 0.5, 1.0, 2.0, 4.0};
    const std::vector<double> dwells = {0.0, 0.2, 0.5, 1.0};
    for (AdaptationObserver obs : {AdaptationObserver::kSlaveReceived, AdaptationObserver::kNonConservative}) {
      int held = 0, total = 0;
      std::vector<int> held_e(ebar.size(), 0);
      std::array<int, 4> per_claim{};
      for (std::size_t ie = 0; ie < ebar.size(); ++ie)
        for (double tau : taus)
          for (double dw : dwells) {
            TeleopScenario r = s;
            r.adaptation.mode = AdaptationMode::kTwoState;
            r.adaptation.observer = obs;
            r.adaptation.two_state.E_bar = ebar[ie];
            r.adaptation.trend_tau = tau;
            r.adaptation.two_state.dwell = dw;
            const Run ts = teleop_run("map", r);
            const Claims cg = evaluate(e.runs[0], e.runs[1], ts, s.duration);
            const bool ok = cg.all();
            for (std::size_t k = 0; k < 4; ++k) per_claim[k] += cg.holds[k];
            held += ok;
            held_e[ie] += ok;
            ++total;
          }
      const int per_e = static_cast<int>(taus.size() * dwells.size());
      std::string row, band;
      std::vector<double> robust;
      for (std::size_t ie = 0; ie < ebar.size(); ++ie) {
        row += (ie ? ", " : "") + num(ebar[ie]) + " J: " + std::to_string(held_e[ie]) + "/" + std::to_string(per_e);
        if (held_e[ie] == per_e) robust.push_back(ebar[ie]);
      }
      const double frac = total ? static_cast<double>(held) / total : 0.0;
      const std::string key = std::string("claims_hold_fraction_") + to_string(obs);
      e.runs[3].metrics[key] = frac;
      e.runs[3].metrics[std::string("robust_ebar_") + to_string(obs)] = robust;
      const bool cli_in = std::find(robust.begin(), robust.end(), cli.energy_threshold) != robust.end();
      e.table.push_back({std::string("fraction of the (Ebar, tau, dwell) grid where all four claims hold, observer ") +
                             to_string(obs),
                         "(the thesis shows one run)", g4(frac) + " (" + std::to_string(held) + " of " + std::to_string(total) + ")",
                         fmt::format("per claim (fewer bounces, sharper, stable where H is not, stable): {}, {}, {}, {} of {}; "
                                     "all four, per Ebar: ",
                                     per_claim[0], per_claim[1], per_claim[2], per_claim[3], total) +
                             row});
      map_text += fmt::format(
          " Observer '{}': the claims hold on {} of {} grid points ({}); {}.", to_string(obs), held, total, g4(frac),
          robust.empty() ? "no Ebar of the grid makes them hold for every tau and dwell: there is no robust band"
                         : "they hold for every tau and dwell at Ebar in {" + list(robust) + "} J, the robust band of this grid; "
                               "the CLI default --switch-energy " + num(cli.energy_threshold) + " J " +
                               (cli_in ? "lies in it" : "does NOT lie in it"));
    }
    const double fnc = e.runs[3].metrics["claims_hold_fraction_non_conservative"].get<double>();
    e.claims.push_back({"the four claims hold on most of the Ebar x tau x dwell grid (not only at a hand-picked point), "
                        "non-conservative observer",
                        fnc >= 0.5, "fraction " + g4(fnc) + " (at least 0.5 asked); slave_received: " +
                                        g4(e.runs[3].metrics["claims_hold_fraction_slave_received"].get<double>())});
    map_text = fmt::format(" Robustness map: Ebar in {{{}}} J, tau in {{{}}} s, dwell in {{{}}} s (two-state run per point; "
                           "fixed L and H shared).",
                           list(ebar), list(taus), list(dwells)) +
               map_text;
  }
  PlotSpec pf{"contact force", "t [s]", "N", {}, {}};
  for (std::size_t i = 0; i < 5; ++i) pf.series.push_back({i, "fe", vs[i].name});
  e.plots = {pf,
             PlotSpec{"positions (two-state)", "t [s]", "m", {{3, "xm", "master"}, {3, "xs", "slave"}}, {s.wall.position}},
             PlotSpec{"profile (0 = H, 1 = L)", "t [s]", "-", {{3, "profile", "two-state"}, {4, "profile", "two-state, slave_received"}, {2, "profile", "continuous rho"}}, {}}};
  e.deviations = fmt::format(
      "The thesis gives no profile values, Ebar, tau or observer details; here every one is what the toolkit itself "
      "would hand a user for this problem (tune's L and H, the CLI's switching defaults, the runtime scheduler). "
      "Verdict on the thesis's claim with these: {} of {} claims reproduced at the defaults with the non-conservative "
      "observer, {} of {} with slave_received.{} The thesis's observer is centralised (4.4.2 with d known); a real "
      "slave has the master's signals only through the delayed packet, which is what both observers here use. Continuous adaptation (our law: the thesis describes it "
      "only in words) runs on the same observer",
      static_cast<int>(c.holds[0]) + c.holds[1] + c.holds[2] + c.holds[3], c.holds.size(),
      static_cast<int>(csr.holds[0]) + csr.holds[1] + csr.holds[2] + csr.holds[3], csr.holds.size(), map_text);
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
