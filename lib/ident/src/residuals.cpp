#include "teletune/ident/residuals.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::ident {

void ResidualOptions::validate() const {
  if (lags < 1 || lags > 10000) throw UsageError(fmt::format("residual lags {} must be in 1..10000", lags));
  if (!(confidence > 0 && confidence < 1))
    throw UsageError(fmt::format("residual confidence {} must be in (0, 1)", confidence));
}

double normal_quantile(double p) {
  if (!(p > 0 && p < 1)) throw UsageError(fmt::format("normal quantile of {}: p must be in (0, 1)", p));
  // Phi(x) = erfc(-x / sqrt 2) / 2 is increasing: bisection on [-40, 40] to double precision.
  double lo = -40, hi = 40;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(lo)); ++i) {
    const double mid = 0.5 * (lo + hi);
    if (0.5 * std::erfc(-mid / std::numbers::sqrt2) < p)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {
/// sum_k a[k] b[k - tau] over the k where both exist (tau may be negative).
double lagged_sum(const std::vector<double>& a, const std::vector<double>& b, long tau) {
  const long n = static_cast<long>(a.size());
  double s = 0;
  for (long k = std::max(0L, tau); k < std::min(n, n + tau); ++k)
    s += a[static_cast<std::size_t>(k)] * b[static_cast<std::size_t>(k - tau)];
  return s;
}
std::vector<double> demean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  std::vector<double> o(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) o[k] = v[k] - m;
  return o;
}
}  // namespace

ResidualAnalysis analyse_residuals(const std::vector<double>& u_in, const std::vector<double>& e_in,
                                   const ResidualOptions& opt) {
  opt.validate();
  if (u_in.size() != e_in.size())
    throw InputError({}, fmt::format("residual analysis: input and residual lengths differ ({} and {})",
                                     u_in.size(), e_in.size()));
  const long M = opt.lags;
  if (static_cast<long>(e_in.size()) < 2 * (M + 1))
    throw InputError({}, fmt::format("residual analysis: {} samples are too few for {} lags", e_in.size(), M));
  const std::vector<double> e = demean(e_in), u = demean(u_in);
  ResidualAnalysis r;
  r.lags = opt.lags;
  r.samples = e.size();
  const double N = static_cast<double>(e.size());
  const double ee = lagged_sum(e, e, 0), uu = lagged_sum(u, u, 0);
  r.autocorrelation.assign(static_cast<std::size_t>(M + 1), 0.0);
  r.cross_correlation.assign(static_cast<std::size_t>(2 * M + 1), 0.0);
  std::vector<double> ru(static_cast<std::size_t>(M + 1), 0.0);
  if (ee > 0) {
    for (long t = 0; t <= M; ++t) r.autocorrelation[static_cast<std::size_t>(t)] = lagged_sum(e, e, t) / ee;
  } else {
    r.autocorrelation[0] = 1;  // a perfect model: no correlation to find
  }
  if (uu > 0)
    for (long t = 0; t <= M; ++t) ru[static_cast<std::size_t>(t)] = lagged_sum(u, u, t) / uu;
  const double euu = std::sqrt(ee * uu);
  if (euu > 0)
    for (long t = -M; t <= M; ++t) r.cross_correlation[static_cast<std::size_t>(t + M)] = lagged_sum(e, u, t) / euu;
  // P = sum_{|k| <= M} r_e(k) r_u(k) (both even functions of k).
  double P = r.autocorrelation[0] * ru[0];
  for (long k = 1; k <= M; ++k) P += 2 * r.autocorrelation[static_cast<std::size_t>(k)] * ru[static_cast<std::size_t>(k)];
  P = std::max(P, 1.0 / N);  // a sample P can fall to or below 0; keep the band positive
  const double z = normal_quantile(0.5 + 0.5 * opt.confidence);
  auto sidak = [&](long m) { return normal_quantile(0.5 + 0.5 * std::pow(opt.confidence, 1.0 / static_cast<double>(m))); };
  r.bound_99 = z / std::sqrt(N);
  r.cross_bound_99 = z * std::sqrt(P / N);
  r.simultaneous_bound_99 = sidak(M) / std::sqrt(N);
  r.cross_simultaneous_bound_99 = sidak(2 * M + 1) * std::sqrt(P / N);
  for (long t = 1; t <= M; ++t) {
    const double a = std::abs(r.autocorrelation[static_cast<std::size_t>(t)]);
    r.max_autocorrelation = std::max(r.max_autocorrelation, a);
    r.autocorrelation_outside += a > r.bound_99;
  }
  for (double c : r.cross_correlation) {
    r.max_cross_correlation = std::max(r.max_cross_correlation, std::abs(c));
    r.cross_correlation_outside += std::abs(c) > r.cross_bound_99;
  }
  r.whiteness_pass = r.max_autocorrelation <= r.simultaneous_bound_99;
  r.independence_pass = r.max_cross_correlation <= r.cross_simultaneous_bound_99;
  return r;
}

}  // namespace teletune::ident
