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
///   Sigma' = zeta(t) u + rho(t),   0 < zeta_min <= zeta(t) <= zeta_max,   |rho'| <= C,
/// i.e. Sigma'' in [-C, C] + [zeta_min, zeta_max] u' (Levant 1993, "Sliding order and sliding
/// accuracy in sliding mode control", Int. J. Control 58(6), condition for the super-twisting
/// algorithm with K_m = zeta_min, K_M = zeta_max, alpha = k2, lambda = k1):
///   zeta_min k2 > C   and   k1^2 >= 4 C (zeta_max k2 + C) / (zeta_min^2 (zeta_min k2 - C)).
/// Both bounds of the gain enter k1's bound: on the twisting of the trajectory the worst case in
/// the phase plane takes zeta_max where the integral term pushes outwards and zeta_min where the
/// proportional term must pull back (Levant's majorant curve). With zeta_min = zeta_max = 1 this is
/// the inequality of Levant 1998 (Automatica 34(3), the same as (A.5) with lambda_1 = k2/C,
/// lambda_0 = k1/sqrt(C)): k2 > C and k1^2 >= 4 C (k2 + C) / (k2 - C).
inline StaGainCheck sta_gain_conditions(double k1, double k2, double C, double zeta_min = 1.0,
                                        double zeta_max = 1.0) noexcept {
  if (!all_finite(k1, k2, C, zeta_min, zeta_max) || k1 < 0.0 || k2 < 0.0 || C < 0.0 || !(zeta_min > 0.0) ||
      !(zeta_max >= zeta_min))
    return StaGainCheck::kInvalidInput;
  if (!(zeta_min * k2 > C)) return StaGainCheck::kK2TooSmall;
  if (k1 * k1 * zeta_min * zeta_min * (zeta_min * k2 - C) < 4.0 * C * (zeta_max * k2 + C))
    return StaGainCheck::kK1TooSmall;
  return StaGainCheck::kOk;
}

/// Smallest k2 of the conditions above (strict: k2 must exceed it): C / zeta_min; NaN if invalid.
inline double sta_k2_bound(double C, double zeta_min) noexcept {
  if (!all_finite(C, zeta_min) || C < 0.0 || !(zeta_min > 0.0)) return std::nan("");
  return C / zeta_min;
}

/// Smallest k1 of the conditions above for a given k2 > C / zeta_min; NaN otherwise.
inline double sta_k1_bound(double k2, double C, double zeta_min, double zeta_max) noexcept {
  const double b2 = sta_k2_bound(C, zeta_min);
  if (!std::isfinite(b2) || !std::isfinite(k2) || !(k2 > b2) || !std::isfinite(zeta_max) || !(zeta_max >= zeta_min))
    return std::nan("");
  return std::sqrt(4.0 * C * (zeta_max * k2 + C) / (zeta_min * zeta_min * (zeta_min * k2 - C)));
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
