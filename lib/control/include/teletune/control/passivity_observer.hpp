#pragma once
// Passivity observers of the 2-port teleoperation network (thesis section 4.4), discrete time
// with sample time T. Port powers use the sign convention of Fig. 4.14: power entering the
// network is f_h v_h at the master port and -f_e v_e at the slave port.
//
// - PassivityObserver: centralised total energy (4.32)
//     E = E^m + E^s,  E^m = int f_h v_h,  E^s = -int f_e v_e;  passive while E >= -E0
//   (E0 >= 0 the initial storage; (4.32) prints ">= E_0" for the same bound).
// - NonConservativePassivityObserver (4.33)-(4.37): removes the kinetic and potential energy the
//   devices store in the network,
//     E_nc = E - (E_c(t) - E_c(t0)),  E_c = 1/2 mbar_m xd_m^2 + 1/2 kbar_m x_m^2
//                                         + 1/2 mbar_s xtd_s^2 + 1/2 kbar_s xt_s^2
//   With ideal impedance devices (3.6), (3.10) this equals the left minus the right side of (4.37):
//   int bbar_m xd_m^2 + int bbar_s xtd_s^2 + int k_f f_e^d xd_m - int k_p f_e xd_m^d (derived by
//   multiplying (3.6) by xd_m and (3.10) by xtd_s). E_nc >= 0 implies E >= 0 (4.36).
//   The slave profile (mbar_s, kbar_s) is settable online (set_slave_profile) for variable
//   impedance; at the slave site the master terms come from the delayed packet (see
//   impedance_scheduler.hpp).
// - EnergyTrend (4.4.1): detection on the trend instead of the absolute (drifting) energy: the
//   drawdown of E below a leaky peak, trend = E - E_ref <= 0, where E_ref follows E upwards at
//   once and decays towards it with time constant tau. Active when trend < -threshold [J]; once
//   the energy stops falling the trend recovers to 0 with time constant tau.
// - TwoSidedPassivityObserver (4.38)-(4.41): each port splits its power into incoming and
//   outgoing energy, E = E_in - E_out (4.39), and checks the outgoing energy against the
//   *delayed* incoming energy of the other port:  W_s = E_in^m(t - d) - E_out^s >= 0 at the slave,
//   W_m = E_in^s(t - d) - E_out^m >= 0 at the master (Ryu et al.). (4.41) prints the inequalities
//   reversed; these are the ones that imply (4.40) since E_in is non-decreasing.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"

namespace teletune::control {

namespace detail {
inline void po_require(bool ok, const std::string& field, const char* what) {
  if (!ok) throw std::invalid_argument(field + " must be " + what);
}
}  // namespace detail

struct EnergyTrendConfig {
  double T = 0.004;         ///< sample time [s]
  double tau = 1.0;         ///< forgetting time constant of the leaky peak [s]
  double threshold = 0.05;  ///< energy threshold Ebar of the trend detection [J]
};

/// Leaky-peak drawdown of an energy signal (4.4.1).
class EnergyTrend {
 public:
  explicit EnergyTrend(const EnergyTrendConfig& c = {}) : cfg_(c) {
    detail::po_require(c.T > 0.0 && std::isfinite(c.T), "EnergyTrendConfig.T", "finite and > 0");
    detail::po_require(c.tau > 0.0 && std::isfinite(c.tau), "EnergyTrendConfig.tau", "finite and > 0");
    detail::po_require(c.threshold >= 0.0 && std::isfinite(c.threshold), "EnergyTrendConfig.threshold",
                       "finite and >= 0");
    a_ = std::exp(-c.T / c.tau);
  }
  const EnergyTrendConfig& config() const noexcept { return cfg_; }
  void reset() noexcept { started_ = false; E_ref_ = trend_ = 0.0; }
  StepStatus step(double E) noexcept {
    if (!all_finite(E)) return StepStatus::kNonFiniteInput;
    if (!started_) { E_ref_ = E; started_ = true; }
    E_ref_ = std::max(E, E + a_ * (E_ref_ - E));  // exact first-order decay towards E, never below
    trend_ = E - E_ref_;
    return StepStatus::kOk;
  }
  double trend() const noexcept { return trend_; }          ///< <= 0 [J]
  double reference() const noexcept { return E_ref_; }      ///< leaky peak [J]
  bool active() const noexcept { return trend_ < -cfg_.threshold; }

