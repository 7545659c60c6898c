#pragma once
// Linear differentiators of appendix A, (A.9)-(A.10): Tustin discretisations of
//   first order (dirty derivative)  H(s) = wp s / (s + wp)
//   second order                    H(s) = wn^2 s / (s^2 + 2 zeta wn s + wn^2)
// With wp = 100 rad/s, dt = 4 ms the first gives (A.9) H_HF(z) = 250/3 (z-1)/(z-2/3);
// with wp = 1 rad/s it gives (A.10) H_LF(z) = 500 (z-1)/(501 z - 499).
// Real-time: step() is noexcept and allocation-free; header-only.
#include <cmath>
#include <stdexcept>

#include "teletune/control/common.hpp"

namespace teletune::control {

struct DirtyDerivativeConfig {
  double bandwidth = 100.0;  ///< wp > 0 [rad/s]: pole of wp s/(s + wp)
  double dt = 0.004;         ///< sample time [s], > 0
};

/// First-order linear differentiator (A.9)/(A.10): y_k = a y_{k-1} + b (f_k - f_{k-1}),
/// b = 2 wp / (2 + wp dt), a = (2 - wp dt) / (2 + wp dt)  (Tustin of wp s/(s+wp)).
class DirtyDerivative {
 public:
  explicit DirtyDerivative(const DirtyDerivativeConfig& config) : config_(config) {
    if (!(config.bandwidth > 0.0) || !std::isfinite(config.bandwidth))
      throw std::invalid_argument("DirtyDerivativeConfig.bandwidth must be finite and > 0");
    if (!(config.dt > 0.0) || !std::isfinite(config.dt))
      throw std::invalid_argument("DirtyDerivativeConfig.dt must be finite and > 0");
    const double wt = config.bandwidth * config.dt;
    b_ = 2.0 * config.bandwidth / (2.0 + wt);
    a_ = (2.0 - wt) / (2.0 + wt);
  }
  /// Steady state for a constant input f0 (derivative 0). Before the first reset, the first
  /// valid step() does this.
  void reset(double f0) noexcept {
    f_prev_ = std::isfinite(f0) ? f0 : 0.0;
    y_ = 0.0;
    primed_ = std::isfinite(f0);
  }
  StepStatus step(double f) noexcept {
    if (!std::isfinite(f)) return StepStatus::kNonFiniteInput;
    if (!primed_) reset(f);
    y_ = a_ * y_ + b_ * (f - f_prev_);
    f_prev_ = f;
    return StepStatus::kOk;
  }
  double derivative() const noexcept { return y_; }
  /// Coefficients of H(z) = b (z - 1) / (z - a).
  double b() const noexcept { return b_; }
  double a() const noexcept { return a_; }

 private:
  DirtyDerivativeConfig config_;
  double a_ = 0.0, b_ = 0.0;
  double f_prev_ = 0.0, y_ = 0.0;
  bool primed_ = false;
};

struct SecondOrderDifferentiatorConfig {
  double bandwidth = 100.0;  ///< wn > 0 [rad/s]
  double damping = 0.7071;   ///< zeta > 0 [-]
  double dt = 0.004;         ///< sample time [s], > 0
};

/// Second-order linear differentiator wn^2 s / (s^2 + 2 zeta wn s + wn^2), Tustin:
/// with K = 2/dt, a0 = K^2 + 2 zeta wn K + wn^2,
///   H(z) = (wn^2 K / a0) (1 - z^-2) / (1 + a1 z^-1 + a2 z^-2),
///   a1 = (2 wn^2 - 2 K^2) / a0,  a2 = (K^2 - 2 zeta wn K + wn^2) / a0.
class SecondOrderDifferentiator {
 public:
  explicit SecondOrderDifferentiator(const SecondOrderDifferentiatorConfig& config)
      : config_(config) {
    if (!(config.bandwidth > 0.0) || !std::isfinite(config.bandwidth))
      throw std::invalid_argument(
          "SecondOrderDifferentiatorConfig.bandwidth must be finite and > 0");
    if (!(config.damping > 0.0) || !std::isfinite(config.damping))
      throw std::invalid_argument("SecondOrderDifferentiatorConfig.damping must be finite and > 0");
    if (!(config.dt > 0.0) || !std::isfinite(config.dt))
      throw std::invalid_argument("SecondOrderDifferentiatorConfig.dt must be finite and > 0");
    const double K = 2.0 / config.dt, wn = config.bandwidth, zeta = config.damping;
    const double a0 = K * K + 2.0 * zeta * wn * K + wn * wn;
    b0_ = wn * wn * K / a0;
    a1_ = (2.0 * wn * wn - 2.0 * K * K) / a0;
    a2_ = (K * K - 2.0 * zeta * wn * K + wn * wn) / a0;
  }
  void reset(double f0) noexcept {
    const double f = std::isfinite(f0) ? f0 : 0.0;
    f1_ = f2_ = f;
    y1_ = y2_ = 0.0;
    primed_ = std::isfinite(f0);
  }
  StepStatus step(double f) noexcept {
    if (!std::isfinite(f)) return StepStatus::kNonFiniteInput;
    if (!primed_) reset(f);
    const double y = b0_ * (f - f2_) - a1_ * y1_ - a2_ * y2_;
    f2_ = f1_;
    f1_ = f;
    y2_ = y1_;
    y1_ = y;
    return StepStatus::kOk;
  }
  double derivative() const noexcept { return y1_; }
  double b0() const noexcept { return b0_; }
  double a1() const noexcept { return a1_; }
  double a2() const noexcept { return a2_; }

 private:
  SecondOrderDifferentiatorConfig config_;
  double b0_ = 0.0, a1_ = 0.0, a2_ = 0.0;
  double f1_ = 0.0, f2_ = 0.0, y1_ = 0.0, y2_ = 0.0;
  bool primed_ = false;
};

}  // namespace teletune::control
