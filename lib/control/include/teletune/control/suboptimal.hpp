#pragma once
// Suboptimal second-order sliding mode (thesis 3.5.1, Algorithm 1; Bartolini et al.) as the
// switching law of the 1-DOF sliding controllers. On z1 = Sigma:
//   alpha = alpha*  if (z1 - z_max/2)(z_max - z1) > 0, else 1
//   z_max <- z1     at each extremal point of z1 (z1' = 0: sign change of a Levant estimate)
//   w = -alpha U_max sgn(z1 - z_max/2),   u = int w dt   (3.56)
// z1' is estimated by LevantDifferentiator (Fig. 3.15), order 1 by default.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "teletune/control/levant.hpp"
#include "teletune/control/smc.hpp"

namespace teletune::control {

/// Convergence bound of Algorithm 1 for |H| <= H0, 0 < P1 <= p <= P2 (3.58):
/// U_max > max(H0 / (alpha* P1), 4 H0 / (3 P1 - alpha* P2)); requires alpha* in (0,1) and
/// alpha* < 3 P1 / P2. Returns NaN if these requirements fail.
inline double suboptimal_umax_bound(double H0, double P1, double P2, double alpha_star) noexcept {
  if (!all_finite(H0, P1, P2, alpha_star) || H0 < 0.0 || !(P1 > 0.0) || P2 < P1 ||
      !(alpha_star > 0.0) || !(alpha_star < 1.0) || !(alpha_star < 3.0 * P1 / P2))
    return std::numeric_limits<double>::quiet_NaN();
  const double a = H0 / (alpha_star * P1), b = 4.0 * H0 / (3.0 * P1 - alpha_star * P2);
  return a > b ? a : b;
}

struct SuboptimalConfig {
  double u_max = 20.0;       ///< U_max [m/s^3], > 0
  double alpha_star = 0.5;   ///< alpha* in (0, 1)
  int diff_order = 1;        ///< order of the Levant differentiator on Sigma (1..5)
  double diff_lipschitz = 0.0;  ///< its L [m/s^3]; 0 -> 2 u_max (bound on |Sigma''|)
};

class Suboptimal {
 public:
  using Config = SuboptimalConfig;
  Suboptimal(const Config& c, double dt, const std::string& who)
      : c_(validated(c, who)),
        dt_(dt),
        diff_(LevantConfig{c.diff_order, c.diff_lipschitz > 0.0 ? c.diff_lipschitz : 2.0 * c.u_max,
                           dt, 1}) {}
  void reset() noexcept {
    started_ = false;
    u_ = zmax_ = prev_rate_ = 0.0;
    alpha_ = 1.0;
  }
  double step(double z1) noexcept {
    if (!started_) {  // Algorithm 1 line 2: z_max <- z1(0)
      diff_.reset(z1);
      zmax_ = z1;
      prev_rate_ = 0.0;
      started_ = true;
    }
    diff_.step(z1);
    const double rate = diff_.estimate(1);
    alpha_ = ((z1 - 0.5 * zmax_) * (zmax_ - z1) > 0.0) ? c_.alpha_star : 1.0;
    if ((rate > 0.0 && prev_rate_ < 0.0) || (rate < 0.0 && prev_rate_ > 0.0)) zmax_ = z1;
    if (rate != 0.0) prev_rate_ = rate;
    const double out = u_;  // u = int w: the value integrated up to this sample
    const double w = -alpha_ * c_.u_max * switching(Switching::kSign, z1 - 0.5 * zmax_, 0.0);
    u_ += w * dt_;
    return out;
  }
  double z_max() const noexcept { return zmax_; }
  double alpha() const noexcept { return alpha_; }
  double sigma_rate() const noexcept { return diff_.estimate(1); }
  const Config& config() const noexcept { return c_; }

 private:
  static const Config& validated(const Config& c, const std::string& who) {
    if (!(c.u_max > 0.0) || !std::isfinite(c.u_max))
      throw std::invalid_argument(who + ".law.u_max must be finite and > 0");
    if (!(c.alpha_star > 0.0 && c.alpha_star < 1.0))
      throw std::invalid_argument(who + ".law.alpha_star must be in (0, 1)");
    if (c.diff_order < 1 || c.diff_order > 5)
      throw std::invalid_argument(who + ".law.diff_order must be in 1..5");
    if (!(c.diff_lipschitz >= 0.0) || !std::isfinite(c.diff_lipschitz))
      throw std::invalid_argument(who + ".law.diff_lipschitz must be finite and >= 0");
    return c;
  }
  Config c_;
  double dt_;
  LevantDifferentiator diff_;
  bool started_ = false;
  double u_ = 0.0, zmax_ = 0.0, prev_rate_ = 0.0, alpha_ = 1.0;
};

using MasterSuboptimalConfig = SlidingConfig<MasterDevice, Suboptimal>;
using SlaveSuboptimalConfig = SlidingConfig<SlaveDevice, Suboptimal>;
using MasterSuboptimal = SlidingController<MasterDevice, Suboptimal>;
using SlaveSuboptimal = SlidingController<SlaveDevice, Suboptimal>;

}  // namespace teletune::control
