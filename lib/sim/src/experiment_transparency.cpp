#include "experiments_common.hpp"
#include "teletune/core/grid.hpp"
#include "teletune/network/hybrid.hpp"
#include "teletune/network/transparency.hpp"
#include "teletune/tuning/profiles.hpp"
#include "teletune/tuning/tuner.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------- transparency (4.3)
// Not a simulation: the transmitted impedance Zt (4.28) and force fidelity Kt (4.31) of lib/network
// (transparency.hpp) for the profiles `teletune tune` writes for the README's problem (lib/tuning
// in-process with the CLI's defaults: L the robust optimum of (4.23), H = S L with S from force
// fidelity), against the claims of Fig. 4.12-4.13 and the ideal matrix (4.25)-(4.26).
namespace {

double db(double x) { return 20.0 * std::log10(x); }

// |20 log10 |Zt / (kp kf Ze)|| of p at w (lib/network's Zt, delay-free as in 4.3 unless `delayed`).
double zt_dev_db(const network::PffParams& p, const network::Environment& env, double w, bool delayed = false) {
  network::PffParams q = p;
  if (!delayed) q.d = 0.0;
  const network::HybridMatrix h = network::HybridMatrix::from_pff(q);
  return db(std::abs(network::transmitted_impedance(h, env, w)) / (p.kp * p.kf * std::abs(env.at(w))));
}
// 20 log10 |Kt / kf| of p at w (lib/network's (4.31)), with e^{-sd} when `delayed`.
double kt_db(const network::PffParams& p, const network::Environment& env, double w, bool delayed) {
  network::PffParams q = p;
  if (!delayed) q.d = 0.0;
  const network::HybridMatrix h = network::HybridMatrix::from_pff(q);
  return db(std::abs(network::force_fidelity(h, env, w)) / p.kf);
}

}  // namespace