 private:
  EnergyTrendConfig cfg_;
  double a_ = 0.0;
  bool started_ = false;
  double E_ref_ = 0.0, trend_ = 0.0;
};

struct PassivityObserverConfig {
  double T = 0.004;          ///< sample time [s]
  double E0 = 0.0;           ///< initial energy storage of the network [J] (>= 0)
  bool trapezoidal = false;  ///< trapezoidal rule instead of Hannaford-Ryu's rectangular sum
  EnergyTrendConfig trend{};
};

/// Centralised observer of the total energy (4.32).
class PassivityObserver {
 public:
  explicit PassivityObserver(const PassivityObserverConfig& c = {}) : cfg_(c), trend_(with_T(c)) {
    detail::po_require(c.T > 0.0 && std::isfinite(c.T), "PassivityObserverConfig.T", "finite and > 0");
    detail::po_require(c.E0 >= 0.0 && std::isfinite(c.E0), "PassivityObserverConfig.E0", "finite and >= 0");
  }
  const PassivityObserverConfig& config() const noexcept { return cfg_; }
  void reset() noexcept {
    Em_ = Es_ = Pm_prev_ = Ps_prev_ = 0.0;
    started_ = false;
    trend_.reset();
  }
  /// f_h, v_h: operator force and master velocity; f_e, v_e: environment force and slave velocity.
  StepStatus step(double f_h, double v_h, double f_e, double v_e) noexcept {
    if (!all_finite(f_h, v_h, f_e, v_e)) return StepStatus::kNonFiniteInput;
    const double Pm = f_h * v_h, Ps = -f_e * v_e;
    if (cfg_.trapezoidal) {
      if (started_) {
        Em_ += 0.5 * cfg_.T * (Pm + Pm_prev_);
        Es_ += 0.5 * cfg_.T * (Ps + Ps_prev_);
      }
    } else {
      Em_ += cfg_.T * Pm;
      Es_ += cfg_.T * Ps;
    }
    Pm_prev_ = Pm;
    Ps_prev_ = Ps;
    started_ = true;
    trend_.step(Em_ + Es_);
    return StepStatus::kOk;
  }
  double energy() const noexcept { return Em_ + Es_; }      ///< E^m + E^s [J]
  double energy_master() const noexcept { return Em_; }     ///< E^m [J]
  double energy_slave() const noexcept { return Es_; }      ///< E^s [J]
  bool violated() const noexcept { return energy() < -cfg_.E0; }  ///< (4.32) does not hold
  double trend() const noexcept { return trend_.trend(); }
  bool trend_active() const noexcept { return trend_.active(); }

 private:
  static EnergyTrendConfig with_T(const PassivityObserverConfig& c) {
    EnergyTrendConfig t = c.trend;
    t.T = c.T;
    return t;
  }
  PassivityObserverConfig cfg_;
  EnergyTrend trend_;
  bool started_ = false;
  double Em_ = 0.0, Es_ = 0.0, Pm_prev_ = 0.0, Ps_prev_ = 0.0;
};

struct NonConservativeObserverConfig {
  double T = 0.004;        ///< sample time [s]
  double mbar_m = 1.0;     ///< master desired mass [kg]
  double kbar_m = 0.0;     ///< master desired stiffness [N/m]
  double mbar_s = 1.0;     ///< slave desired mass [kg]
  double kbar_s = 0.0;     ///< slave desired stiffness [N/m]
  bool trapezoidal = true; ///< trapezoidal port energy (cancels the stored energy to O(T^2))
  EnergyTrendConfig trend{};
};

struct NonConservativeSample {
  double f_h = 0.0;    ///< operator force [N]
  double xd_m = 0.0;   ///< master velocity [m/s]
  double x_m = 0.0;    ///< master position [m]
  double f_e = 0.0;    ///< environment force [N]
  double xd_s = 0.0;   ///< slave velocity [m/s]
  double xt_s = 0.0;   ///< slave tracking error x~_s = x_s - k_p x_m^d [m]
  double xtd_s = 0.0;  ///< its rate [m/s]
};

/// Observer of the non-conservative energy (4.33)-(4.37).
class NonConservativePassivityObserver {
 public:
  explicit NonConservativePassivityObserver(const NonConservativeObserverConfig& c = {})
      : cfg_(c), po_(po_config(c)) {
    detail::po_require(c.mbar_m >= 0.0 && std::isfinite(c.mbar_m), "NonConservativeObserverConfig.mbar_m", "finite and >= 0");
    detail::po_require(c.kbar_m >= 0.0 && std::isfinite(c.kbar_m), "NonConservativeObserverConfig.kbar_m", "finite and >= 0");
    detail::po_require(c.mbar_s >= 0.0 && std::isfinite(c.mbar_s), "NonConservativeObserverConfig.mbar_s", "finite and >= 0");
    detail::po_require(c.kbar_s >= 0.0 && std::isfinite(c.kbar_s), "NonConservativeObserverConfig.kbar_s", "finite and >= 0");
  }
  const NonConservativeObserverConfig& config() const noexcept { return cfg_; }
  void reset() noexcept {
    po_.reset();
    started_ = false;
    Ec0_ = Ec_ = 0.0;
  }
  StepStatus step(const NonConservativeSample& s) noexcept {
    if (!all_finite(s.f_h, s.xd_m, s.x_m, s.f_e, s.xd_s, s.xt_s, s.xtd_s)) return StepStatus::kNonFiniteInput;
    po_.step(s.f_h, s.xd_m, s.f_e, s.xd_s);
    Ec_ = 0.5 * (cfg_.mbar_m * s.xd_m * s.xd_m + cfg_.kbar_m * s.x_m * s.x_m + cfg_.mbar_s * s.xtd_s * s.xtd_s +
                 cfg_.kbar_s * s.xt_s * s.xt_s);
    if (!started_) { Ec0_ = Ec_; started_ = true; }
    trend_step();
    return StepStatus::kOk;
  }
  /// Online change of the slave profile in E_c (variable impedance, 4.5: the slave's desired
  /// mass and stiffness after a retarget). E_c uses it from the next step() on, E_c(t0) is kept:
  /// a change at a nonzero tracking error changes E_c by 1/2 (mbar_s' - mbar_s) xt_s'^2 +
  /// 1/2 (kbar_s' - kbar_s) xt_s^2, which E_nc counts as energy the switch put into (or took out
  /// of) the network, since no port supplied it. False (unchanged) for a negative or non-finite
  /// value. noexcept, allocation-free.
  bool set_slave_profile(double mbar_s, double kbar_s) noexcept {
    if (!(mbar_s >= 0.0) || !std::isfinite(mbar_s) || !(kbar_s >= 0.0) || !std::isfinite(kbar_s)) return false;
    cfg_.mbar_s = mbar_s;
    cfg_.kbar_s = kbar_s;
    return true;
  }
  double energy_nc() const noexcept { return po_.energy() - (Ec_ - Ec0_); }   ///< E_nc^m + E_nc^s [J]
  double energy_total() const noexcept { return po_.energy(); }               ///< E^m + E^s [J]
  double energy_stored() const noexcept { return Ec_ - Ec0_; }                ///< E_c^m + E_c^s [J]
  bool violated() const noexcept { return energy_nc() < 0.0; }                ///< (4.37) does not hold
  double trend() const noexcept { return nc_trend_.trend(); }
  bool trend_active() const noexcept { return nc_trend_.active(); }

