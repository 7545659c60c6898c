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
  double kk;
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
  double bound(double bm, double bs) const { return std::sqrt(bm * bs / (o.d * o.d * kk)); }
  double value(const network::PffParams& p) {
    ++evals;
    return objective_value(p, o.objective);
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
  return x[2] - std::log(pr->o.ks_margin) - 0.5 * (x[0] + x[1]) + std::log(pr->o.d * std::sqrt(pr->kk));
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

}  // namespace

const char* to_string(Objective o) { return o == Objective::kEnvelope ? "envelope" : "actual"; }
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
  if (global_evaluations < 100) return fmt::format("--global-evals must be >= 100, got {}", global_evaluations);
  if (!(mm > 0) || !std::isfinite(mm)) return bad("mm", mm, "> 0");
  if (!(km >= 0) || !std::isfinite(km)) return bad("km", km, ">= 0");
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

double objective_value(const network::PffParams& p, Objective o) noexcept {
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
  Problem pr{o, o.kp * o.kf};
  TuneResult res;
  nlopt::srand(o.seed);

  const double bs_lo = o.bs_max * 1e-7;
  Best best;
  if (o.method == Method::kConstrained) {
    // (1) structure: bm = bm_max, ms = ms_min, ks = A * bound, 1-D in ln bs.
    OptimiserRun s;
    s.name = "structure: bm=bm_max, ms=ms_min, ks=A*bound; 1-D log grid + Brent in bs";
    const int e0 = pr.evals;
    auto g = [&](double lbs) {
      const double bs = std::exp(lbs);
      return pr.value(pr.params(o.bm_max, bs, o.ks_margin * pr.bound(o.bm_max, bs), o.ms_min));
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
    s.w2 = fbest;
    s.evaluations = pr.evals - e0;
    s.status = "ok";
    res.runs.push_back(s);
    const double bs = std::exp(lbs);
    best.x = {std::log(o.bm_max), lbs, std::log(o.ks_margin * pr.bound(o.bm_max, bs)) - 1e-13, std::log(o.ms_min)};
    best.f = fbest;

    // (2) global NLopt with the nonlinear constraint.
    const double ks_hi = o.ks_margin * pr.bound(o.bm_max, o.bs_max);
    std::vector<double> lb{std::log(o.bm_max * 1e-4), std::log(bs_lo), std::log(ks_hi * 1e-10), std::log(o.ms_min)};
    std::vector<double> ub{std::log(o.bm_max), std::log(o.bs_max), std::log(ks_hi), std::log(o.ms_min * 1e4)};
    std::vector<double> x{lb[0] * 0.5 + ub[0] * 0.5, lb[1] * 0.5 + ub[1] * 0.5, lb[2] * 0.8 + ub[2] * 0.2,
                          lb[3] * 0.5 + ub[3] * 0.5};
    OptimiserRun gr = run_nlopt(nlopt::GN_ISRES, "GN_ISRES (global, constraint 4.19)", pr, x, lb, ub, true,
                                o.global_evaluations, 0);
    res.runs.push_back(gr);
    if (gr.w2 > best.f && c_bound(4, x.data(), nullptr, &pr) <= 1e-12) {
      best.x = x;
      best.f = gr.w2;
    }
    // (3) local polish from the best point.
    std::vector<double> y = best.x;
    OptimiserRun lr = run_nlopt(nlopt::LN_COBYLA, "LN_COBYLA (local polish, constraint 4.19)", pr, y, lb, ub, true,
                                4000, 1e-13);
    res.runs.push_back(lr);
    if (lr.w2 > best.f && c_bound(4, y.data(), nullptr, &pr) <= 1e-12) {
      best.x = y;
      best.f = lr.w2;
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
  res.w2 = objective_value(p, o.objective);
  res.w2_envelope = network::pff_envelope_roots(p).high;
  res.check = network::analyze_pff(p);
  if (res.check.range_error) throw UsageError(network::pff_range_message(p, res.check.range_error));
  res.ks_bound = network::pff_ks_bound(p);
  res.constraint_slack = (o.method == Method::kConstrained ? o.ks_margin : o.alpha) * res.ks_bound - p.ks;
  auto rel = [](double a, double b) { return std::fabs(a - b) <= 1e-6 * std::max(std::fabs(a), std::fabs(b)); };
  if (rel(p.bm, o.bm_max)) res.active.push_back("bm = bm_max");
  if (rel(p.ms, o.ms_min)) res.active.push_back("ms = ms_min");
  if (rel(p.bs, o.bs_max)) res.active.push_back("bs = bs_max");
  if (rel(p.ks, (o.method == Method::kConstrained ? o.ks_margin : o.alpha) * res.ks_bound))
    res.active.push_back(o.method == Method::kConstrained ? "ks = A*ks_bound" : "ks = alpha*ks_bound (substituted)");
  for (const auto& r : res.runs) res.evaluations += r.evaluations;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.stable_from_zero = !res.check.early_crossing && res.check.w1 == 0.0 && res.check.band == network::Band::kBounded;
  if (res.stable_from_zero)
    res.verdict = fmt::format("absolutely stable for w in [0, {:.6g}] rad/s at d = {} s (actual curve re-checked)",
                              res.check.w2, o.d);
  else
    res.verdict = fmt::format("NOT absolutely stable from w = 0 at d = {} s: {}", o.d,
                              res.check.early_crossing ? "early crossing (w1 = " + fmt::format("{:.6g}", res.check.w1) + " rad/s)"
                                                       : "band does not start at 0");
  return res;
}

}  // namespace teletune::tuning
