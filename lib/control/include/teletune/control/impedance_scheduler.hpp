#pragma once
// Runtime impedance scheduler: the variable slave impedance of thesis 4.5 (Fig. 4.19) as it runs
// on the slave's controller, with only the signals the slave site has at t:
//   its own x_s, x_s', the measured f_e, and the master packet received through the channel,
//   x_m^d = x_m(t - d), x_m'^d, f_h^d (the SlaveSignals of impedance.hpp, the slave controller's
//   own input).
// Every sample it
//   1. runs the passivity observer:
//      - kSlaveReceived: the total energy (4.32) with the master port energy as received,
//          E = E^m(t - d) + E^s(t),  E^m = int f_h^d x_m'^d dt,  E^s = -int f_e x_s' dt
//        (rectangular rule, Hannaford-Ryu), and its leaky-peak trend (4.4.1);
//      - kNonConservative: the non-conservative energy (4.33)-(4.37) of 4.4.2 with the trend of
//        4.4.1 (thesis 4.5: "a centralised passivity observer using the strategies of 4.4.2 and
//        4.4.1"). A centralised observer needs the master's state; the slave has it only through
//        the delayed packet, so the master terms use it too:
//          E_nc = E^m(t - d) + E^s(t) - (E_c(t) - E_c(t0)),
//          E_c = 1/2 mbar_m x_m'^d^2 + 1/2 kbar_m x_m^d^2 + 1/2 mbar_s xt_s'^2 + 1/2 kbar_s xt_s^2,
//          xt_s = x_s - k_p x_m^d
//        (trapezoidal port energy), i.e. the master's share E_nc^m is d seconds old, as in
//        kSlaveReceived; E_c^s uses the slave's current profile (set_slave_profile);
//   2. detects contact: in contact while f_e > contact_force and until f_e has stayed at or below
//      it for contact_release_time (a bounce is not a release);
//   3. adapts: kTwoState runs TwoStateImpedance on (trend, contact), kContinuous runs
//      ContinuousImpedanceAdaptation on max(0, -trend), kFixed keeps `fixed`;
//   4. when the profile changed, retargets the slave controller (set_target(ImpedanceTarget),
//      bumpless for every controller of lib/control) and the non-conservative observer's
//      slave profile, for the next sample.
// Call it before the slave controller's step, with the same signals:
//   scheduler.step(signals, slave);  slave.step(signals);  f_s = slave.force();
// The first step() applies the initial profile (H in two_state/continuous, `fixed` in fixed), so
// the slave controller may be built with any valid target.
//
// Mapping from lib/sim's TeleopScenario / VariableImpedanceSpec (field by field):
//   T                    <- TeleopScenario::T
//   mode                 <- VariableImpedanceSpec::mode        (fixed / two_state / continuous)
//   observer             <- VariableImpedanceSpec::observer    (slave_received / non_conservative)
//   two_state            <- VariableImpedanceSpec::two_state   (its T is replaced by T)
//   continuous           <- VariableImpedanceSpec::continuous  (its T is replaced by T)
//   trend_tau            <- VariableImpedanceSpec::trend_tau
//   contact_force        <- VariableImpedanceSpec::contact_force
//   contact_release_time <- VariableImpedanceSpec::contact_release_time
//   fixed                <- slave.controller.target {mbar, bbar, kbar} as {ms, bs, ks}
//   master_target        <- master.controller.target
//   kp                   <- channel.kp
// The trend threshold (trend_active()) is two_state.E_bar. The simulator (lib/sim) and the offline
// replay (source "slave") run this class itself; with a tuning file the simulator takes the one the
// runtime factory builds. The non_conservative observer's master terms are the packet's (a real
// slave has no undelayed master f_h, x_m, x_m').
//
// Real-time: header-only, Eigen-free, step() and the setters are noexcept and allocation-free.
// A non-finite sample (any of x_s, x_s', f_e, x_m^d, x_m'^d, f_h^d) freezes the scheduler:
// observers, contact timer and adaptation keep their state and the target is not changed
// (kNonFiniteInput); f_e^dd is not used.
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "teletune/control/common.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/variable_impedance.hpp"

