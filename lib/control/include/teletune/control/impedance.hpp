#pragma once
// Inverse dynamics + impedance control of the 1-DOF master and slave devices (thesis 3.1-3.2).
// Plants (2.4)/(3.5), (3.9):  m_m xm'' + b_m xm' = f_m + f_h,   m_s xs'' + b_s xs' = f_s - f_e.
// The controllers only know estimates (m_hat, b_hat); the real m, b live in the plant.
// Header-only, noexcept, allocation-free.
#include <cmath>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"

namespace teletune::control {

/// Estimated plant parameters known by the controller ("hat" terms).
struct PlantEstimate {
  double m_hat = 1.0;  ///< estimated mass [kg], > 0
  double b_hat = 0.0;  ///< estimated damping [N s/m], >= 0
};

/// Desired impedance ("bar" terms) of (3.6) / (3.10).
struct ImpedanceTarget {
  double mbar = 1.0;  ///< desired mass [kg], > 0
  double bbar = 4.0;  ///< desired damping [N s/m], >= 0
  double kbar = 4.0;  ///< desired stiffness [N/m], >= 0
};

/// Master measurements at one sample.
struct MasterSignals {
  double x = 0.0;     ///< x_m [m]
  double xd = 0.0;    ///< x_m' [m/s]
  double fh = 0.0;    ///< operator force f_h [N]
  double fe_d = 0.0;  ///< delayed environment force from the slave f_e^d [N]
};

/// Slave measurements and received master signals at one sample.
struct SlaveSignals {
  double xs = 0.0;     ///< x_s [m]
  double xsd = 0.0;    ///< x_s' [m/s]
  double xm_d = 0.0;   ///< delayed master position x_m^d [m]
  double xmd_d = 0.0;  ///< delayed master speed x_m'^d [m/s]
  double fh_d = 0.0;   ///< delayed operator force f_h^d [N]
  double fe = 0.0;     ///< environment force f_e [N]
  double fe_dd = 0.0;  ///< round-trip delayed environment force f_e^dd [N]
};

namespace detail {
inline void check_estimate(const PlantEstimate& e, const std::string& who) {
  if (!(e.m_hat > 0.0) || !std::isfinite(e.m_hat))
    throw std::invalid_argument(who + ".m_hat must be finite and > 0");
  if (!(e.b_hat >= 0.0) || !std::isfinite(e.b_hat))
    throw std::invalid_argument(who + ".b_hat must be finite and >= 0");
}
inline void check_target(const ImpedanceTarget& t, const std::string& who) {
  if (!(t.mbar > 0.0) || !std::isfinite(t.mbar))
    throw std::invalid_argument(who + ".mbar must be finite and > 0");
  if (!(t.bbar >= 0.0) || !std::isfinite(t.bbar))
    throw std::invalid_argument(who + ".bbar must be finite and >= 0");
  if (!(t.kbar >= 0.0) || !std::isfinite(t.kbar))
    throw std::invalid_argument(who + ".kbar must be finite and >= 0");
}
inline void check_finite(double v, const std::string& name) {
  if (!std::isfinite(v)) throw std::invalid_argument(name + " must be finite");
}
}  // namespace detail

/// Master impedance law, v of (3.7) = nominal equivalent control (3.33):
/// v = (f_h - k_f f_e^d - bbar_m x' - kbar_m x) / mbar_m.
inline double master_impedance_v(const ImpedanceTarget& t, double kf,
                                 const MasterSignals& s) noexcept {
  return (s.fh - kf * s.fe_d - t.bbar * s.xd - t.kbar * s.x) / t.mbar;
}

/// Master inverse dynamics (3.2) in 1-DOF: f_m = b_hat x' - f_h + m_hat v.
inline double master_inverse_dynamics(const PlantEstimate& e, double xd, double fh,
                                      double v) noexcept {
  return e.b_hat * xd - fh + e.m_hat * v;
}

/// Delayed closed-loop master acceleration (3.12):
/// xm''^d = (f_h^d - bbar_m xm'^d - kbar_m xm^d - k_f f_e^dd) / mbar_m.
inline double master_closed_loop_acceleration(const ImpedanceTarget& tm, double kf,
                                              const SlaveSignals& s) noexcept {
  return (s.fh_d - tm.bbar * s.xmd_d - tm.kbar * s.xm_d - kf * s.fe_dd) / tm.mbar;
}

/// Slave impedance law, v of (3.13) first line = nominal equivalent control (3.39):
/// v = k_p xm''^d - (f_e + bbar_s e' + kbar_s e) / mbar_s,  e = x_s - k_p xm^d,
/// with xm''^d from (3.12).
inline double slave_impedance_v(const ImpedanceTarget& ts, const ImpedanceTarget& tm, double kp,
                                double kf, const SlaveSignals& s) noexcept {
  const double e = s.xs - kp * s.xm_d, ed = s.xsd - kp * s.xmd_d;
  return kp * master_closed_loop_acceleration(tm, kf, s) -
         (s.fe + ts.bbar * ed + ts.kbar * e) / ts.mbar;
}

/// Slave inverse dynamics: f_s = b_hat_s x_s' + f_e + m_hat_s v.
inline double slave_inverse_dynamics(const PlantEstimate& e, double xsd, double fe,
                                     double v) noexcept {
  return e.b_hat * xsd + fe + e.m_hat * v;
}

struct MasterImpedanceConfig {
  PlantEstimate estimate;  ///< m_hat_m, b_hat_m
  ImpedanceTarget target;  ///< mbar_m, bbar_m, kbar_m
  double kf = 1.0;         ///< force scale k_f [-]
};

/// (3.7): f_m = b_hat_m x' - f_h + m_hat_m / mbar_m (f_h - k_f f_e^d - bbar_m x' - kbar_m x).
class MasterImpedanceController {
 public:
  using Config = MasterImpedanceConfig;
  explicit MasterImpedanceController(const MasterImpedanceConfig& c) : c_(c) {
    detail::check_estimate(c.estimate, "MasterImpedanceConfig.estimate");
    detail::check_target(c.target, "MasterImpedanceConfig.target");
    detail::check_finite(c.kf, "MasterImpedanceConfig.kf");
  }
  void reset() noexcept { f_ = 0.0; }
  StepStatus step(const MasterSignals& s) noexcept {
    if (!all_finite(s.x, s.xd, s.fh, s.fe_d)) {
      f_ = 0.0;
      return StepStatus::kNonFiniteInput;
    }
    f_ = master_inverse_dynamics(c_.estimate, s.xd, s.fh, master_impedance_v(c_.target, c_.kf, s));
    return StepStatus::kOk;
  }
  double force() const noexcept { return f_; }  ///< f_m [N]
  const MasterImpedanceConfig& config() const noexcept { return c_; }

