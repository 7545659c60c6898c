#include "teletune/tuning/tuner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <boost/math/tools/minima.hpp>
#include <fmt/format.h>
#include <nlopt.hpp>

#include "teletune/core/error.hpp"

// Why bm = bm_max, ms = ms_min and ks = A*bound for the envelope objective.
// The envelope Lambda_min = R - 2 kp kf is positive exactly between the roots of (4.21), and R
// peaks at w0 = sqrt(ks/ms) with R(w0) = 2 bm/bs, so when a band exists the upper root w2_env lies
// above w0, where w^2 ms - ks > 0. There, with R = 2 w^2 bs bm / (w^2 bs^2 + (w^2 ms - ks)^2):
//   dR/dbm > 0                      (R is linear in bm),
//   dR/dms < 0                      ((w^2 ms - ks)^2 grows with ms when w^2 ms > ks),
//   dR/dks > 0                      ((w^2 ms - ks)^2 shrinks with ks when w^2 ms > ks).
// Since R crosses 2 kp kf downwards at w2_env, raising R near w2_env moves the crossing up: w2_env
// increases with bm and ks and decreases with ms. The ks bound itself grows with bm, so at the
// optimum bm = bm_max, ms = ms_min, ks = A sqrt(bm_max bs / (d^2 kp kf)), and the problem reduces
// to one dimension, bs in (0, bs_max]. The 1-D function is searched on a dense log grid (4000
// points over 7 decades) and the best cell refined by Brent's method. For the actual-curve
// objective these monotonicities do not hold everywhere (below w0 the signs flip), so the same
// reduction only provides a starting point, and the global NLopt run decides.

namespace teletune::tuning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Problem {
  TuneOptions o;
  double kk;  ///< kp kf
  double kc;  ///< kp kf of the (4.19) constraint: raised by the margin for "robust"
  int evals = 0;

  network::PffParams params(double bm, double bs, double ks, double ms) const {
    network::PffParams p;
    p.mm = o.mm;
    p.km = o.km;
    p.bm = bm;
    p.bs = bs;
    p.ks = ks;
    p.ms = ms;
    p.kp = o.kp;
    p.kf = o.kf;
    p.d = o.d;
    return p;
  }
  /// Delay of the (4.19) constraint: d, or d + gate_delay for "robust".
  double dc() const { return o.objective == Objective::kRobust ? o.d + o.gate_delay : o.d; }
  double bound(double bm, double bs) const { return std::sqrt(bm * bs / (dc() * dc() * kc)); }
  /// Envelope root (4.22) at the constraint's gain kc (closed form, the relaxation of "robust").
  double envelope(double bm, double bs, double ks, double ms) {
    ++evals;
    network::PffParams p = params(bm, bs, ks, ms);
    p.kf *= kc / kk;
    p.d = dc();
    const double w = network::pff_envelope_roots(p).high;
    return std::isfinite(w) ? w : 0.0;
  }
  double value(const network::PffParams& p) {
    ++evals;
    return objective_value(p, o.objective, o.margin, o.gate_delay);
  }
};

double f_constrained(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;
  auto* pr = static_cast<Problem*>(data);
  return pr->value(pr->params(std::exp(x[0]), std::exp(x[1]), std::exp(x[2]), std::exp(x[3])));
}

// ln ks - ln A - (ln bm + ln bs)/2 + ln(d sqrt(kk)) <= 0
double c_bound(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  auto* pr = static_cast<Problem*>(data);
  if (grad) {
    grad[0] = -0.5;
    grad[1] = -0.5;
    grad[2] = 1.0;
    grad[3] = 0.0;
  }
  return x[2] - std::log(pr->o.ks_margin) - 0.5 * (x[0] + x[1]) + std::log(pr->dc() * std::sqrt(pr->kc));
}

double f_substitute(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;
  auto* pr = static_cast<Problem*>(data);
  const double bm = std::exp(x[0]), bs = std::exp(x[1]), ms = std::exp(x[2]);
  return pr->value(pr->params(bm, bs, pr->o.alpha * pr->bound(bm, bs), ms));
}

const char* nlopt_status(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    default: return "failure";
  }
}

struct Best {
  std::vector<double> x;
  double f = -kInf;
};

