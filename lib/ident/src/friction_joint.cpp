// Joint static + dynamic refit (friction_joint.hpp): Ceres on the dynamic models' simulated
// friction, central numeric differences (each residual vector is one pass of the model over the log).
#include "teletune/ident/friction_joint.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <ceres/ceres.h>
#include <fmt/format.h>

#include "teletune/control/friction_ff.hpp"

#include "bounded_solve.hpp"

namespace teletune::ident {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool static_free(const FrictionFitResult& f, int k) {
  const auto s = f.params[static_cast<std::size_t>(k)].status;
  return s != Identifiability::kFixed && s != Identifiability::kNoData && s != Identifiability::kRankDeficient;
}

// The free static parameters as a vector (and their bounds, those of the static fit).
struct StaticMap {
  std::vector<int> idx;
  std::vector<double> lo, hi;
  StaticMap(const FrictionFitResult& f, double min_speed) {
    for (int k = 0; k < 2 * 5; ++k) {
      if (!static_free(f, k)) continue;
      idx.push_back(k);
      const int j = k % 5;
      const bool pos = k < 5;
      double a = -kInf, b = kInf;
      if (j == 0) a = 0;
      if (j == 1 || j == 2) (pos ? a : b) = 0;
      if (j == 3) a = 0, b = 10.0 / min_speed;
      lo.push_back(a), hi.push_back(b);
    }
  }
  // The staged static parameters, clamped into the bounds: the start of the joint refit.
  std::vector<double> start(const control::FrictionModel& staged) const {
    const auto p0 = to_params(staged);
    std::vector<double> x;
    for (std::size_t i = 0; i < idx.size(); ++i)
      x.push_back(std::clamp(p0[static_cast<std::size_t>(idx[i])], lo[i], hi[i]));
    return x;
  }
  control::FrictionModel apply(const control::FrictionModel& base, const double* x) const {
    auto p = to_params(base);
    for (std::size_t i = 0; i < idx.size(); ++i) p[static_cast<std::size_t>(idx[i])] = x[i];
    return from_params(p, base.qd_threshold);
  }
};

double rms_of(const std::vector<double>& f, const std::vector<double>& y) {
  double s = 0;
  for (std::size_t i = 0; i < y.size(); ++i) s += (f[i] - y[i]) * (f[i] - y[i]);
  return std::sqrt(s / static_cast<double>(std::max<std::size_t>(1, y.size())));
}

template <class Predict>
struct JointResidual {
  Predict predict;
  const std::vector<double>* y;
  bool operator()(double const* const* x, double* r) const {
    const std::vector<double> f = predict(x[0]);
    for (std::size_t i = 0; i < f.size(); ++i) r[i] = f[i] - (*y)[i];
    return true;
  }
};

// Solves over x (bounds lo/hi) with Ceres; returns the summary.
template <class Predict>
ceres::Solver::Summary solve(Predict predict, const FrictionData& d, std::vector<double>& x,
                             const std::vector<double>& lo, const std::vector<double>& hi, int max_iterations) {
  using Res = JointResidual<Predict>;
  auto* cost = new ceres::DynamicNumericDiffCostFunction<Res, ceres::CENTRAL>(new Res{predict, &d.tau_f});
  cost->AddParameterBlock(static_cast<int>(x.size()));
  cost->SetNumResiduals(static_cast<int>(d.size()));
  return detail::solve_bounded_dense(cost, x.data(), static_cast<int>(x.size()), lo.data(), hi.data(), max_iterations);
}

// Solves the joint refit from x and keeps the result only if its RMS is below the staged one
// (`rms_staged`); else x is set back to its start. Fills everything of the result but the
// dynamic parameters, at_bound and the message; `iterations` gets Ceres' count.
template <class Predict>
JointFrictionFit solve_keep_better(Predict predict, const FrictionData& d, std::vector<double>& x,
                                   const std::vector<double>& lo, const std::vector<double>& hi,
                                   const StaticMap& sm, const control::FrictionModel& staged, double rms_staged,
                                   int max_iterations, std::size_t& iterations) {
  JointFrictionFit r;
  r.free_static = static_cast<int>(sm.idx.size());
  r.parameters = static_cast<int>(x.size());
  r.rms_staged = rms_staged;
  const std::vector<double> x0 = x;
  const auto sum = solve(predict, d, x, lo, hi, max_iterations);
  iterations = sum.iterations.size();
  r.converged = sum.termination_type == ceres::CONVERGENCE;
  r.rms = rms_of(predict(x.data()), d.tau_f);
  r.improved = r.rms < r.rms_staged;
  if (!r.improved) x = x0, r.rms = r.rms_staged;
  r.model = sm.apply(staged, x.data());
  return r;
}

void check(const FrictionData& d, const char* who) {
  if (d.size() < 3 || d.qd.size() != d.size() || d.tau_f.size() != d.size() || (!d.t.empty() && d.t.size() != d.size()))
    throw std::invalid_argument(fmt::format("{}: q, qd, tau_f (and t) of the same size >= 3 needed", who));
}

bool near_bound(double v, double lo, double hi) {
  return (std::isfinite(lo) && std::abs(v - lo) <= 1e-9 * (1 + std::abs(lo))) ||
         (std::isfinite(hi) && std::abs(v - hi) <= 1e-9 * (1 + std::abs(hi)));
}

}  // namespace