namespace teletune::control {

/// How the slave impedance is scheduled (same names and values as lib/sim's).
enum class AdaptationMode : int { kFixed = 0, kTwoState = 1, kContinuous = 2 };
/// What the energy trend is computed on (see the header comment).
enum class AdaptationObserver : int { kSlaveReceived = 0, kNonConservative = 1 };

/// Contact at the slave (4.5, the scheduler's step 2): in contact while the measured f_e exceeds
/// `force` and until f_e has stayed at or below it for `release_time` (a bounce is not a release).
/// The release time is counted in whole samples, R = ceil(release_time / T) (to 1e-9 of a sample,
/// so 0.1 s at T = 0.01 s is 10 samples, not 10 or 11 by rounding): the contact ends at the R-th
/// sample after the last one above the threshold; R = 0 never reports contact. Real-time: noexcept,
/// no allocation; the caller validates the numbers (finite, release_time >= 0, T > 0).
class ContactDetector {
 public:
  ContactDetector() = default;
  ContactDetector(double force, double release_time, double T) noexcept
      : force_(force), release_samples_(samples(release_time, T)) {}
  void reset() noexcept {
    since_ = -1;
    contact_ = false;
  }
  /// One sample of f_e [N]; returns in_contact().
  bool step(double fe) noexcept {
    if (fe > force_) since_ = 0;
    else if (since_ >= 0 && since_ < release_samples_) ++since_;
    contact_ = since_ >= 0 && since_ < release_samples_;
    return contact_;
  }
  bool in_contact() const noexcept { return contact_; }
  long release_samples() const noexcept { return release_samples_; }

 private:
  static long samples(double release_time, double T) noexcept {
    const double r = std::ceil(release_time / T - 1e-9);
    return r > 0.0 && r < 1e15 ? static_cast<long>(r) : (r > 0.0 ? 1000000000000000L : 0L);
  }
  double force_ = 0.5;
  long release_samples_ = 250;
  long since_ = -1;  // samples since the last one above the threshold; -1: none yet
  bool contact_ = false;
};

struct ImpedanceSchedulerConfig {
  double T = 0.004;  ///< sample time [s], > 0 (replaces two_state.T and continuous.T)
  AdaptationMode mode = AdaptationMode::kTwoState;
  AdaptationObserver observer = AdaptationObserver::kSlaveReceived;
  TwoStateImpedanceConfig two_state{};      ///< profiles H, L, E_bar, recover_fraction, dwell (two_state)
  ContinuousAdaptationConfig continuous{};  ///< profiles H, L, E_dead, E_span, tau_to_L, tau_to_H (continuous)
  ImpedanceProfile fixed{};                 ///< the slave profile of mode fixed (also E_c^s's profile there)
  double trend_tau = 1.0;                   ///< leaky-peak time constant of the energy trend [s], > 0
  double contact_force = 0.5;               ///< in contact while measured f_e > this [N]
  double contact_release_time = 1.0;        ///< ... and until f_e stayed below it this long [s], >= 0
  ImpedanceTarget master_target{};          ///< mbar_m, kbar_m of E_c^m [kg, N/m] (bbar unused)
  double kp = 1.0;                          ///< position scale of xt_s = x_s - k_p x_m^d [-]
};

class ImpedanceScheduler {
 public:
  using Config = ImpedanceSchedulerConfig;

  /// Throws std::invalid_argument naming the field for an invalid config (the profiles and
  /// thresholds of the mode in use are validated by TwoStateImpedance / ContinuousImpedanceAdaptation).
  explicit ImpedanceScheduler(const Config& c)
      : cfg_(validated(c)),
        po_(po_config(c)),
        nc_(nc_config(c)),
        two_state_(two_state_config(c)),
        continuous_(continuous_config(c)),
        contact_detector_(c.contact_force, c.contact_release_time, c.T) {
    reset();
  }
  const Config& config() const noexcept { return cfg_; }

  void reset() noexcept {
    po_.reset();
    nc_.reset();
    two_state_.reset();
    continuous_.reset();
    contact_detector_.reset();
    contact_ = changed_ = false;
    first_ = true;
    trend_ = energy_ = indicator_ = time_in_L_ = 0.0;
    profile_ = mode_profile();
    nc_.set_slave_profile(profile_.ms, profile_.ks);
  }

