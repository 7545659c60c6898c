// Derivatives of a position log when velocity/acceleration are not logged (appendix A).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"
#include "teletune/ident/friction_fit.hpp"

namespace teletune::ident {

const char* to_string(DiffMethod m) { return m == DiffMethod::kLevant ? "levant" : "linear"; }
DiffMethod diff_method_from_string(const std::string& s) {
  if (s == "levant") return DiffMethod::kLevant;
  if (s == "linear") return DiffMethod::kLinear;
  throw std::invalid_argument(fmt::format("differentiator '{}': expected levant or linear", s));
}

namespace {
// Zero-phase linear derivative: dirty derivative forward, first-order low-pass backward.
std::vector<double> zero_phase_derivative(const std::vector<double>& f, double dt, double wp) {
  control::DirtyDerivative dd({wp, dt});
  std::vector<double> y(f.size());
  if (f.empty()) return y;
  dd.reset(f.front());
  for (std::size_t i = 0; i < f.size(); ++i) {
    dd.step(f[i]);
    y[i] = dd.derivative();
  }
  // Start the forward filter on the initial slope to shorten the transient: redo with the
  // first difference as initial state is not exposed; the backward pass smooths it anyway.
  const double wt = wp * dt;
  const double b = wt / (2.0 + wt), a = (2.0 - wt) / (2.0 + wt);  // Tustin of wp/(s+wp)
  std::vector<double> out(f.size());
  double yprev = y.back(), xprev = y.back();
  for (std::size_t k = f.size(); k-- > 0;) {
    const double o = a * yprev + b * (y[k] + xprev);
    out[k] = o;
    yprev = o;
    xprev = y[k];
  }
  return out;
}
}  // namespace

Derivatives differentiate_position(const std::vector<double>& q, const DifferentiationOptions& opt) {
  if (!(opt.dt > 0) || !std::isfinite(opt.dt))
    throw std::invalid_argument("differentiation: dt must be finite and > 0");
  Derivatives d;
  const double wp = opt.bandwidth > 0 ? opt.bandwidth : 0.1 * M_PI / opt.dt;
  std::vector<double> qd_lin = zero_phase_derivative(q, opt.dt, wp);
  std::vector<double> qdd_lin = zero_phase_derivative(qd_lin, opt.dt, wp);
  if (opt.method == DiffMethod::kLinear) {
    d.qd = std::move(qd_lin);
    d.qdd = std::move(qdd_lin);
    return d;
  }
  double L = opt.lipschitz;
  if (!(L > 0)) {
    std::vector<double> j = zero_phase_derivative(qdd_lin, opt.dt, wp);
    // Skip the filter transients at both ends; a high percentile rather than the maximum, so the
    // jerk spikes of stick-slip transitions do not set the gain (which would amplify chattering).
    const std::size_t skip = std::min<std::size_t>(j.size() / 10, static_cast<std::size_t>(5.0 / (wp * opt.dt)) + 1);
    std::vector<double> a;
    for (std::size_t i = skip; i + skip < j.size(); ++i) a.push_back(std::abs(j[i]));
    double m = 0;
    if (!a.empty()) {
      const auto at = a.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(a.size() - 1));
      std::nth_element(a.begin(), at, a.end());
      m = *at;
    }
    L = std::max(2.0 * m, 1e-6);
  }
  control::LevantConfig cfg;
  cfg.order = 2;
  cfg.lipschitz = L;
  cfg.dt = opt.dt;
  cfg.substeps = std::max(1, opt.substeps);
  auto z = control::differentiate_levant(q, cfg);
  d.qd = std::move(z[1]);
  d.qdd = std::move(z[2]);
  d.lipschitz_used = L;
  return d;
}

namespace {
// Linear interpolation of (x, y) at the increasing abscissae xs (clamped at the ends).
std::vector<double> interp(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& xs) {
  std::vector<double> out(xs.size());
  std::size_t j = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    while (j + 2 < x.size() && x[j + 1] < xs[i]) ++j;
    const double a = std::clamp((xs[i] - x[j]) / (x[j + 1] - x[j]), 0.0, 1.0);
    out[i] = y[j] + a * (y[j + 1] - y[j]);
  }
  return out;
}
}  // namespace

Derivatives differentiate_position_stamped(const std::vector<double>& q, const std::vector<double>& t,
                                           DifferentiationOptions opt) {
  if (t.size() != q.size()) throw std::invalid_argument("differentiation: time stamps and q sizes differ");
  if (q.size() < 2) return differentiate_position(q, opt);
  std::vector<double> steps(q.size() - 1);
  for (std::size_t k = 0; k + 1 < q.size(); ++k) {
    steps[k] = t[k + 1] - t[k];
    if (!(steps[k] > 0)) throw std::invalid_argument("differentiation: time stamps must increase");
  }
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  opt.dt = steps[steps.size() / 2];
  const auto n = static_cast<std::size_t>(std::floor((t.back() - t.front()) / opt.dt)) + 1;
  std::vector<double> grid(n);
  for (std::size_t k = 0; k < n; ++k) grid[k] = t.front() + static_cast<double>(k) * opt.dt;
  const Derivatives u = differentiate_position(interp(t, q, grid), opt);
  Derivatives d;
  d.lipschitz_used = u.lipschitz_used;
  if (n < 2) return differentiate_position(q, opt);
  d.qd = interp(grid, u.qd, t);
  d.qdd = interp(grid, u.qdd, t);
  return d;
}

}  // namespace teletune::ident