 private:
  MasterImpedanceConfig c_;
  double f_ = 0.0;
};

struct SlaveImpedanceConfig {
  PlantEstimate estimate;         ///< m_hat_s, b_hat_s
  ImpedanceTarget target;         ///< mbar_s, bbar_s, kbar_s
  ImpedanceTarget master_target;  ///< mbar_m, bbar_m, kbar_m (used by (3.12))
  double kp = 1.0;                ///< position scale k_p [-]
  double kf = 1.0;                ///< force scale k_f [-]
};

/// (3.13): slave inverse dynamics + impedance with the master acceleration replaced by (3.12).
class SlaveImpedanceController {
 public:
  using Config = SlaveImpedanceConfig;
  explicit SlaveImpedanceController(const SlaveImpedanceConfig& c) : c_(c) {
    detail::check_estimate(c.estimate, "SlaveImpedanceConfig.estimate");
    detail::check_target(c.target, "SlaveImpedanceConfig.target");
    detail::check_target(c.master_target, "SlaveImpedanceConfig.master_target");
    detail::check_finite(c.kp, "SlaveImpedanceConfig.kp");
    detail::check_finite(c.kf, "SlaveImpedanceConfig.kf");
  }
  void reset() noexcept { f_ = 0.0; }
  StepStatus step(const SlaveSignals& s) noexcept {
    if (!all_finite(s.xs, s.xsd, s.xm_d, s.xmd_d, s.fh_d, s.fe, s.fe_dd)) {
      f_ = 0.0;
      return StepStatus::kNonFiniteInput;
    }
    f_ = slave_inverse_dynamics(c_.estimate, s.xsd, s.fe,
                                slave_impedance_v(c_.target, c_.master_target, c_.kp, c_.kf, s));
    return StepStatus::kOk;
  }
  double force() const noexcept { return f_; }  ///< f_s [N]
  const SlaveImpedanceConfig& config() const noexcept { return c_; }

 private:
  SlaveImpedanceConfig c_;
  double f_ = 0.0;
};

}  // namespace teletune::control