JointFrictionFit refit_lugre_joint(const FrictionFitResult& stat, const LugreFitResult& lg, const FrictionData& d,
                                   double dt, const JointFrictionFitOptions& o) {
  check(d, "refit_lugre_joint");
  const StaticMap sm(stat, o.min_speed);
  const std::size_t ns = sm.idx.size();
  // sigma1 scaled like the staged fit: g / rms speed.
  double v2 = 0;
  for (double v : d.qd) v2 += v * v;
  const double vrms = std::max(std::sqrt(v2 / static_cast<double>(d.size())), 1e-9);
  const double g = std::max(0.5 * (std::abs(stat.model.positive.tau_s) + std::abs(stat.model.negative.tau_s)), 1e-12);
  const double s1ref = g / vrms;
  std::vector<double> x = sm.start(stat.model), lo = sm.lo, hi = sm.hi;
  x.push_back(std::log(lg.params.sigma0));
  x.push_back(lg.params.sigma1 / s1ref);
  lo.push_back(std::log(lg.sigma0_min)), hi.push_back(std::log(lg.sigma0_max));
  lo.push_back(0.0), hi.push_back(1e6);
  x[ns] = std::clamp(x[ns], lo[ns], hi[ns]);
  auto predict = [&, ns](const double* xx) {
    const control::FrictionModel m = sm.apply(stat.model, xx);
    const LugreParams p{std::exp(xx[ns]), std::max(0.0, xx[ns + 1]) * s1ref};
    return lugre_friction_position(m, p, d, dt);
  };
  std::size_t iterations = 0;
  JointFrictionFit r = solve_keep_better(predict, d, x, lo, hi, sm, stat.model,
                                         rms_of(lugre_friction_position(stat.model, lg.params, d, dt), d.tau_f),
                                         o.max_iterations, iterations);
  r.lugre = {std::exp(x[ns]), std::max(0.0, x[ns + 1]) * s1ref};
  r.at_bound = near_bound(x[ns], lo[ns], hi[ns]);
  r.message = fmt::format("LuGre + static (B.4) jointly: {} static and 2 dynamic parameters, {} iterations, RMS {:.4g} "
                          "-> {:.4g} N m{}{}",
                          ns, iterations, r.rms_staged, r.rms, r.improved ? "" : " (not lower: staged kept)",
                          r.at_bound ? "; sigma0 ended on its bound" : "");
  return r;
}

JointFrictionFit refit_maxwell_slip_joint(const FrictionFitResult& stat, const MaxwellSlipFitResult& gf, double ratio,
                                          const FrictionData& d, const JointFrictionFitOptions& o) {
  check(d, "refit_maxwell_slip_joint");
  if (gf.model.delta.empty() || gf.model.delta.size() != gf.model.weight.size() || !(ratio > 1))
    throw std::invalid_argument("refit_maxwell_slip_joint: a fitted model (delta, weight) and ratio > 1 needed");
  const StaticMap sm(stat, o.min_speed);
  const std::size_t ns = sm.idx.size(), M = gf.model.delta.size();
  std::vector<double> x = sm.start(stat.model), lo = sm.lo, hi = sm.hi;
  for (double w : gf.model.weight) x.push_back(w), lo.push_back(0.0), hi.push_back(kInf);
  const double l1 = std::log(gf.model.delta.front());
  x.push_back(l1), lo.push_back(l1 - std::log(ratio)), hi.push_back(l1 + std::log(ratio));
  auto model_of = [&, ns, M](const double* xx) {
    // Weights normalised to sum 1: in steady sliding the model is then the static part itself (a
    // sum != 1 would trade the break-away level between the weights and tau_c, tau_s).
    MaxwellSlipModel g;
    double sw = 0;
    for (std::size_t i = 0; i < M; ++i) sw += std::max(0.0, xx[ns + i]);
    if (!(sw > 0)) sw = 1;
    for (std::size_t i = 0; i < M; ++i) {
      g.weight.push_back(std::max(0.0, xx[ns + i]) / sw);
      g.delta.push_back(std::exp(xx[ns + M]) * std::pow(ratio, static_cast<double>(i)));
    }
    return g;
  };
  auto predict = [&](const double* xx) { return maxwell_slip_friction(sm.apply(stat.model, xx), model_of(xx), d); };
  std::size_t iterations = 0;
  JointFrictionFit r = solve_keep_better(predict, d, x, lo, hi, sm, stat.model,
                                         rms_of(maxwell_slip_friction(stat.model, gf.model, d), d.tau_f),
                                         o.max_iterations, iterations);
  r.maxwell_slip = model_of(x.data());
  r.at_bound = near_bound(x[ns + M], lo[ns + M], hi[ns + M]);
  r.message = fmt::format("Maxwell-slip + static (B.4) jointly: {} static, {} weights and delta_1, {} iterations, RMS "
                          "{:.4g} -> {:.4g} N m{}{}",
                          ns, M, iterations, r.rms_staged, r.rms, r.improved ? "" : " (not lower: staged kept)",
                          r.at_bound ? "; delta_1 ended on its bound (a factor ratio from the staged value)" : "");
  return r;
}

