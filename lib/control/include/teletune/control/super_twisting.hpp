#pragma once
// Super-twisting algorithm (3.59) as the switching law of the 1-DOF sliding controllers:
//   u = -k1 |Sigma|^{1/2} sgn(Sigma) + nu,   nu' = -k2 sgn(Sigma)
// (nu integrated by explicit Euler). The discontinuity is confined to nu', so v is continuous.
#include <cmath>
#include <stdexcept>
#include <string>

#include "teletune/control/smc.hpp"

namespace teletune::control {

/// Which sufficient condition of sta_gain_conditions() failed.
enum class StaGainCheck : int { kOk = 0, kInvalidInput = 1, kK2TooSmall = 2, kK1TooSmall = 3 };

/// Sufficient finite-time convergence conditions of the super-twisting algorithm for
/// Sigma' = u + rho(t), |rho'| <= C (Levant 1998, "Robust exact differentiation via sliding mode
/// technique", Automatica 34(3); the same inequalities as (A.5) with lambda_1 = k2/C,
/// lambda_0 = k1/sqrt(C)):  k2 > C  and  k1^2 >= 4 C (k2 + C) / (k2 - C).
/// With a control gain zeta != 1 (Sigma' = zeta u + rho), pass k1 zeta_min, k2 zeta_min.
inline StaGainCheck sta_gain_conditions(double k1, double k2, double C) noexcept {
  if (!all_finite(k1, k2, C) || k1 < 0.0 || k2 < 0.0 || C < 0.0)
    return StaGainCheck::kInvalidInput;
  if (!(k2 > C)) return StaGainCheck::kK2TooSmall;
  if (k1 * k1 < 4.0 * C * (k2 + C) / (k2 - C)) return StaGainCheck::kK1TooSmall;
  return StaGainCheck::kOk;
}

struct SuperTwistingConfig {
  double k1 = 20.0;  ///< proportional gain of |Sigma|^{1/2} [m^{1/2} s^{-3/2}], >= 0
  double k2 = 10.0;  ///< integral gain [m/s^3], >= 0
};

/// (3.59) as a law for SlidingController.
class SuperTwisting {
 public:
  using Config = SuperTwistingConfig;
  SuperTwisting(const Config& c, double dt, const std::string& who) : c_(c), dt_(dt) {
    if (!(c.k1 >= 0.0) || !std::isfinite(c.k1))
      throw std::invalid_argument(who + ".law.k1 must be finite and >= 0");
    if (!(c.k2 >= 0.0) || !std::isfinite(c.k2))
      throw std::invalid_argument(who + ".law.k2 must be finite and >= 0");
  }
  void reset() noexcept { nu_ = 0.0; }
  double step(double Sigma) noexcept {
    const double s = switching(Switching::kSign, Sigma, 0.0);
    const double u = -c_.k1 * std::sqrt(std::fabs(Sigma)) * s + nu_;
    nu_ -= c_.k2 * s * dt_;
    return u;
  }
  double integral() const noexcept { return nu_; }  ///< nu = -k2 int sgn(Sigma)
  const Config& config() const noexcept { return c_; }

 private:
  Config c_;
  double dt_;
  double nu_ = 0.0;
};

using MasterStaConfig = SlidingConfig<MasterDevice, SuperTwisting>;
using SlaveStaConfig = SlidingConfig<SlaveDevice, SuperTwisting>;
using MasterSta = SlidingController<MasterDevice, SuperTwisting>;
using SlaveSta = SlidingController<SlaveDevice, SuperTwisting>;

}  // namespace teletune::control