OptimiserRun run_nlopt(nlopt::algorithm alg, const char* name, Problem& pr, std::vector<double>& x,
                       const std::vector<double>& lb, const std::vector<double>& ub, bool constrained, int maxeval,
                       double xtol) {
  OptimiserRun run;
  run.name = name;
  const int e0 = pr.evals;
  nlopt::opt opt(alg, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_max_objective(constrained ? f_constrained : f_substitute, &pr);
  if (constrained) opt.add_inequality_constraint(c_bound, &pr, 1e-12);
  opt.set_maxeval(maxeval);
  if (xtol > 0) opt.set_xtol_rel(xtol);
  double f = 0;
  try {
    run.status = nlopt_status(opt.optimize(x, f));
  } catch (const std::exception& e) {
    run.status = std::string("failed: ") + e.what();
    f = -kInf;
  }
  run.w2 = f;
  run.evaluations = pr.evals - e0;
  return run;
}


// Robust objective with the actual-curve constraint active: for fixed bm = bm_max, ms = ms_min and
// bs, the constraint fails above some ks (raising ks lowers R below w0 = sqrt(ks/ms), where the
// early region lies) while the envelope root grows with ks (structure proof above), so the best ks
// is the largest feasible one, found by bisection (lo feasible, hi not, to 1e-5 relative: the
// band moves by ~1e-6 relative; the analyses near the touching point are nearly tangent curves,
// which the crossing search's second-order certificate answers in a few dozen evaluations); the
// resulting 1-D function of bs is scanned on a log grid around the relaxation's optimum and refined
// by Brent. The global cross-check (4-D, GN_ISRES) decides whether another region is better.
// Largest ks <= A * bound (at the raised gain) meeting the robust constraint, for given bm, bs, ms;
// 0 if even 2^-40 of the cap fails.
double ks_star(Problem& pr, double bm, double bs, double ms) {
  const double cap = pr.o.ks_margin * pr.bound(bm, bs);
  double lo = cap;
  int k = 0;
  while (!(pr.value(pr.params(bm, bs, lo, ms)) > 0)) {
    if (++k > 40) return 0.0;
    lo *= 0.5;
  }
  if (k == 0) return cap;
  double hi = std::min(cap, 2.0 * lo);
  while (hi - lo > 1e-5 * hi) {
    const double mid = 0.5 * (lo + hi);
    (pr.value(pr.params(bm, bs, mid, ms)) > 0 ? lo : hi) = mid;
  }
  return lo;
}

double robust_structure(Problem& pr, double lbs0, Best& best) {
  const TuneOptions& o = pr.o;
  auto ks_star = [&](double bs) { return tuning::ks_star(pr, o.bm_max, bs, o.ms_min); };
  auto f = [&](double lbs) {
    const double bs = std::exp(lbs);
    const double ks = ks_star(bs);
    return ks > 0 ? pr.value(pr.params(o.bm_max, bs, ks, o.ms_min)) : 0.0;
  };
  const double a = std::max(lbs0 - std::log(8.0), std::log(o.bs_max * 1e-7)), b = std::min(lbs0 + std::log(8.0), std::log(o.bs_max));
  const int n = 17;
  int ib = 0;
  double fb = -kInf;
  for (int i = 0; i < n; ++i) {
    const double v = f(a + (b - a) * i / (n - 1));
    if (v > fb) {
      fb = v;
      ib = i;
    }
  }
  double lb = a + (b - a) * ib / (n - 1);
  std::uintmax_t it = 40;
  auto r = boost::math::tools::brent_find_minima([&](double x) { return -f(x); },
                                                 a + (b - a) * std::max(0, ib - 1) / (n - 1),
                                                 a + (b - a) * std::min(n - 1, ib + 1) / (n - 1), 24, it);
  if (-r.second > fb) {
    fb = -r.second;
    lb = r.first;
  }
  const double bs = std::exp(lb);
  best.x = {std::log(o.bm_max), lb, std::log(ks_star(bs)), std::log(o.ms_min)};
  return fb;
}

}  // namespace

const char* to_string(Objective o) {
  switch (o) {
    case Objective::kRobust: return "robust";
    case Objective::kEnvelope: return "envelope";
    case Objective::kActual: return "actual";
  }
  return "?";
}
const char* to_string(Method m) { return m == Method::kConstrained ? "constrained" : "substitute"; }