namespace {
// The step before sample k >= 1 (its time stamps, else dt); throws when there is neither.
double step_before(const FrictionData& d, std::size_t k, double dt) {
  const double h = d.t.empty() ? 0.0 : d.t[k] - d.t[k - 1];
  if (!(h > 0) && !(dt > 0))
    throw std::invalid_argument(fmt::format(
        "memory_friction: sample {} has no time step (t does not increase or is absent) and dt = {} s", k, dt));
  return h;
}

// v_L of memory_friction, by the runtime's lag (control::VelocityLag).
std::vector<double> lagged_velocity(const FrictionData& d, double T, double dt) {
  const std::size_t n = d.qd.size();
  std::vector<double> v(n);
  control::VelocityLag lag(T, dt);
  for (std::size_t k = 0; k < n; ++k) v[k] = lag.update(d.qd[k], k == 0 ? dt : step_before(d, k, dt));
  return v;
}
}  // namespace

std::vector<double> memory_friction(const control::FrictionModel& m, double T, const FrictionData& d, double dt) {
  const std::size_t n = d.qd.size();
  if (d.q.size() != n || (!d.t.empty() && d.t.size() != n))
    throw std::invalid_argument("memory_friction: q, qd (and t) of the same size needed");
  if (!(T > 0)) throw std::invalid_argument(fmt::format("memory_friction: T_L = {} s must be > 0", T));
  // The runtime feed-forward itself (what a tuning file with a velocity lag configures), over the log.
  control::FrictionCompensator ff(m, T, dt);
  std::vector<double> f(n);
  for (std::size_t k = 0; k < n; ++k) f[k] = ff.step(d.q[k], d.qd[k], k == 0 ? dt : step_before(d, k, dt));
  return f;
}

// The frictional-memory lag T_L is searched within [kTmin, kTmax] [s].
constexpr double kTmin = 1e-4, kTmax = 10.0;