  /// One sample at the slave site (see the header comment). After it, target_changed() says
  /// whether target() must be applied to the slave controller before its step.
  StepStatus step(const SlaveSignals& s) noexcept {
    changed_ = false;
    if (!all_finite(s.xs, s.xsd, s.fe, s.xm_d, s.xmd_d, s.fh_d)) return StepStatus::kNonFiniteInput;
    po_.step(s.fh_d, s.xmd_d, s.fe, s.xsd);  // E^m(t - d) + E^s(t)
    trend_ = po_.trend();
    energy_ = po_.energy();
    if (cfg_.observer == AdaptationObserver::kNonConservative) {
      NonConservativeSample n;
      n.f_h = s.fh_d;  // master terms: the delayed packet (the slave has nothing else)
      n.xd_m = s.xmd_d;
      n.x_m = s.xm_d;
      n.f_e = s.fe;
      n.xd_s = s.xsd;
      n.xt_s = s.xs - cfg_.kp * s.xm_d;
      n.xtd_s = s.xsd - cfg_.kp * s.xmd_d;
      nc_.step(n);
      trend_ = nc_.trend();
      energy_ = nc_.energy_nc();
    }
    contact_ = contact_detector_.step(s.fe);
    switch (cfg_.mode) {
      case AdaptationMode::kTwoState:
        two_state_.step(trend_, contact_);
        indicator_ = two_state_.state() == ImpedanceState::kL ? 1.0 : 0.0;
        time_in_L_ += cfg_.T * indicator_;
        break;
      case AdaptationMode::kContinuous:
        continuous_.step(trend_ < 0.0 ? -trend_ : 0.0);
        indicator_ = continuous_.rho();
        time_in_L_ += cfg_.T * indicator_;
        break;
      case AdaptationMode::kFixed:
        break;
    }
    const ImpedanceProfile& p = mode_profile();
    if (first_ || p.ms != profile_.ms || p.bs != profile_.bs || p.ks != profile_.ks) {
      profile_ = p;
      nc_.set_slave_profile(p.ms, p.ks);  // E_c^s with the new profile from the next sample on
      changed_ = true;
    }
    first_ = false;
    return StepStatus::kOk;
  }

  /// step(s), then slave.set_target(target()) when the profile changed. Slave: any controller with
  /// a noexcept set_target(const ImpedanceTarget&) returning bool or StepStatus (SlidingController,
  /// PredictiveSlidingController, SmpcController, tuning_file::DeviceSmc). Returns step(s)'s status,
  /// or kSaturated if the controller refused the target (it keeps its old one; cannot happen for a
  /// validated config, whose profiles and blends are valid targets).
  template <class Slave>
  StepStatus step(const SlaveSignals& s, Slave& slave) noexcept {
    static_assert(noexcept(slave.set_target(std::declval<const ImpedanceTarget&>())),
                  "ImpedanceScheduler: the slave controller's set_target must be noexcept");
    const StepStatus st = step(s);
    if (!changed_) return st;
    using R = decltype(slave.set_target(std::declval<const ImpedanceTarget&>()));
    bool ok;
    if constexpr (std::is_same_v<R, StepStatus>) ok = !is_fault(slave.set_target(target()));
    else ok = static_cast<bool>(slave.set_target(target()));
    return ok ? st : StepStatus::kSaturated;
  }

  bool target_changed() const noexcept { return changed_; }  ///< the last step changed target()
  ImpedanceTarget target() const noexcept { return {profile_.ms, profile_.bs, profile_.ks}; }
  const ImpedanceProfile& profile() const noexcept { return profile_; }  ///< the slave's profile now
  double trend() const noexcept { return trend_; }    ///< energy trend of the observer in use [J] (<= 0)
  double energy() const noexcept { return energy_; }  ///< E (slave_received) or E_nc [J]
  bool trend_active() const noexcept { return trend_ < -cfg_.two_state.E_bar; }
  bool in_contact() const noexcept { return contact_; }
  /// The slave-site observer of (4.32) on the delayed master packet (E^m(t - d) + E^s(t)); it runs
  /// in every mode (kNonConservative decides on nc_ but still steps this one).
  const PassivityObserver& slave_observer() const noexcept { return po_; }
  /// 0 = H, 1 = L (two_state), rho (continuous), 0 (fixed).
  double profile_indicator() const noexcept { return indicator_; }
  ImpedanceState state() const noexcept { return two_state_.state(); }  ///< two_state's state
  double rho() const noexcept { return continuous_.rho(); }             ///< continuous's blend
  int switches() const noexcept { return cfg_.mode == AdaptationMode::kTwoState ? two_state_.switches() : 0; }
  double time_in_L() const noexcept { return time_in_L_; }  ///< int indicator dt [s]
  const PassivityObserver& observer() const noexcept { return po_; }
  const NonConservativePassivityObserver& nc_observer() const noexcept { return nc_; }