std::string TuneOptions::validate() const {
  auto bad = [](const char* name, double v, const char* want) {
    return fmt::format("--{} must be {}, got {}", name, want, v);
  };
  if (!(kp > 0) || !std::isfinite(kp)) return bad("kp", kp, "> 0");
  if (!(kf > 0) || !std::isfinite(kf)) return bad("kf", kf, "> 0 (with kf = 0 every tuning is stable at all frequencies)");
  if (!(d > 0) || !std::isfinite(d))
    return bad("delay", d, "> 0 (with d = 0 the network is absolutely stable at every frequency, 4.2.1)");
  if (!(bm_max > 0) || !std::isfinite(bm_max)) return bad("bm-max", bm_max, "> 0");
  if (!(ms_min > 0) || !std::isfinite(ms_min)) return bad("ms-min", ms_min, "> 0");
  if (!(bs_max > 0) || !std::isfinite(bs_max)) return bad("bs-max", bs_max, "> 0");
  if (!(ks_margin > 0 && ks_margin <= 1)) return bad("ks-margin", ks_margin, "in (0, 1]");
  if (!(alpha > 0 && alpha <= 1)) return bad("alpha", alpha, "in (0, 1]");
  if (!(margin > 0 && margin <= 1)) return bad("margin", margin, "in (0, 1]");
  if (!(gate_delay >= 0 && gate_delay <= 1)) return bad("sample-time", gate_delay, "in [0, 1] s (the gate delay)");
  if (global_evaluations < 100) return fmt::format("--global-evals must be >= 100, got {}", global_evaluations);
  if (global_min_evaluations < 100)
    return fmt::format("--global-evals-min must be >= 100, got {}", global_min_evaluations);
  // Ranges where the analysis stays in floating point: every product the curve forms (bm bs,
  // ks^2, w^2 ms^2, d^2 kp kf) must neither overflow nor underflow.
  struct R {
    const char* name;
    double v;
  } rs[] = {{"kp", kp}, {"kf", kf}, {"delay", d}, {"bm-max", bm_max}, {"ms-min", ms_min}, {"bs-max", bs_max}};
  for (const auto& r : rs)
    if (r.v < 1e-6 || r.v > 1e6)
      return fmt::format("--{} = {} is outside the supported range [1e-6, 1e6] (rescale the units)", r.name, r.v);
  if (!(mm > 0) || !std::isfinite(mm)) return bad("mm", mm, "> 0");
  if (!(km >= 0) || !std::isfinite(km)) return bad("km", km, ">= 0");
  if (mm < 1e-6 || mm > 1e6) return fmt::format("--mm = {} is outside the supported range [1e-6, 1e6]", mm);
  if (km > 1e12) return fmt::format("--km = {} is outside the supported range [0, 1e12]", km);
  // Bounded work (issue 18): every corner of the search box (bm in [1e-4, 1] bm_max, bs in
  // [1e-7, 1] bs_max, ms in [1, 1e4] ms_min, ks in [1e-10, 1] x the largest bound) must be
  // analysable in double precision; the curve's scales are monomials, extreme at the corners.
  const double kk = kp * kf;
  const double ks_hi =
      std::max(ks_margin, alpha) * std::sqrt(bm_max / (d * d * kk)) * std::sqrt(bs_max);
  for (int c = 0; c < 16; ++c) {
    network::PffParams p;
    p.mm = mm;
    p.km = km;
    p.kp = kp;
    p.kf = kf;
    p.d = d;
    p.bm = c & 1 ? bm_max : bm_max * 1e-4;
    p.bs = c & 2 ? bs_max : bs_max * 1e-7;
    p.ms = c & 4 ? ms_min : ms_min * 1e4;
    p.ks = c & 8 ? ks_hi : ks_hi * 1e-10;
    std::string e = p.validate();
    if (e.empty() && !(p.ks > 0)) e = "the ks bound (4.19) of the search box underflows";
    if (e.empty()) e = network::pff_range_check(p);
    if (!e.empty())
      return fmt::format("--kp, --kf, --delay, --bm-max, --ms-min, --bs-max: the search box reaches parameters "
                         "(bm {:.3g}, bs {:.3g}, ms {:.3g}, ks {:.3g}) that cannot be analysed: {}",
                         p.bm, p.bs, p.ms, p.ks, e);
  }
  return {};
}

network::PffParams rounded(const network::PffParams& p, int digits) {
  auto r = [digits](double v) {
    if (!(v != 0.0) || !std::isfinite(v)) return v;
    return std::stod(fmt::format("{:.{}g}", v, digits));
  };
  network::PffParams q = p;
  q.bm = r(p.bm);
  q.bs = r(p.bs);
  q.ks = r(p.ks);
  q.ms = r(p.ms);
  q.kp = r(p.kp);
  q.kf = r(p.kf);
  q.d = r(p.d);
  return q;
}

