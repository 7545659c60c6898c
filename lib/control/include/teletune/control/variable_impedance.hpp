#pragma once
// Variable slave impedance driven by the passivity observer (thesis section 4.5, Fig. 4.19).
//
// TwoStateImpedance (4.5.2, Fig. 4.21): profile H (high impedance, transparent) until the slave is
// in contact and the energy trend drops below -Ebar; then profile L (low impedance, stable). The
// thesis restores H when the contact is lost; here L -> H needs, in addition, the trend recovered
// above -recover_fraction Ebar and at least `dwell` seconds in L (hysteresis and dwell so the
// machine cannot chatter), and H -> L also waits `dwell` seconds after the last switch.
//
// ContinuousImpedanceAdaptation (4.5.1): the thesis describes the law only in words ("slave
// impedance downscaled proportionally to the degree of activity"). Law defined here:
//   a     = active energy observed [J] (e.g. -trend of the energy, or max(0, -E_nc))
//   rho*  = clamp((a - E_dead) / E_span, 0, 1)            target blend, 0 = H, 1 = L
//   rho  <- rho + (1 - exp(-T / tau)) (rho* - rho),       tau = tau_to_L when rho* > rho
//                                                         (fast), tau_to_H otherwise (slow)
//   p     = (1 - rho) p_H + rho p_L  for p in {ms, bs, ks}
// Defaults: E_dead = 0.01 J, E_span = 0.1 J, tau_to_L = 0.02 s, tau_to_H = 1 s. The slow return
// limits the passive/active oscillation the thesis reports for continuous adaptation.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"

namespace teletune::control {

struct ImpedanceProfile {
  double ms = 1.0;    ///< desired slave mass mbar_s [kg]
  double bs = 20.0;   ///< desired slave damping bbar_s [N s/m]
  double ks = 100.0;  ///< desired slave stiffness kbar_s [N/m]
};

namespace detail {
inline void vi_check_profile(const ImpedanceProfile& p, const std::string& name) {
  if (!(p.ms > 0.0) || !std::isfinite(p.ms)) throw std::invalid_argument(name + ".ms must be finite and > 0");
  if (!(p.bs >= 0.0) || !std::isfinite(p.bs)) throw std::invalid_argument(name + ".bs must be finite and >= 0");
  if (!(p.ks >= 0.0) || !std::isfinite(p.ks)) throw std::invalid_argument(name + ".ks must be finite and >= 0");
}
}  // namespace detail

enum class ImpedanceState : int { kH = 0, kL = 1 };

struct TwoStateImpedanceConfig {
  ImpedanceProfile H{1.0, 60.0, 1000.0};  ///< transparent profile
  ImpedanceProfile L{1.0, 20.0, 100.0};   ///< stable profile
  double E_bar = 0.05;            ///< energy threshold Ebar [J] (> 0)
  double recover_fraction = 0.5;  ///< L -> H needs trend >= -recover_fraction Ebar [-] in [0, 1]
  double dwell = 0.2;             ///< minimum time between switches [s]
  double T = 0.004;               ///< sample time [s]
  bool require_contact = true;    ///< H -> L only in contact (Fig. 4.21)
  bool restore_requires_no_contact = true;  ///< L -> H only out of contact (Fig. 4.21)
};

class TwoStateImpedance {
 public:
  explicit TwoStateImpedance(const TwoStateImpedanceConfig& c = {}) : cfg_(c) {
    detail::vi_check_profile(c.H, "TwoStateImpedanceConfig.H");
    detail::vi_check_profile(c.L, "TwoStateImpedanceConfig.L");
    if (!(c.E_bar > 0.0) || !std::isfinite(c.E_bar)) throw std::invalid_argument("TwoStateImpedanceConfig.E_bar must be finite and > 0");
    if (!(c.recover_fraction >= 0.0 && c.recover_fraction <= 1.0))
      throw std::invalid_argument("TwoStateImpedanceConfig.recover_fraction must be in [0, 1]");
    if (!(c.dwell >= 0.0) || !std::isfinite(c.dwell)) throw std::invalid_argument("TwoStateImpedanceConfig.dwell must be finite and >= 0");
    if (!(c.T > 0.0) || !std::isfinite(c.T)) throw std::invalid_argument("TwoStateImpedanceConfig.T must be finite and > 0");
    reset();
  }
  const TwoStateImpedanceConfig& config() const noexcept { return cfg_; }
  void reset() noexcept {
    state_ = ImpedanceState::kH;
    t_state_ = cfg_.dwell;  // a first switch is allowed at once
    switches_ = 0;
  }
  /// trend: energy trend of the observer [J] (<= 0 when energy is being lost); in_contact: slave
  /// in contact with the environment. Non-finite trend: state kept, kNonFiniteInput.
  StepStatus step(double trend, bool in_contact) noexcept {
    if (!all_finite(trend)) return StepStatus::kNonFiniteInput;
    t_state_ += cfg_.T;
    const bool dwell_ok = t_state_ >= cfg_.dwell;
    if (state_ == ImpedanceState::kH) {
      if (dwell_ok && trend < -cfg_.E_bar && (in_contact || !cfg_.require_contact)) switch_to(ImpedanceState::kL);
    } else {
      if (dwell_ok && trend >= -cfg_.recover_fraction * cfg_.E_bar &&
          (!in_contact || !cfg_.restore_requires_no_contact))
        switch_to(ImpedanceState::kH);
    }
    return StepStatus::kOk;
  }
  ImpedanceState state() const noexcept { return state_; }
  const ImpedanceProfile& profile() const noexcept { return state_ == ImpedanceState::kH ? cfg_.H : cfg_.L; }
  int switches() const noexcept { return switches_; }
  double time_in_state() const noexcept { return t_state_; }