 private:
  const ImpedanceProfile& mode_profile() const noexcept {
    switch (cfg_.mode) {
      case AdaptationMode::kTwoState: return two_state_.profile();
      case AdaptationMode::kContinuous: return continuous_.profile();
      case AdaptationMode::kFixed: break;
    }
    return cfg_.fixed;
  }
  static void require(bool ok, const char* field, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("ImpedanceSchedulerConfig.") + field + " must be " + what);
  }
  static const Config& validated(const Config& c) {
    require(c.T > 0.0 && std::isfinite(c.T), "T", "finite and > 0");
    require(c.mode == AdaptationMode::kFixed || c.mode == AdaptationMode::kTwoState ||
                c.mode == AdaptationMode::kContinuous,
            "mode", "fixed, two_state or continuous");
    require(c.observer == AdaptationObserver::kSlaveReceived || c.observer == AdaptationObserver::kNonConservative,
            "observer", "slave_received or non_conservative");
    require(c.trend_tau > 0.0 && std::isfinite(c.trend_tau), "trend_tau", "finite and > 0");
    require(std::isfinite(c.contact_force), "contact_force", "finite");
    require(c.contact_release_time >= 0.0 && std::isfinite(c.contact_release_time), "contact_release_time",
            "finite and >= 0");
    require(std::isfinite(c.kp), "kp", "finite");
    require(c.master_target.mbar >= 0.0 && std::isfinite(c.master_target.mbar), "master_target.mbar",
            "finite and >= 0");
    require(c.master_target.kbar >= 0.0 && std::isfinite(c.master_target.kbar), "master_target.kbar",
            "finite and >= 0");
    detail::vi_check_profile(c.fixed, "ImpedanceSchedulerConfig.fixed");
    require(c.two_state.E_bar > 0.0 && std::isfinite(c.two_state.E_bar), "two_state.E_bar", "finite and > 0");
    return c;
  }
  static EnergyTrendConfig trend_config(const Config& c) {
    EnergyTrendConfig t;
    t.T = c.T;
    t.tau = c.trend_tau;
    t.threshold = c.two_state.E_bar;
    return t;
  }
  static PassivityObserverConfig po_config(const Config& c) {
    PassivityObserverConfig p;
    p.T = c.T;
    p.trend = trend_config(c);
    return p;
  }
  static NonConservativeObserverConfig nc_config(const Config& c) {
    NonConservativeObserverConfig n;
    n.T = c.T;
    n.mbar_m = c.master_target.mbar;
    n.kbar_m = c.master_target.kbar;
    n.mbar_s = c.fixed.ms;
    n.kbar_s = c.fixed.ks;
    n.trapezoidal = true;  // cancels the stored energy to O(T^2)
    n.trend = trend_config(c);
    return n;
  }
  // The adapter of the mode in use gets the file's config; the other one a default (valid) one.
  static TwoStateImpedanceConfig two_state_config(const Config& c) {
    TwoStateImpedanceConfig t = c.mode == AdaptationMode::kTwoState ? c.two_state : TwoStateImpedanceConfig{};
    t.T = c.T;
    return t;
  }
  static ContinuousAdaptationConfig continuous_config(const Config& c) {
    ContinuousAdaptationConfig a = c.mode == AdaptationMode::kContinuous ? c.continuous : ContinuousAdaptationConfig{};
    a.T = c.T;
    return a;
  }

  Config cfg_;
  PassivityObserver po_;
  NonConservativePassivityObserver nc_;
  TwoStateImpedance two_state_;
  ContinuousImpedanceAdaptation continuous_;
  ContactDetector contact_detector_;
  bool contact_ = false, changed_ = false, first_ = true;
  double trend_ = 0.0, energy_ = 0.0, indicator_ = 0.0, time_in_L_ = 0.0;
  ImpedanceProfile profile_{};
};

}  // namespace teletune::control
