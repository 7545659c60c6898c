#include <random>

#include "experiments_common.hpp"
#include "teletune/network/pff.hpp"
#include "teletune/tuning/tuner.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------- stability-analysis (4.2.2-4.2.3)
// Not a simulation: the network analysis of lib/network (Llewellyn curve of the PF-F scheme) checked
// against three statements of the thesis: the sensitivity of Fig. 4.7-4.10, the conservatism of the
// envelope (4.20)-(4.22), and the optimum of (4.23) against the substituted (4.24).
namespace {

std::string vec(const std::vector<double>& v, std::string (*f)(double)) {
  std::string r;
  for (std::size_t i = 0; i < v.size(); ++i) r += (i ? ", " : "") + f(v[i]);
  return r;
}

double w2_of(const network::PffParams& p) { return network::analyze_pff(p).w2; }

}  // namespace

ExperimentResult stability_analysis(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "stability-analysis";
  e.title = "Stable band: sensitivity (Fig. 4.7-4.10), envelope conservatism, the (4.23) optimum";
  e.reference = "thesis 4.2.1-4.2.3, Fig. 4.6-4.10, (4.19)-(4.24)";
  network::PffParams nom;  // bm 4, ms 1, bs 10, ks 20, kp 1, kf 0.3, d 0.1 s (lib/network's defaults)
  nom.d = 0.1;
  nom.kp = 1.0;
  nom.kf = 0.3;
  Run run;
  run.name = "analysis";
  run.verdict_reason = "network analysis (no simulation)";

  // --- 1. sensitivity: w2 of the actual curve as each parameter varies, the others nominal
  struct Sweep {
    const char* name;
    double network::PffParams::*field;
    std::vector<double> values;
  };
  const Sweep sweeps[] = {{"bm", &network::PffParams::bm, {0.5, 1, 2, 4, 8, 16}},
                          {"ms", &network::PffParams::ms, {0.1, 0.25, 0.5, 1, 2, 5}},
                          {"ks", &network::PffParams::ks, {1, 5, 10, 20, 50, 100}},
                          {"bs", &network::PffParams::bs, {1, 2, 5, 10, 20, 50, 100}}};
  std::vector<double> w2s[4];
  for (int k = 0; k < 4; ++k) {
    for (double v : sweeps[k].values) {
      network::PffParams p = nom;
      p.*(sweeps[k].field) = v;
      w2s[k].push_back(w2_of(p));
    }
    run.metrics[std::string("w2_vs_") + sweeps[k].name] = w2s[k];
    e.table.push_back({std::string("w2 [rad/s] for ") + sweeps[k].name + " in {" + vec(sweeps[k].values, num) + "}",
                       k == 0 ? "rises with bm (Fig. 4.7b)"
                       : k == 1 ? "falls as ms grows (Fig. 4.8b)"
                       : k == 2 ? "\"almost no effect\" (Fig. 4.9b)"
                                : "trade-off: low at both ends (Fig. 4.10b)",
                       vec(w2s[k], g4), ""});
  }
  auto monotone = [](const std::vector<double>& v, bool up) {
    for (std::size_t i = 1; i < v.size(); ++i)
      if (up ? !(v[i] > v[i - 1]) : !(v[i] < v[i - 1])) return false;
    return true;
  };
  const auto& wk = w2s[2];
  const double ks_change = (wk.back() - wk.front()) / wk.front();
  run.metrics["ks_relative_change"] = ks_change;
  const double ks_bound = network::pff_ks_bound(nom);
  const std::string nomtxt = fmt::format("nominal bm {}, ms {}, bs {}, ks {}, kp {}, kf {}, d {} s", num(nom.bm), num(nom.ms),
                                         num(nom.bs), num(nom.ks), num(nom.kp), num(nom.kf), num(nom.d));
  e.claims.push_back({"w2 rises with bm (Fig. 4.7)", monotone(w2s[0], true), nomtxt});
  e.claims.push_back({"w2 falls as ms grows (Fig. 4.8)", monotone(w2s[1], false), ""});
  e.claims.push_back({"ks has \"almost no effect\" on w2 (Fig. 4.9; taken as: w2 moves by less than 10 % over the sweep)",
                      std::fabs(ks_change) < 0.1,
                      fmt::format("ks {} -> {} N/m (all below the (4.19) bound {} N/m) moves w2 from {} to {} rad/s ({} %)",
                                  num(sweeps[2].values.front()), num(sweeps[2].values.back()), g4(ks_bound), g4(wk.front()),
                                  g4(wk.back()), g4(100 * ks_change))});
  const auto& wb = w2s[3];
  const auto imax = static_cast<std::size_t>(std::max_element(wb.begin(), wb.end()) - wb.begin());
  e.claims.push_back({"bs is a trade-off: w2 peaks at an interior bs (Fig. 4.10)", imax > 0 && imax + 1 < wb.size(),
                      "largest w2 " + g4(wb[imax]) + " rad/s at bs = " + num(sweeps[3].values[imax])});

  // --- 2. envelope conservatism: the thesis says the envelope root (4.22) is below the actual w2
  network::PffParams cx;
  cx.bm = 1.1;
  cx.ms = 0.01;
  cx.bs = 1.0;
  cx.ks = 10.0;
  cx.kp = 1.0;
  cx.kf = 1.0;
  cx.d = 0.1;
  const network::StabilityBand bc = network::analyze_pff(cx);
  run.metrics["counterexample_w2"] = bc.w2;
  run.metrics["counterexample_w2_envelope"] = bc.w2_envelope;
  e.table.push_back({fmt::format("bm {}, ms {}, bs {}, ks {}, kp {}, kf {}, d {} s: (4.19) bound / w2 / envelope w2",
                                 num(cx.bm), num(cx.ms), num(cx.bs), num(cx.ks), num(cx.kp), num(cx.kf), num(cx.d)),
                     "envelope w2 <= w2 (\"more conservative than the actual one\", Fig. 4.6)",
                     g4(bc.ks_bound) + " / " + g4(bc.w2) + " / " + g4(bc.w2_envelope),
                     bc.early_crossing ? "early crossing" : "band from w = 0"});
  int considered = 0, not_conservative = 0;
  const int n_sweep = o.sweeps ? 4000 : 200;
  {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    auto logu = [&](double lo, double hi) { return lo * std::pow(hi / lo, u(rng)); };
    for (int i = 0; i < n_sweep; ++i) {
      network::PffParams p;
      p.bm = logu(0.1, 10);
      p.ms = logu(0.01, 10);
      p.bs = logu(0.1, 100);
      p.kp = 1.0;
      p.kf = logu(0.1, 1);
      p.d = logu(0.01, 1);
      p.ks = u(rng) * network::pff_ks_bound(p);  // meets (4.19)
      if (!(p.ks > 0)) continue;
      const network::StabilityBand b = network::analyze_pff(p);
      if (b.range_error || !std::isfinite(b.w2) || !std::isfinite(b.w2_envelope) || b.w1 > 0) continue;
      ++considered;
      not_conservative += b.w2 < b.w2_envelope * (1 - 1e-9);
    }
  }
  const double frac_nc = considered ? static_cast<double>(not_conservative) / considered : 0.0;
  run.metrics["envelope_not_conservative_fraction"] = frac_nc;
  e.table.push_back({"random sweep meeting (4.19): fraction with w2 < envelope w2", "0 (the envelope is conservative)",
                     g4(frac_nc) + " (" + std::to_string(not_conservative) + " of " + std::to_string(considered) + ")",
                     fmt::format("{} draws, log-uniform bm [0.1, 10], ms [0.01, 10], bs [0.1, 100], kf [0.1, 1], d [0.01, 1] s, "
                                 "kp 1, ks uniform in (0, bound]; bands from w = 0 with a finite envelope root",
                                 n_sweep)});
  e.claims.push_back({"the envelope's w2 (4.22) never exceeds the actual w2 (Fig. 4.6)", not_conservative == 0,
                      fmt::format("counterexample: w2 {} rad/s against envelope {} rad/s; sweep: not conservative in {} %",
                                  g4(bc.w2), g4(bc.w2_envelope), g4(100 * frac_nc))});

  // --- 3. the (4.23) optimum, and (4.24)'s substitute against it
  tuning::TuneOptions to;
  to.d = nom.d;
  to.kp = nom.kp;
  to.kf = nom.kf;
  to.objective = tuning::Objective::kEnvelope;
  const tuning::TuneResult t_env = tuning::tune(to);
  to.objective = tuning::Objective::kActual;
  const tuning::TuneResult t_act = tuning::tune(to);
  to.objective = tuning::Objective::kEnvelope;
  to.method = tuning::Method::kSubstitute;
  const tuning::TuneResult t_sub = tuning::tune(to);
  auto opt = [](const tuning::TuneResult& t) {
    return fmt::format("bm {}, ms {}, bs {}, ks {} (bound {}), w2 {} rad/s", g4(t.params.bm), g4(t.params.ms), g4(t.params.bs),
                       g4(t.params.ks), g4(t.ks_bound), g4(t.w2));
  };
  e.table.push_back({fmt::format("(4.23) optimum, envelope objective (bm <= {}, ms >= {}, d {} s)", num(to.bm_max),
                                 num(to.ms_min), num(to.d)),
                     "(not printed)", opt(t_env), t_env.constraint_slack <= 1e-9 * t_env.ks_bound ? "ks on the (4.19) bound" : ""});
  e.table.push_back({"(4.23) optimum, actual-curve objective", "(not printed)", opt(t_act),
                     t_act.stable_from_zero ? "stable from w = 0" : "NOT stable from w = 0"});
  e.table.push_back({"(4.24) substitute, ks = alpha bound, alpha = " + num(to.alpha), "\"almost coincides\" with (4.23)",
                     opt(t_sub), ""});
  const double rel = (t_env.w2 - t_sub.w2) / t_env.w2;
  run.metrics["optimum_w2_envelope"] = t_env.w2;
  run.metrics["optimum_w2_substitute"] = t_sub.w2;
  e.claims.push_back({"the (4.24) optimum almost coincides with (4.23)'s (taken as: w2 within 10 %)", std::fabs(rel) < 0.1,
                      fmt::format("(4.23) w2 {} rad/s, (4.24) w2 {} rad/s ({} % lower)", g4(t_env.w2), g4(t_sub.w2), g4(100 * rel))});
  e.runs.push_back(std::move(run));
  e.setup = fmt::format(
      "lib/network's Llewellyn analysis of the PF-F scheme (4.15) (actual first crossing w2; envelope root (4.22)). "
      "Sensitivity as in 4.2.2: d = {} s, kf = {}, kp = {}, one parameter varied at a time about the {}. Optimum: "
      "`tune`'s constrained solver of (4.23) (objectives envelope and actual) and the thesis's substitution (4.24).",
      num(nom.d), num(nom.kf), num(nom.kp), nomtxt);
  e.deviations = fmt::format(
      "The thesis's sensitivity is read from figures; ours is computed. ks moves w2 by {} % over [{}, {}] N/m, which "
      "is not \"almost no effect\"; the (4.23) optimiser accordingly puts ks on its (4.19) bound. The envelope is not "
      "conservative in general: it lies below the curve, but it is positive only on (w_low, w2_env) = ({}, {}) rad/s "
      "for the counterexample, and the curve's band from w = 0 ends at {} rad/s, {} the envelope's positive region "
      "starts: the band the envelope certifies is not the band that starts at w = 0",
      g4(100 * ks_change), num(sweeps[2].values.front()), num(sweeps[2].values.back()), g4(bc.w_envelope_low),
      g4(bc.w2_envelope), g4(bc.w2), bc.w2 < bc.w_envelope_low ? "before" : "after");
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