 private:
  void switch_to(ImpedanceState s) noexcept {
    state_ = s;
    t_state_ = 0.0;
    ++switches_;
  }
  TwoStateImpedanceConfig cfg_;
  ImpedanceState state_ = ImpedanceState::kH;
  double t_state_ = 0.0;
  int switches_ = 0;
};

struct ContinuousAdaptationConfig {
  ImpedanceProfile H{1.0, 60.0, 1000.0};  ///< transparent profile (rho = 0)
  ImpedanceProfile L{1.0, 20.0, 100.0};   ///< stable profile (rho = 1)
  double E_dead = 0.01;   ///< active energy ignored [J] (>= 0)
  double E_span = 0.1;    ///< active energy above E_dead that selects L fully [J] (> 0)
  double tau_to_L = 0.02; ///< time constant towards L [s] (> 0)
  double tau_to_H = 1.0;  ///< time constant back to H [s] (> 0)
  double T = 0.004;       ///< sample time [s]
};

class ContinuousImpedanceAdaptation {
 public:
  explicit ContinuousImpedanceAdaptation(const ContinuousAdaptationConfig& c = {}) : cfg_(c) {
    detail::vi_check_profile(c.H, "ContinuousAdaptationConfig.H");
    detail::vi_check_profile(c.L, "ContinuousAdaptationConfig.L");
    auto pos = [](double x) { return x > 0.0 && std::isfinite(x); };
    if (!(c.E_dead >= 0.0) || !std::isfinite(c.E_dead)) throw std::invalid_argument("ContinuousAdaptationConfig.E_dead must be finite and >= 0");
    if (!pos(c.E_span)) throw std::invalid_argument("ContinuousAdaptationConfig.E_span must be finite and > 0");
    if (!pos(c.tau_to_L)) throw std::invalid_argument("ContinuousAdaptationConfig.tau_to_L must be finite and > 0");
    if (!pos(c.tau_to_H)) throw std::invalid_argument("ContinuousAdaptationConfig.tau_to_H must be finite and > 0");
    if (!pos(c.T)) throw std::invalid_argument("ContinuousAdaptationConfig.T must be finite and > 0");
    k_L_ = 1.0 - std::exp(-c.T / c.tau_to_L);
    k_H_ = 1.0 - std::exp(-c.T / c.tau_to_H);
    reset();
  }
  const ContinuousAdaptationConfig& config() const noexcept { return cfg_; }
  void reset() noexcept {
    rho_ = 0.0;
    p_ = cfg_.H;
  }
  /// active_energy >= 0 [J]; returns kSaturated while rho* is clipped at 1.
  StepStatus step(double active_energy) noexcept {
    if (!all_finite(active_energy)) return StepStatus::kNonFiniteInput;
    const double r = (active_energy - cfg_.E_dead) / cfg_.E_span;
    const double target = std::clamp(r, 0.0, 1.0);
    rho_ += (target > rho_ ? k_L_ : k_H_) * (target - rho_);
    p_.ms = (1.0 - rho_) * cfg_.H.ms + rho_ * cfg_.L.ms;
    p_.bs = (1.0 - rho_) * cfg_.H.bs + rho_ * cfg_.L.bs;
    p_.ks = (1.0 - rho_) * cfg_.H.ks + rho_ * cfg_.L.ks;
    return r > 1.0 ? StepStatus::kSaturated : StepStatus::kOk;
  }
  double rho() const noexcept { return rho_; }  ///< 0 = H, 1 = L
  const ImpedanceProfile& profile() const noexcept { return p_; }

 private:
  ContinuousAdaptationConfig cfg_;
  double k_L_ = 0.0, k_H_ = 0.0, rho_ = 0.0;
  ImpedanceProfile p_{};
};

}  // namespace teletune::control
