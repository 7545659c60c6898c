#include "teletune/control/levant.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace teletune::control {

double levant_standard_lambda(int j) noexcept {
  static constexpr std::array<double, 6> kLambda{1.1, 1.5, 2.0, 3.0, 5.0, 8.0};
  if (j < 0 || j > 5) return std::numeric_limits<double>::quiet_NaN();
  return kLambda[static_cast<std::size_t>(j)];
}

LevantDifferentiator::LevantDifferentiator(const LevantConfig& config) : config_(config) {
  if (config.order < 1 || config.order > kMaxOrder)
    throw std::invalid_argument("LevantConfig.order must be in 1..5");
  if (!(config.lipschitz > 0.0) || !std::isfinite(config.lipschitz))
    throw std::invalid_argument("LevantConfig.lipschitz must be finite and > 0");
  if (!(config.dt > 0.0) || !std::isfinite(config.dt))
    throw std::invalid_argument("LevantConfig.dt must be finite and > 0");
  if (config.substeps < 1) throw std::invalid_argument("LevantConfig.substeps must be >= 1");
  const int n = config.order;
  bool explicit_lambda = false;
  for (int i = 0; i <= n; ++i) explicit_lambda = explicit_lambda || config.row_lambda[static_cast<std::size_t>(i)] != 0.0;
  if (explicit_lambda)
    for (int i = 0; i <= n; ++i) {
      const double l = config.row_lambda[static_cast<std::size_t>(i)];
      if (!(l > 0.0) || !std::isfinite(l))
        throw std::invalid_argument("LevantConfig.row_lambda[" + std::to_string(i) +
                                    "] must be finite and > 0 (or all of rows 0..order zero for Levant's values)");
    }
  h_ = config.dt / config.substeps;
  for (int i = 0; i <= n; ++i) {
    const double m = static_cast<double>(n + 1 - i);  // 1/m is the power of L on row i (A.6)
    gain_[static_cast<std::size_t>(i)] =
        (explicit_lambda ? config.row_lambda[static_cast<std::size_t>(i)] : levant_standard_lambda(n - i)) *
        std::pow(config.lipschitz, 1.0 / m);
    power_[static_cast<std::size_t>(i)] = (m - 1.0) / m;
  }
}

void LevantDifferentiator::reset(double f0) noexcept {
  z_.fill(0.0);
  z_[0] = std::isfinite(f0) ? f0 : 0.0;
  out_ = z_;
  primed_ = std::isfinite(f0);
}

StepStatus LevantDifferentiator::step(double f) noexcept {
  if (!std::isfinite(f)) return StepStatus::kNonFiniteInput;
  if (!primed_) reset(f);
  const int n = config_.order;
  std::array<double, kMaxOrder + 1> nu{};
  out_ = z_;  // the estimate at this sample's time t_k (state integrated up to t_k)
  for (int s = 0; s < config_.substeps; ++s) {
    // (A.6): nu_i = -gain_i |e_i|^{p_i} sign(e_i) + z_{i+1}, e_0 = z_0 - f, e_i = z_i - nu_{i-1}
    double ref = f;
    for (int i = 0; i <= n; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      const double e = z_[iu] - ref;
      const double sgn = e > 0.0 ? 1.0 : (e < 0.0 ? -1.0 : 0.0);
      const double mag = (i == n) ? 1.0 : std::pow(std::fabs(e), power_[iu]);
      nu[iu] = -gain_[iu] * mag * sgn + (i < n ? z_[iu + 1] : 0.0);
      ref = nu[iu];
    }
    // Euler step with the Taylor terms of the integrator chain (Livne & Levant 2014), which
    // keep the sampled accuracy |z_i - f^(i)| = O(tau^{n+1-i}) (plain Euler leaves O(tau) on
    // every z_i): z_i += tau nu_i + sum_{j=2}^{n-i} tau^j / j! z_{i+j}, all from the old state.
    for (int i = 0; i <= n; ++i) {
      double acc = h_ * nu[static_cast<std::size_t>(i)];
      double c = h_;
      for (int j = 2; i + j <= n; ++j) {
        c *= h_ / j;
        acc += c * z_[static_cast<std::size_t>(i + j)];
      }
      z_[static_cast<std::size_t>(i)] += acc;
    }
  }
  return StepStatus::kOk;
}

double LevantDifferentiator::estimate(int k) const noexcept {
  if (k < 0 || k > config_.order) return std::numeric_limits<double>::quiet_NaN();
  return out_[static_cast<std::size_t>(k)];
}

std::vector<std::vector<double>> differentiate_levant(const std::vector<double>& f,
                                                      const LevantConfig& config) {
  LevantDifferentiator diff(config);
  std::vector<std::vector<double>> out(static_cast<std::size_t>(config.order + 1));
  if (f.empty()) return out;
  for (auto& row : out) row.resize(f.size());
  // Start from the first finite sample so the transient does not begin at z_0 = 0.
  for (double v : f) {
    if (std::isfinite(v)) {
      diff.reset(v);
      break;
    }
  }
  for (std::size_t i = 0; i < f.size(); ++i) {
    diff.step(f[i]);
    for (int k = 0; k <= config.order; ++k) out[static_cast<std::size_t>(k)][i] = diff.estimate(k);
  }
  return out;
}

}  // namespace teletune::control