JointFrictionFit refit_memory_joint(const FrictionFitResult& stat, const FrictionData& d, double dt,
                                    const FrictionFitOptions& static_options, const JointFrictionFitOptions& o) {
  check(d, "refit_memory_joint");
  if (!(dt > 0)) throw std::invalid_argument("refit_memory_joint: dt must be > 0");
  // Two starts on a grid of T_L (4 points per decade from max(dt/2, kTmin) to 2 s), each the T_L
  // with the lowest RMS over all samples: (a) the static model as fitted; (b) the static model
  // fitted again (fit_friction, the same options) to the lagged velocity v_L. The refit is a local
  // search and either start can be the better one: the raw-velocity fit may sit where a side's
  // Stribeck part has no gradient (tau_s = tau_c, alpha = 0), the v_L fit may have set parameters
  // aside (no data) that the joint refit needs. Both are refitted; the lower RMS is kept.
  struct Start {
    FrictionFitResult fit;
    double T = kTmin, rms = kInf;
  };
  Start raw{stat, kTmin, kInf}, lag{stat, kTmin, kInf};
  const double t0 = std::max(0.5 * dt, kTmin);
  FrictionData lagged = d;
  for (int i = 0;; ++i) {
    const double T = t0 * std::pow(10.0, 0.25 * i);
    if (T > 2.0) break;
    const double r = rms_of(memory_friction(stat.model, T, d, dt), d.tau_f);
    if (r < raw.rms) raw = {stat, T, r};
    lagged.qd = lagged_velocity(d, T, dt);
    try {
      FrictionFitResult f = fit_friction(lagged, nullptr, static_options);
      const double rf = rms_of(memory_friction(f.model, T, d, dt), d.tau_f);
      if (rf < lag.rms) lag = {std::move(f), T, rf};
    } catch (const std::exception&) {
      // too little motion of v_L at this lag (a ComputationError): not a start
    }
  }
  struct Solved {
    JointFrictionFit fit;
    std::size_t iterations = 0;
    double T0 = 0;
  };
  auto solve_from = [&](const Start& st) {
    const StaticMap sm(st.fit, o.min_speed);
    const std::size_t ns = sm.idx.size();
    std::vector<double> x = sm.start(st.fit.model), lo = sm.lo, hi = sm.hi;
    x.push_back(std::log(st.T)), lo.push_back(std::log(kTmin)), hi.push_back(std::log(kTmax));
    const control::FrictionModel& base = st.fit.model;
    auto predict = [&, ns](const double* xx) { return memory_friction(sm.apply(base, xx), std::exp(xx[ns]), d, dt); };
    Solved s;
    s.T0 = st.T;
    s.fit = solve_keep_better(predict, d, x, lo, hi, sm, base, rms_of(predict(x.data()), d.tau_f), o.max_iterations,
                              s.iterations);
    s.fit.memory_time = std::exp(x[ns]);
    s.fit.at_bound = near_bound(x[ns], lo[ns], hi[ns]);
    return s;
  };
  Solved a = solve_from(raw);
  const bool have_lag = std::isfinite(lag.rms);
  const std::string other =
      have_lag ? "" : "; no static fit to v_L (too little motion at every lag)";
  bool from_lag = false;
  if (have_lag) {
    Solved b = solve_from(lag);
    if (b.fit.rms < a.fit.rms) a = std::move(b), from_lag = true;
  }
  JointFrictionFit r = std::move(a.fit);
  std::vector<double> f_static(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) f_static[k] = control::friction_torque(stat.model, d.q[k], d.qd[k]);
  const double rms_static = rms_of(f_static, d.tau_f);
  r.message = fmt::format("frictional memory + static (B.4) jointly: {} static parameters and T_L = {:.4g} s, {} "
                          "iterations, RMS {:.4g} (static) -> {:.4g} (start: T_L = {:.3g} s, {}) -> {:.4g} N m{}{}{}",
                          r.free_static, r.memory_time, a.iterations, rms_static, r.rms_staged, a.T0,
                          from_lag ? "static part fitted to v_L" : "the static fit", r.rms,
                          r.improved ? "" : " (not lower: start kept)", r.at_bound ? "; T_L ended on its bound" : "",
                          other);
  return r;
}

JointFrictionFit refine_memory_with_term(const FrictionFitResult& stat, const JointFrictionFit& start,
                                         const std::vector<double>& phi, std::size_t m, std::vector<double>& coef,
                                         const FrictionData& d, double dt, const JointFrictionFitOptions& o) {
  check(d, "refine_memory_with_term");
  if (!(dt > 0)) throw std::invalid_argument("refine_memory_with_term: dt must be > 0");
  if (phi.size() != d.size() * m || coef.size() != m || !(start.memory_time > 0))
    throw std::invalid_argument("refine_memory_with_term: the basis, its coefficients or the start's T_L are wrong");
  const StaticMap sm(stat, o.min_speed);
  const std::size_t ns = sm.idx.size();
  std::vector<double> x = sm.start(start.model), lo = sm.lo, hi = sm.hi;
  x.push_back(std::log(std::clamp(start.memory_time, kTmin, kTmax)));
  lo.push_back(std::log(kTmin)), hi.push_back(std::log(kTmax));
  for (double c : coef) x.push_back(c), lo.push_back(-kInf), hi.push_back(kInf);
  const control::FrictionModel& base = start.model;
  auto predict = [&, ns, m](const double* xx) {
    std::vector<double> f = memory_friction(sm.apply(base, xx), std::exp(xx[ns]), d, dt);
    for (std::size_t i = 0; i < f.size(); ++i)
      for (std::size_t c = 0; c < m; ++c) f[i] += xx[ns + 1 + c] * phi[i * m + c];
    return f;
  };
  std::size_t iterations = 0;
  JointFrictionFit r = solve_keep_better(predict, d, x, lo, hi, sm, base, rms_of(predict(x.data()), d.tau_f),
                                         o.max_iterations, iterations);
  r.memory_time = std::exp(x[ns]);
  r.at_bound = near_bound(x[ns], lo[ns], hi[ns]);
  r.parameters = static_cast<int>(ns + 1);  // the model's own; the caller adds the term's m
  if (r.improved) coef.assign(x.begin() + static_cast<std::ptrdiff_t>(ns + 1), x.end());
  r.message = fmt::format("frictional memory + static (B.4) + additive term jointly: {} iterations, RMS {:.4g} -> "
                          "{:.4g} N m, T_L = {:.4g} s{}",
                          iterations, r.rms_staged, r.rms, r.memory_time, r.improved ? "" : " (not lower: start kept)");
  return r;
}

}  // namespace teletune::ident