double objective_value(const network::PffParams& p, Objective o, double margin, double gate_delay) noexcept {
  if (o == Objective::kRobust) {
    network::PffParams q = p;
    q.kf *= 1.0 + margin;  // only kp kf enters Lambda
    q.d += gate_delay;     // and at the delay the loader checks
    const double w = network::pff_envelope_roots(q).high;
    if (!std::isfinite(w)) return 0.0;
    const network::StabilityBand b = network::analyze_pff(q);
    // An uncertified answer (the search's evaluation bound, met at a near-tangency of the curve)
    // counts as unstable: the robust design keeps away from tangencies.
    if (b.range_error || b.early_crossing || b.w1 > 0 || !(b.w2 >= w)) return 0.0;
    return w;
  }
  if (o == Objective::kEnvelope) {
    const double w = network::pff_envelope_roots(p).high;
    return std::isfinite(w) ? w : 0.0;
  }
  const network::StabilityBand b = network::analyze_pff(p);
  if (b.range_error) return 0.0;
  if (b.early_crossing || b.w1 > 0 || !std::isfinite(b.w2)) return 0.0;
  return b.w2;
}

TuneResult tune(const TuneOptions& o) {
  if (std::string e = o.validate(); !e.empty()) throw UsageError(e);
  const auto t0 = std::chrono::steady_clock::now();
  const double kk = o.kp * o.kf;
  Problem pr{o, kk, o.objective == Objective::kRobust ? kk * (1.0 + o.margin) : kk};
  TuneResult res;
  nlopt::srand(o.seed);

  const double bs_lo = o.bs_max * 1e-7;
  Best best;
  if (o.method == Method::kConstrained) {
    // (1) structure: bm = bm_max, ms = ms_min, ks = A * bound, 1-D in ln bs. For "robust" this is
    // the envelope problem at the raised gain (the relaxation without the actual-curve constraint).
    OptimiserRun s;
    s.name = "structure: bm=bm_max, ms=ms_min, ks=A*bound; 1-D log grid + Brent in bs";
    const int e0 = pr.evals;
    const bool robust = o.objective == Objective::kRobust;
    auto g = [&](double lbs) {
      const double bs = std::exp(lbs);
      const double ks = o.ks_margin * pr.bound(o.bm_max, bs);
      return robust ? pr.envelope(o.bm_max, bs, ks, o.ms_min) : pr.value(pr.params(o.bm_max, bs, ks, o.ms_min));
    };
    const int n = 4000;
    const double a = std::log(bs_lo), b = std::log(o.bs_max);
    int ibest = 0;
    double fbest = -kInf;
    for (int i = 0; i < n; ++i) {
      const double f = g(a + (b - a) * i / (n - 1));
      if (f > fbest) {
        fbest = f;
        ibest = i;
      }
    }
    const double lo = a + (b - a) * std::max(0, ibest - 1) / (n - 1);
    const double hi = a + (b - a) * std::min(n - 1, ibest + 1) / (n - 1);
    std::uintmax_t it = 200;
    auto r = boost::math::tools::brent_find_minima([&](double x) { return -g(x); }, lo, hi, 52, it);
    double lbs = -r.second > fbest ? r.first : a + (b - a) * ibest / (n - 1);
    fbest = std::max(fbest, -r.second);
    const double bs = std::exp(lbs);
    best.x = {std::log(o.bm_max), lbs, std::log(o.ks_margin * pr.bound(o.bm_max, bs)) - 1e-13, std::log(o.ms_min)};
    if (robust) {
      // The relaxation's optimum is the robust optimum when it meets the actual-curve constraint.
      const double f = pr.value(pr.params(o.bm_max, bs, std::exp(best.x[2]), o.ms_min));
      if (f > 0) {
        fbest = f;
        s.name += " (actual-curve constraint inactive: the relaxation's optimum is feasible)";
      } else {
        res.curve_constraint_active = true;
        s.name = "structure: bm=bm_max, ms=ms_min, ks = largest feasible (bisection); log grid + Brent in bs";
        fbest = robust_structure(pr, lbs, best);
      }
    }
    best.f = fbest;
    s.w2 = fbest;
    s.evaluations = pr.evals - e0;
    s.status = "ok";
    res.runs.push_back(s);

    // (2) global NLopt with the nonlinear constraint.
    const double ks_hi = o.ks_margin * pr.bound(o.bm_max, o.bs_max);
    std::vector<double> lb{std::log(o.bm_max * 1e-4), std::log(bs_lo), std::log(ks_hi * 1e-10), std::log(o.ms_min)};
    std::vector<double> ub{std::log(o.bm_max), std::log(o.bs_max), std::log(ks_hi), std::log(o.ms_min * 1e4)};
    std::vector<double> x{lb[0] * 0.5 + ub[0] * 0.5, lb[1] * 0.5 + ub[1] * 0.5, lb[2] * 0.8 + ub[2] * 0.2,
                          lb[3] * 0.5 + ub[3] * 0.5};
    // Adaptive: a first round of global_min_evaluations; each round that improves on the best
    // point so far (the structure's, which it must beat to matter) earns a round 4x larger, up to
    // global_evaluations in all. A round that finds nothing better ends the cross-check.
    OptimiserRun gr;
    gr.status = "no round";
    int budget = std::min(o.global_min_evaluations, o.global_evaluations), used = 0, rounds = 0;
    while (budget >= 1) {
      std::vector<double> xr = x;
      OptimiserRun g1 = run_nlopt(nlopt::GN_ISRES, "GN_ISRES", pr, xr, lb, ub, true, budget, 0);
      ++rounds;
      used += g1.evaluations;
      gr.evaluations += g1.evaluations;
      gr.status = g1.status;
      gr.w2 = std::max(gr.w2, g1.w2);
      const bool improved = g1.w2 > best.f * (1 + 1e-12) && c_bound(4, xr.data(), nullptr, &pr) <= 1e-12;
      if (improved) {
        best.x = xr;
        best.f = g1.w2;
      }
      if (!improved || used >= o.global_evaluations) break;
      budget = std::min(4 * budget, o.global_evaluations - used);
    }
    gr.name = fmt::format("GN_ISRES (global cross-check, constraint 4.19; adaptive: {} round{}, budget {} to {})",
                          rounds, rounds == 1 ? "" : "s", std::min(o.global_min_evaluations, o.global_evaluations),
                          o.global_evaluations);
    res.runs.push_back(gr);
    if (res.curve_constraint_active) {
      // (3') The optimum lies where the actual curve touches zero, where COBYLA's probes (and the
      // analysis) would be slow and the objective is not smooth: instead, check that moving bm
      // down or ms up (each with ks re-maximised, same bs) does not help, which with the global
      // round backs the bm = bm_max, ms = ms_min structure.
      OptimiserRun lc;
      lc.name = "local check: bm x 0.999 and ms x 1.001 with ks re-maximised are no better";
      const int e0 = pr.evals;
      const double bm = std::exp(best.x[0]), bs = std::exp(best.x[1]), ms = std::exp(best.x[3]);
      double fbetter = 0;
      for (auto [b1, m1] : {std::pair{0.999 * bm, ms}, std::pair{bm, 1.001 * ms}}) {
        const double k1 = ks_star(pr, b1, bs, m1);
        if (k1 > 0) fbetter = std::max(fbetter, pr.value(pr.params(b1, bs, k1, m1)));
      }
      lc.w2 = fbetter;
      lc.evaluations = pr.evals - e0;
      lc.status = fbetter <= best.f ? "ok" : "FAILED: a neighbour is better";
      res.runs.push_back(lc);
    } else {
      // (3) local polish from the best point.
      std::vector<double> y = best.x;
      OptimiserRun lr = run_nlopt(nlopt::LN_COBYLA, "LN_COBYLA (local polish, constraint 4.19)", pr, y, lb, ub, true,
                                  4000, 1e-13);
      res.runs.push_back(lr);
      if (lr.w2 > best.f && c_bound(4, y.data(), nullptr, &pr) <= 1e-12) {
        best.x = y;
        best.f = lr.w2;
      }
    }
    res.params = pr.params(std::exp(best.x[0]), std::exp(best.x[1]), std::exp(best.x[2]), std::exp(best.x[3]));
  } else {
    std::vector<double> lb{std::log(o.bm_max * 1e-4), std::log(bs_lo), std::log(o.ms_min)};
    std::vector<double> ub{std::log(o.bm_max), std::log(o.bs_max), std::log(o.ms_min * 1e4)};
    std::vector<double> x{0.5 * (lb[0] + ub[0]), 0.5 * (lb[1] + ub[1]), 0.5 * (lb[2] + ub[2])};
    OptimiserRun gr = run_nlopt(nlopt::GN_ISRES, "GN_ISRES (global, ks = alpha*bound substituted, 4.24)", pr, x, lb,
                                ub, false, o.global_evaluations, 0);
    res.runs.push_back(gr);
    best.x = x;
    best.f = gr.w2;
    std::vector<double> y = x;
    OptimiserRun lr = run_nlopt(nlopt::LN_BOBYQA, "LN_BOBYQA (local polish)", pr, y, lb, ub, false, 4000, 1e-13);
    res.runs.push_back(lr);
    if (lr.w2 > best.f) {
      best.x = y;
      best.f = lr.w2;
    }
    const double bm = std::exp(best.x[0]), bs = std::exp(best.x[1]);
    res.params = pr.params(bm, bs, o.alpha * pr.bound(bm, bs), std::exp(best.x[2]));
  }
  if (!(best.f > 0) || !std::isfinite(best.f))
    throw ComputationError(fmt::format("no optimiser found a stable band (best w2 = {}): check the bounds", best.f));

  const network::PffParams& p = res.params;
  res.w2 = objective_value(p, o.objective, o.margin, o.gate_delay);
  res.w2_envelope = network::pff_envelope_roots(p).high;
  res.check = network::analyze_pff(p);
  if (res.check.search_limit) throw ComputationError(network::pff_search_limit_message(p, res.check));
  if (res.check.range_error) throw UsageError(network::pff_range_message(p, res.check.range_error));
  res.ks_bound = network::pff_ks_bound(p);
  const bool robust = o.objective == Objective::kRobust && o.method == Method::kConstrained;
  const double cap = o.method == Method::kConstrained ? o.ks_margin * pr.bound(p.bm, p.bs) : o.alpha * res.ks_bound;
  res.constraint_slack = cap - p.ks;
  {
    network::PffParams q = p;
    q.kf *= 1.0 + o.margin;
    if (o.objective == Objective::kRobust) q.d += o.gate_delay;
    res.check_margin = network::analyze_pff(q);
    if (o.objective == Objective::kRobust) res.margin_w2 = res.w2;
  }
  auto rel = [](double a, double b) { return std::fabs(a - b) <= 1e-6 * std::max(std::fabs(a), std::fabs(b)); };
  if (rel(p.bm, o.bm_max)) res.active.push_back("bm = bm_max");
  if (rel(p.ms, o.ms_min)) res.active.push_back("ms = ms_min");
  if (rel(p.bs, o.bs_max)) res.active.push_back("bs = bs_max");
  if (rel(p.ks, cap))
    res.active.push_back(o.method == Method::kSubstitute ? "ks = alpha*ks_bound (substituted)"
                         : robust                      ? "ks = A*ks_bound/sqrt(1+margin)"
                                                       : "ks = A*ks_bound");
  if (res.curve_constraint_active) res.active.push_back("actual curve at (1+margin) kp kf touches 0 before w2");
  for (const auto& r : res.runs) res.evaluations += r.evaluations;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.stable_from_zero = !res.check.early_crossing && res.check.w1 == 0.0 && res.check.band == network::Band::kBounded;
  {
    const network::StabilityBand b = network::analyze_pff(rounded(p, 6));
    res.stable_after_rounding =
        !b.range_error && !b.early_crossing && b.w1 == 0.0 && b.band == network::Band::kBounded;
  }
  if (res.stable_from_zero && o.objective == Objective::kRobust)
    res.verdict = fmt::format("absolutely stable for w in [0, {:.6g}] rad/s at d = {} s (actual curve re-checked); "
                              "with kp kf raised by {:g} % still stable on [0, {:.6g}] rad/s",
                              res.check.w2, o.d, 100 * o.margin, res.margin_w2) +
                  (o.gate_delay > 0 ? fmt::format(" at d + T = {:.6g} s (the delay the loader checks)", o.d + o.gate_delay)
                                    : std::string());
  else if (res.stable_from_zero)
    res.verdict = fmt::format("absolutely stable for w in [0, {:.6g}] rad/s at d = {} s (actual curve re-checked)",
                              res.check.w2, o.d);
  else
    res.verdict = fmt::format("NOT absolutely stable from w = 0 at d = {} s: {}", o.d,
                              res.check.early_crossing ? "early crossing (w1 = " + fmt::format("{:.6g}", res.check.w1) + " rad/s)"
                                                       : "band does not start at 0");
  return res;
}

}  // namespace teletune::tuning
