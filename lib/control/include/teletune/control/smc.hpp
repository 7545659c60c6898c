#pragma once
// Sliding mode control of the 1-DOF master and slave devices (thesis 3.3, 3.7, 6.4).
//
// Both devices share one structure, written on the error e (master: e = x_m; slave:
// e = x_s - k_p x_m^d) and the external term u_ext (master: k_f f_e^d - f_h; slave: f_e):
//   sigma = e' + (bbar/mbar) e + iota,  iota = int_0^t (kbar e + u_ext) / mbar dt
// which is (3.29) for the master and (3.37) for the slave. The integral coefficient is kbar/mbar
// of the same device (the printed (3.27) second line and (3.35) have bbar_m/mbar_m or the
// master's kbar_m/mbar_m: typos, since d sigma/dt must equal I/mbar of (3.24)/(3.34)).
// Then sigma' = e'' + (bbar e' + kbar e + u_ext)/mbar = x'' - v_eq with the nominal equivalent
// control v_eq of (3.33) (master) / (3.39) (slave), so v = v_eq + u_sw gives (3.40) with
// u_sw = -K s(sigma) and the force comes from the inverse dynamics (3.2).
// - ISMC (3.63), Theorem 3.3: Sigma = sigma - sigma(t_0), so Sigma(t_0) = 0 (no reaching phase).
// - Anti-windup (6.4.1-6.4.2): iota is clipped to [-integral_limit, integral_limit];
//   integral_limit = 0 removes the integral part (sigma = e' + bbar/mbar e, as in (6.14)).
// The switching law is a policy (first-order here; super_twisting.hpp, suboptimal.hpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/control/switching.hpp"

namespace teletune::control {

/// (3.48) with |zeta - 1| <= max(zeta_max - 1, 1 - zeta_min):
/// K > [mu + eta_max + max(zeta_max - 1, 1 - zeta_min) veq_max] / zeta_min.
/// Returns NaN if the inputs are not meaningful (zeta_min <= 0, zeta_max < zeta_min, negatives).
inline double smc_gain_bound(double mu, double eta_max, double zeta_min, double zeta_max,
                             double veq_max) noexcept {
  if (!all_finite(mu, eta_max, zeta_min, zeta_max, veq_max) || !(zeta_min > 0.0) ||
      zeta_max < zeta_min || mu < 0.0 || eta_max < 0.0 || veq_max < 0.0)
    return std::numeric_limits<double>::quiet_NaN();
  const double dz = std::max(zeta_max - 1.0, 1.0 - zeta_min);
  return (mu + eta_max + std::max(dz, 0.0) * veq_max) / zeta_min;
}

/// Options of the sliding surface shared by every sliding controller.
struct SurfaceOptions {
  double dt = 0.004;              ///< sample time [s], > 0
  bool integral_sliding = true;   ///< ISMC (3.63): use Sigma = sigma - sigma(t_0)
  double integral_limit = std::numeric_limits<double>::infinity();  ///< |iota| bound [m/s], >= 0
};

/// The sliding variable (3.29)/(3.37) with its integral state, the ISMC offset and anti-windup.
class SlidingSurface {
 public:
  SlidingSurface(const ImpedanceTarget& target, const SurfaceOptions& opt, const std::string& who)
      : t_(target), o_(opt) {
    detail::check_target(target, who + ".target");
    if (!(opt.dt > 0.0) || !std::isfinite(opt.dt))
      throw std::invalid_argument(who + ".surface.dt must be finite and > 0");
    if (!(opt.integral_limit >= 0.0))
      throw std::invalid_argument(who + ".surface.integral_limit must be >= 0");
  }
  void reset() noexcept {
    iota_ = sigma_ = Sigma_ = sigma0_ = prev_ = 0.0;
    last_e_ = last_ed_ = last_u_ = 0.0;
    started_ = false;
  }
  /// Advances iota (trapezoidal rule) and returns true if it was clipped. Inputs must be finite.
  bool update(double e, double ed, double u_ext) noexcept {
    const double g = (t_.kbar * e + u_ext) / t_.mbar;  // integrand of iota
    bool clipped = false;
    if (started_) iota_ += 0.5 * o_.dt * (g + prev_);
    if (iota_ > o_.integral_limit) {
      iota_ = o_.integral_limit;
      clipped = true;
    } else if (iota_ < -o_.integral_limit) {
      iota_ = -o_.integral_limit;
      clipped = true;
    }
    prev_ = g;
    last_e_ = e;
    last_ed_ = ed;
    last_u_ = u_ext;
    sigma_ = ed + t_.bbar / t_.mbar * e + iota_;
    if (!started_) {
      sigma0_ = o_.integral_sliding ? sigma_ : 0.0;
      started_ = true;
    }
    Sigma_ = sigma_ - sigma0_;
    return clipped;
  }
  /// Online change of the desired impedance (variable impedance, 4.5): iota keeps its value and,
  /// with ISMC, the offset is re-based so that Sigma is continuous at the switch (bumpless); the
  /// next update() integrates with the new kbar/mbar. Returns false (target unchanged) for a
  /// non-finite or non-positive target. Allocation-free.
  bool set_target(const ImpedanceTarget& t) noexcept {
    if (!(t.mbar > 0.0) || !std::isfinite(t.mbar) || !(t.bbar >= 0.0) || !std::isfinite(t.bbar) ||
        !(t.kbar >= 0.0) || !std::isfinite(t.kbar))
      return false;
    if (started_) {
      // sigma = ed + (bbar/mbar) e + iota at the last sample, with the new target.
      const double sigma_new = last_ed_ + t.bbar / t.mbar * last_e_ + iota_;
      if (o_.integral_sliding) sigma0_ += sigma_new - sigma_;
      sigma_ = sigma_new;
      Sigma_ = sigma_ - sigma0_;
      prev_ = (t.kbar * last_e_ + last_u_) / t.mbar;
    }
    t_ = t;
    return true;
  }
  double sigma() const noexcept { return sigma_; }    ///< raw sigma (3.29)/(3.37)
  double Sigma() const noexcept { return Sigma_; }    ///< sigma - sigma(t_0) with ISMC, else sigma
  double offset() const noexcept { return sigma0_; }  ///< sigma(t_0) (0 without ISMC)
  double integral() const noexcept { return iota_; }
  const ImpedanceTarget& target() const noexcept { return t_; }
  const SurfaceOptions& options() const noexcept { return o_; }