ExperimentResult transparency(const ExperimentOptions& o) {
  (void)o;
  ExperimentResult e;
  e.name = "transparency";
  e.title = "Transparency of profiles L and H: transmitted impedance and force fidelity (Fig. 4.12-4.13)";
  e.reference = "thesis 4.3, Fig. 4.11-4.13, (4.25)-(4.31)";
  // The README's problem, solved exactly as `teletune tune --kp 1 --kf 0.3 --delay 0.1` does.
  tuning::TuneOptions to;  // kp 1, kf 0.3, d 0.1 s, mm 1, km 0: tune's defaults
  const double sample_time = 0.004;  // tune --sample-time default: the gate delay of the robust design
  to.gate_delay = sample_time;
  const tuning::TuneResult tr = tuning::tune(to);
  tuning::ProfileOptions po;  // band 0.1:10 rad/s, 1 dB, delayed fidelity, Ze = 100 + 6e5/s: tune's defaults
  const tuning::ProfilesResult pr = tuning::make_profiles(tr.params, po);
  tuning::ProfileOptions po_free = po;
  po_free.fidelity = tuning::FidelityModel::kDelayFree;
  const double S_free = tuning::required_scale(pr.L, po_free);
  const tuning::ProfileMetrics mL_free = tuning::profile_metrics(pr.L, po_free), mH_free = tuning::profile_metrics(pr.H, po_free);
  const network::Environment& env = po.env;
  const network::PffParams &L = pr.L, &H = pr.H;

  Run run;
  run.name = "analysis";
  run.verdict_reason = "network analysis (no simulation)";
  // Frequency responses for the figure (lib/network), log-spaced over 1e-2 .. 1e4 rad/s.
  const double w_lo = 1e-2, w_hi = 1e4;
  const std::vector<double> ws = logspace(w_lo, w_hi, 601);
  Trace& t = run.trace;
  for (const char* c : {"logw", "zt_L_db", "zt_H_db", "zt_ideal_db", "kt_L_db", "kt_H_db", "kt_L_free_db", "kt_H_free_db"})
    t.add(c);
  const network::HybridMatrix hL0 = [&] { auto p = L; p.d = 0; return network::HybridMatrix::from_pff(p); }();
  const network::HybridMatrix hH0 = [&] { auto p = H; p.d = 0; return network::HybridMatrix::from_pff(p); }();
  for (double w : ws) {
    t["logw"].push_back(std::log10(w));
    t["zt_L_db"].push_back(db(std::abs(network::transmitted_impedance(hL0, env, w))));
    t["zt_H_db"].push_back(db(std::abs(network::transmitted_impedance(hH0, env, w))));
    t["zt_ideal_db"].push_back(db(L.kp * L.kf * std::abs(env.at(w))));
    t["kt_L_db"].push_back(kt_db(L, env, w, true));
    t["kt_H_db"].push_back(kt_db(H, env, w, true));
    t["kt_L_free_db"].push_back(kt_db(L, env, w, false));
    t["kt_H_free_db"].push_back(kt_db(H, env, w, false));
  }
  // Where Zt stays within the tolerance of kp kf Ze: the widest interval (in decades) of the grid
  // where it does (delay-free, as 4.3); {0, 0} if nowhere.
  const double tol = po.tolerance_db;
  auto within_interval = [&](const network::PffParams& p) {
    std::pair<double, double> best{0.0, 0.0};
    std::size_t i = 0;
    while (i < ws.size()) {
      if (std::fabs(zt_dev_db(p, env, ws[i])) > tol) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j + 1 < ws.size() && std::fabs(zt_dev_db(p, env, ws[j + 1])) <= tol) ++j;
      if (best.second == 0.0 || ws[j] / ws[i] > best.second / best.first) best = {ws[i], ws[j]};
      i = j + 1;
    }
    return best;
  };
  const auto zH = within_interval(H), zL = within_interval(L);
  // The delay's effect on |Zt| over the band (4.3 neglects it): max | |Zt(d)| / |Zt(0)| | in dB.
  auto delay_effect = [&](const network::PffParams& p) {
    double m = 0;
    for (double w : logspace(po.wlo, po.whi, 400)) m = std::max(m, std::fabs(zt_dev_db(p, env, w, true) - zt_dev_db(p, env, w)));
    return m;
  };
  const double dzL = delay_effect(L), dzH = delay_effect(H);
  // (4.26): the ideal matrix (4.25) with the channel delay has eta(w) = cos 2wd - 1 <= 0.
  const network::HybridMatrix hi = network::HybridMatrix::ideal(L.d);
  double eta_err = 0, eta_min = 0;
  for (double w : logspace(1e-2, 1e3, 2000)) {
    const double eta = network::llewellyn_eta(hi, w);
    eta_err = std::max(eta_err, std::fabs(eta - (std::cos(2.0 * w * L.d) - 1.0)));
    eta_min = std::min(eta_min, eta);
  }

  const tuning::ProfileMetrics &mL = pr.metrics_L, &mH = pr.metrics_H;
  run.metrics = {{"scale", pr.scale},
                 {"scale_required_delayed", pr.scale_required},
                 {"scale_required_delay_free", S_free},
                 {"L", {{"zt_deviation_db", mL.zt_deviation_db}, {"kt_deviation_db", mL.kt_deviation_db},
                        {"kt_deviation_db_delay_free", mL_free.kt_deviation_db}, {"z_width", mL.z_width},
                        {"zt_delay_effect_db", dzL}}},
                 {"H", {{"zt_deviation_db", mH.zt_deviation_db}, {"kt_deviation_db", mH.kt_deviation_db},
                        {"kt_deviation_db_delay_free", mH_free.kt_deviation_db}, {"z_width", mH.z_width},
                        {"zt_delay_effect_db", dzH}, {"zt_within_tolerance_from", zH.first},
                        {"zt_within_tolerance_to", zH.second}}},
                 {"ideal_eta_max_error", eta_err},
                 {"ideal_eta_min", eta_min}};

  const std::string band = fmt::format("[{}, {}] rad/s", num(po.wlo), num(po.whi));
  const std::string Ltxt = fmt::format("L = {{ms {}, bs {}, ks {}}}", g4(L.ms), g4(L.bs), g4(L.ks));
  const std::string Htxt = fmt::format("H = {} L = {{ms {}, bs {}, ks {}}}", g4(pr.scale), g4(H.ms), g4(H.bs), g4(H.ks));
  auto iv = [](const std::pair<double, double>& z) {
    return z.second > 0 ? fmt::format("[{}, {}] rad/s", g4(z.first), g4(z.second)) : std::string("nowhere on the grid");
  };
  e.table.push_back({"scale S of H (tune: profiles.H.scale)", "\"scaling up\" by a constant (value not printed)",
                     g4(pr.scale), fmt::format("smallest S with |Kt/kf| within {} dB over {} ({} model, tune's default); "
                                               "delay-free (4.31) needs S = {}",
                                               num(tol), band, tuning::to_string(po.fidelity), g4(S_free))});
  e.table.push_back({"max |Zt / (kp kf Ze)| deviation over " + band + " [dB], L / H (delay-free)",
                     "L \"quite far\" from ideal; H \"close to the ideal one\" (Fig. 4.12)",
                     g4(mL.zt_deviation_db) + " / " + g4(mH.zt_deviation_db), ""});
  e.table.push_back({fmt::format("where |Zt| is within {} dB of kp kf |Ze|, L / H", num(tol)),
                     "H: up to ~500 rad/s (Fig. 4.12)", iv(zL) + " / " + iv(zH),
                     fmt::format("grid {}-{} rad/s", num(w_lo), num(w_hi))});
  e.table.push_back({"max |20 log10 |Kt/kf|| over " + band + " [dB], L / H (tune: kt_deviation_db, delayed)",
                     "L poor, H close to 0 dB (Fig. 4.13)", g4(mL.kt_deviation_db) + " / " + g4(mH.kt_deviation_db),
                     fmt::format("e^{{-sd}} at d = {} s", num(L.d))});
  e.table.push_back({"the same, delay-free (4.31) as in 4.3, L / H", "(as above)",
                     g4(mL_free.kt_deviation_db) + " / " + g4(mH_free.kt_deviation_db), ""});
  e.table.push_back({"Z-width (2.1) over " + band + " [decades], L / H", "(not printed)", g4(mL.z_width) + " / " + g4(mH.z_width), ""});
  e.table.push_back({fmt::format("delay's effect on |Zt| over {} at d = {} s [dB], L / H", band, num(L.d)),
                     "\"marginal\" (4.3, why the delay is left out)", g4(dzL) + " / " + g4(dzH), ""});
  e.table.push_back({"ideal matrix (4.25): max |eta(w) - (cos 2wd - 1)| / min eta", "Lambda = cos 2wd - 1 <= 0 (4.26)",
                     g4(eta_err) + " / " + g4(eta_min), "lib/network's corrected (4.12) on HybridMatrix::ideal"});

  e.claims.push_back({fmt::format("profile L's Zt is \"quite far\" from the ideal over {} (Fig. 4.12; taken as: more than {} dB "
                                  "from kp kf Ze somewhere in the band)", band, num(tol)),
                      mL.zt_deviation_db > tol, Ltxt + ": " + g4(mL.zt_deviation_db) + " dB"});
  const bool zH_close = mH.zt_deviation_db <= tol;
  e.claims.push_back({fmt::format("the scaled profile H's Zt is close to the ideal over the band (Fig. 4.12; taken as: within {} dB "
                                  "over {})", num(tol), band),
                      zH_close, Htxt + ": " + g4(mH.zt_deviation_db) + " dB; within the tolerance on " + iv(zH)});
  e.claims.push_back({"H loses Zt transparency only above ~500 rad/s (Fig. 4.12; taken as: within the tolerance from the band's "
                      "lower end up to 500 rad/s)",
                      zH.second >= 500.0 && zH.first <= po.wlo, "within the tolerance on " + iv(zH)});
  e.claims.push_back({fmt::format("L has poor force fidelity, H's Kt is close to 0 dB (Fig. 4.13; taken as: L beyond, H within {} dB "
                                  "over {}, both Kt models)", num(tol), band),
                      mL.kt_deviation_db > tol && mH.kt_deviation_db <= tol * (1 + 1e-9) &&
                          mL_free.kt_deviation_db > tol && mH_free.kt_deviation_db <= tol * (1 + 1e-9),
                      fmt::format("delayed L {} / H {} dB; delay-free L {} / H {} dB", g4(mL.kt_deviation_db),
                                  g4(mH.kt_deviation_db), g4(mL_free.kt_deviation_db), g4(mH_free.kt_deviation_db))});
  e.claims.push_back({fmt::format("the delay's effect on |Zt| is marginal (4.3; taken as: below {} dB over the band)", num(tol)),
                      std::max(dzL, dzH) < tol, fmt::format("L {} dB, H {} dB", g4(dzL), g4(dzH))});
  e.claims.push_back({"the ideal matrix (4.25) under delay is not absolutely stable: eta = cos 2wd - 1 (4.26)",
                      eta_err < 1e-9 && eta_min < 0, "closed form matched to " + g4(eta_err) + ", min " + g4(eta_min)});
  e.runs.push_back(std::move(run));
  e.setup = fmt::format(
      "The profiles `teletune tune --kp {} --kf {} --delay {}` writes (lib/tuning in-process with the CLI's defaults: "
      "objective {}, bm <= {}, ms >= {}, mm {} kg, km {} N/m, gate at d + T = {} s): master bm = {} N s/m, {} (band "
      "[{}, {}] rad/s) and {} from force fidelity ({} Kt model, |Kt/kf| within {} dB over {}: profiles.H.scale = {}, "
      "kt_deviation_db = {}). Environment (4.29) Ze = {} + {}/s. Zt (4.28) and Kt (4.31) by lib/network "
      "(transparency.hpp) on the PF-F hybrid matrix (4.6)-(4.9); Zt delay-free as in 4.3, Kt with and without "
      "e^{{-sd}}. The ideal Zt of the scaled scheme is kp kf Ze (Ze for kp kf = 1).",
      num(to.kp), num(to.kf), num(to.d), tuning::to_string(to.objective), num(to.bm_max), num(to.ms_min), num(to.mm),
      num(to.km), num(to.d + sample_time), g4(L.bm), Ltxt, g4(mL.band.w1), g4(mL.band.w2), Htxt,
      tuning::to_string(po.fidelity), num(tol), band, g4(pr.scale), g4(mH.kt_deviation_db), num(env.be), num(env.ke));
  e.deviations = fmt::format(
      "The thesis's H is a hand-picked scaling; ours is tune's (S = {} from force fidelity, not from Zt). The "
      "thesis's Fig. 4.12-4.13 give no numbers, so each claim is taken as stated beside it. H's Zt is within {} dB of "
      "kp kf Ze only on {}: at low frequency the slave's stiffness S ks = {} N/m is far below the wall's {} N/m "
      "(the operator feels the slave's spring, |Zt| -> kp kf |Zs|), and at high frequency the master's inertia "
      "(mm = {} kg, |Zt| -> mm w) takes over whatever the scale, so 'close to the ideal up to 500 rad/s' is not "
      "what this H gives. Force fidelity is what S is chosen for, and it is met.",
      g4(pr.scale), num(tol), iv(zH), g4(H.ks), num(env.ke), num(L.mm));
  e.plots = {PlotSpec{"transmitted impedance |Zt| (Fig. 4.12, delay-free)", "log10 w [rad/s]", "dB (N s/m)",
                      {{0, "zt_L_db", "profile L", "logw"}, {0, "zt_H_db", "profile H", "logw"},
                       {0, "zt_ideal_db", "ideal kp kf Ze", "logw", true}},
                      {}},
             PlotSpec{"force fidelity |Kt / kf| (Fig. 4.13)", "log10 w [rad/s]", "dB",
                      {{0, "kt_L_db", "L, e^-sd", "logw"}, {0, "kt_H_db", "H, e^-sd", "logw"},
                       {0, "kt_L_free_db", "L, delay-free", "logw", true}, {0, "kt_H_free_db", "H, delay-free", "logw", true}},
                      {0.0, tol, -tol}}};
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
