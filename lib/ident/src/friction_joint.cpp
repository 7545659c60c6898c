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
  ceres::Problem prob;
  prob.AddResidualBlock(cost, nullptr, x.data());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(lo[i])) prob.SetParameterLowerBound(x.data(), static_cast<int>(i), lo[i]);
    if (std::isfinite(hi[i])) prob.SetParameterUpperBound(x.data(), static_cast<int>(i), hi[i]);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &prob, &sum);
  return sum;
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

}  // namespace teletune::ident