 private:
  ImpedanceTarget t_;
  SurfaceOptions o_;
  double iota_ = 0.0, sigma_ = 0.0, Sigma_ = 0.0, sigma0_ = 0.0, prev_ = 0.0;
  double last_e_ = 0.0, last_ed_ = 0.0, last_u_ = 0.0;
  bool started_ = false;
};

/// The mapping of one device's signals onto the common error form.
struct ErrorSample {
  double e = 0, ed = 0;  ///< error and its rate
  double u_ext = 0;      ///< external term of sigma's integral
  double veq = 0;        ///< nominal equivalent control (3.33)/(3.39) [m/s^2]
  double a_ref = 0;      ///< reference acceleration inside v_eq (master 0, slave k_p xm''^d)
};

/// Master device (3.29), (3.33), inverse dynamics (3.2).
struct MasterDevice {
  using Params = MasterImpedanceConfig;
  using Signals = MasterSignals;
  static constexpr const char* kName = "master";
  static void validate(const Params& p, const std::string& who) {
    detail::check_estimate(p.estimate, who + ".device.estimate");
    detail::check_target(p.target, who + ".device.target");
    detail::check_finite(p.kf, who + ".device.kf");
  }
  static bool finite(const Signals& s) noexcept { return all_finite(s.x, s.xd, s.fh, s.fe_d); }
  static ErrorSample map(const Params& p, const Signals& s) noexcept {
    return {s.x, s.xd, p.kf * s.fe_d - s.fh, master_impedance_v(p.target, p.kf, s), 0.0};
  }
  static double force(const Params& p, const Signals& s, double v) noexcept {
    return master_inverse_dynamics(p.estimate, s.xd, s.fh, v);
  }
};

/// Slave device (3.37), (3.39) with (3.12), inverse dynamics of (3.13).
struct SlaveDevice {
  using Params = SlaveImpedanceConfig;
  using Signals = SlaveSignals;
  static constexpr const char* kName = "slave";
  static void validate(const Params& p, const std::string& who) {
    detail::check_estimate(p.estimate, who + ".device.estimate");
    detail::check_target(p.target, who + ".device.target");
    detail::check_target(p.master_target, who + ".device.master_target");
    detail::check_finite(p.kp, who + ".device.kp");
    detail::check_finite(p.kf, who + ".device.kf");
  }
  static bool finite(const Signals& s) noexcept {
    return all_finite(s.xs, s.xsd, s.xm_d, s.xmd_d, s.fh_d, s.fe, s.fe_dd);
  }
  static ErrorSample map(const Params& p, const Signals& s) noexcept {
    return {s.xs - p.kp * s.xm_d, s.xsd - p.kp * s.xmd_d, s.fe,
            slave_impedance_v(p.target, p.master_target, p.kp, p.kf, s),
            p.kp * master_closed_loop_acceleration(p.master_target, p.kf, s)};
  }
  static double force(const Params& p, const Signals& s, double v) noexcept {
    return slave_inverse_dynamics(p.estimate, s.xsd, s.fe, v);
  }
};

struct FirstOrderSwitchingConfig {
  double K = 1.0;                      ///< sliding gain K of (3.40) [m/s^2], >= 0
  Switching kind = Switching::kSign;   ///< sign, saturation (3.49) or sigmoid (3.50)
  double phi = 0.01;                   ///< boundary layer delta of (3.49)/(3.50) [m/s], > 0
};

/// First-order switching term of (3.40): u = -K s(Sigma).
class FirstOrderSwitching {
 public:
  using Config = FirstOrderSwitchingConfig;
  FirstOrderSwitching(const Config& c, double /*dt*/, const std::string& who) : c_(c) {
    if (!(c.K >= 0.0) || !std::isfinite(c.K)) throw std::invalid_argument(who + ".law.K must be >= 0");
    if (c.kind != Switching::kSign && (!(c.phi > 0.0) || !std::isfinite(c.phi)))
      throw std::invalid_argument(who + ".law.phi must be finite and > 0");
  }
  void reset() noexcept {}
  double step(double Sigma) noexcept { return -c_.K * switching(c_.kind, Sigma, c_.phi); }
  const Config& config() const noexcept { return c_; }