 private:
  static PassivityObserverConfig po_config(const NonConservativeObserverConfig& c) {
    PassivityObserverConfig p;
    p.T = c.T;
    p.trapezoidal = c.trapezoidal;
    p.trend = c.trend;
    return p;
  }
  void trend_step() noexcept { nc_trend_.step(energy_nc()); }
  NonConservativeObserverConfig cfg_;
  PassivityObserver po_;
  EnergyTrend nc_trend_{with_T(cfg_)};
  bool started_ = false;
  double Ec0_ = 0.0, Ec_ = 0.0;
  static EnergyTrendConfig with_T(const NonConservativeObserverConfig& c) {
    EnergyTrendConfig t = c.trend;
    t.T = c.T;
    return t;
  }
};

struct TwoSidedObserverConfig {
  double T = 0.004;  ///< sample time [s]
};

/// One side of the distributed observer (4.38)-(4.41); master and slave each run one.
/// Master: step(f_h, v_m, E_in^s delayed); slave: step(-f_e, v_s, E_in^m delayed).
/// incoming() is what this side transmits to the other together with its signals.
class TwoSidedPassivityObserver {
 public:
  explicit TwoSidedPassivityObserver(const TwoSidedObserverConfig& c = {}) : cfg_(c) {
    detail::po_require(c.T > 0.0 && std::isfinite(c.T), "TwoSidedObserverConfig.T", "finite and > 0");
  }
  void reset() noexcept { E_in_ = E_out_ = W_ = 0.0; }
  /// f, v: port force and velocity with f v = power entering the network at this port;
  /// E_in_other_delayed: the other port's incoming energy as received (delayed) [J].
  StepStatus step(double f, double v, double E_in_other_delayed) noexcept {
    if (!all_finite(f, v, E_in_other_delayed)) return StepStatus::kNonFiniteInput;
    const double P = f * v;
    if (P > 0.0) E_in_ += cfg_.T * P;
    else E_out_ -= cfg_.T * P;
    W_ = E_in_other_delayed - E_out_;  // (4.41)
    return StepStatus::kOk;
  }
  double incoming() const noexcept { return E_in_; }   ///< E_in >= 0 [J]
  double outgoing() const noexcept { return E_out_; }  ///< E_out >= 0 [J]
  double port_energy() const noexcept { return E_in_ - E_out_; }  ///< (4.39) [J]
  double observed() const noexcept { return W_; }      ///< E_in^other(t - d) - E_out [J]
  bool violated() const noexcept { return W_ < 0.0; }

 private:
  TwoSidedObserverConfig cfg_;
  double E_in_ = 0.0, E_out_ = 0.0, W_ = 0.0;
};

}  // namespace teletune::control
