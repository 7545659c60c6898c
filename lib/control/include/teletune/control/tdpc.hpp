#pragma once
// Time-domain passivity controller of Hannaford & Ryu (IEEE Trans. Robotics and Automation 18(1),
// 2002, "Time-domain passivity control of haptic interfaces"), one port, impedance causality.
//
// Port: velocity v in, force f out, with f v the power entering the observed element (a damper
// f = b v, b > 0, is passive). Passivity observer with the controller's own dissipation included:
//   E(n) = T sum_{k<=n} (f(k) + alpha(k) v(k)) v(k)
// Passivity controller: a variable series damper alpha(n) >= 0 acting when the observed energy
// would turn negative,
//   E_pre(n) = E(n-1) + T f(n) v(n);   alpha(n) = -E_pre(n) / (T v(n)^2) if E_pre(n) < 0, else 0
//   f_out(n) = f(n) + alpha(n) v(n)
// so that E(n) = E_pre(n) + T alpha v^2 = 0: the port stays passive, E(n) >= 0 for all n.
// With |v| < v_min or alpha capped at alpha_max the energy cannot be restored in that sample and
// the step reports kSaturated (E may then stay below 0 until the next samples dissipate it).
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"

namespace teletune::control {

struct TdpcConfig {
  double T = 0.004;       ///< sample time [s]
  double v_min = 1e-9;    ///< below this |v| [m/s] no damping is applied (alpha would blow up)
  double alpha_max = std::numeric_limits<double>::infinity();  ///< cap of alpha [N s/m]
};

class Tdpc {
 public:
  explicit Tdpc(const TdpcConfig& c = {}) : cfg_(c) {
    if (!(c.T > 0.0) || !std::isfinite(c.T)) throw std::invalid_argument("TdpcConfig.T must be finite and > 0");
    if (!(c.v_min >= 0.0) || !std::isfinite(c.v_min)) throw std::invalid_argument("TdpcConfig.v_min must be finite and >= 0");
    if (!(c.alpha_max > 0.0)) throw std::invalid_argument("TdpcConfig.alpha_max must be > 0");
  }
  const TdpcConfig& config() const noexcept { return cfg_; }
  void reset() noexcept { E_ = alpha_ = 0.0; }

  /// f: force of the observed element (power f v into it), v: port velocity; f_out: the force to
  /// apply. Non-finite input: f_out = 0, state untouched.
  StepStatus step(double f, double v, double& f_out) noexcept {
    if (!all_finite(f, v)) {
      f_out = 0.0;
      return StepStatus::kNonFiniteInput;
    }
    const double T = cfg_.T;
    const double E_pre = E_ + T * f * v;
    StepStatus status = StepStatus::kOk;
    alpha_ = 0.0;
    if (E_pre < 0.0) {
      if (std::fabs(v) > cfg_.v_min) {
        alpha_ = -E_pre / (T * v * v);
        if (alpha_ > cfg_.alpha_max) {
          alpha_ = cfg_.alpha_max;
          status = StepStatus::kSaturated;
        }
      } else {
        status = StepStatus::kSaturated;
      }
    }
    f_out = f + alpha_ * v;
    E_ = E_pre + T * alpha_ * v * v;
    if (status == StepStatus::kOk && E_ < 0.0) E_ = 0.0;  // rounding of -E_pre + E_pre
    return status;
  }
  double energy() const noexcept { return E_; }   ///< observed energy including the PC [J]
  double alpha() const noexcept { return alpha_; }  ///< damping of the last step [N s/m]

 private:
  TdpcConfig cfg_;
  double E_ = 0.0, alpha_ = 0.0;
};

}  // namespace teletune::control