 private:
  Config c_;
};

template <class Device, class Law>
struct SlidingConfig {
  typename Device::Params device;  ///< estimates, desired impedance, scales
  SurfaceOptions surface;          ///< dt, ISMC, anti-windup
  typename Law::Config law;        ///< switching law gains
};

/// Inverse dynamics + sliding mode: v = v_eq + u_sw(Sigma), force by (3.2)/(3.13).
template <class Device, class Law>
class SlidingController {
 public:
  using Config = SlidingConfig<Device, Law>;
  using Signals = typename Device::Signals;

  explicit SlidingController(const Config& c)
      : c_(c),
        surface_((Device::validate(c.device, name()), c.device.target), c.surface, name()),
        law_(c.law, c.surface.dt, name()) {}

  void reset() noexcept {
    surface_.reset();
    law_.reset();
    f_ = v_ = veq_ = 0.0;
  }
  /// Non-finite input, or a force that overflows from finite input: kNonFiniteInput, force 0
  /// (the 1-DOF safe command), surface and law state as after the last valid step.
  StepStatus step(const Signals& s) noexcept {
    if (!Device::finite(s)) {
      f_ = 0.0;
      return StepStatus::kNonFiniteInput;
    }
    const SlidingSurface surface0 = surface_;  // committed only if the command is finite
    const Law law0 = law_;
    const ErrorSample m = Device::map(c_.device, s);
    const bool clipped = surface_.update(m.e, m.ed, m.u_ext);
    const double v = m.veq + law_.step(surface_.Sigma());
    const double f = Device::force(c_.device, s, v);
    if (!all_finite(f, v, m.veq)) {
      surface_ = surface0;
      law_ = law0;
      f_ = 0.0;
      return StepStatus::kNonFiniteInput;
    }
    veq_ = m.veq;
    v_ = v;
    f_ = f;
    return clipped ? StepStatus::kSaturated : StepStatus::kOk;
  }
  /// Switches the desired impedance online (e.g. slave profile H <-> L, 4.5): the device target
  /// used by v_eq and the sliding surface change together, bumplessly (SlidingSurface::set_target).
  /// Returns false and keeps the old target for an invalid one. noexcept, allocation-free.
  bool set_target(const ImpedanceTarget& t) noexcept {
    if (!surface_.set_target(t)) return false;
    c_.device.target = t;
    return true;
  }
  double force() const noexcept { return f_; }   ///< actuator force f_m / f_s [N]
  double v() const noexcept { return v_; }       ///< v of (3.40) [m/s^2]
  double v_eq() const noexcept { return veq_; }  ///< nominal equivalent control [m/s^2]
  const SlidingSurface& surface() const noexcept { return surface_; }
  const Law& law() const noexcept { return law_; }
  const Config& config() const noexcept { return c_; }

 private:
  static std::string name() { return std::string(Device::kName) + "SlidingConfig"; }
  Config c_;
  SlidingSurface surface_;
  Law law_;
  double f_ = 0.0, v_ = 0.0, veq_ = 0.0;
};

using MasterSmcConfig = SlidingConfig<MasterDevice, FirstOrderSwitching>;
using SlaveSmcConfig = SlidingConfig<SlaveDevice, FirstOrderSwitching>;
using MasterSmc = SlidingController<MasterDevice, FirstOrderSwitching>;
using SlaveSmc = SlidingController<SlaveDevice, FirstOrderSwitching>;

}  // namespace teletune::control
