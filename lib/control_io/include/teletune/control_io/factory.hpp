#pragma once
// Runtime controllers built from a tuning file: load the file, construct, call step().
//
//   tuning_file::Tuning t = tuning_file::load_tuning("tuning.json");
//   tuning_file::Controllers c = tuning_file::build_controllers(t, "tuning.json");
//   loop: c.master->step(master_signals); f_m = c.master->force(); ...
//
// Ownership: every controller is held by value. A device's sliding controller is a
// std::variant over the six concrete controllers of lib/control (first-order SMC, super-twisting,
// suboptimal, each plain or predictive) rather than a unique_ptr to an interface: no heap object,
// no virtual call, the controller lives inside the struct, and typed access to law-specific state
// stays possible with std::get_if on controller(). Optional parts (a device without an "smc"
// entry, the velocity differentiators) are std::optional. Construction validates and may
// allocate; step() and the online setters (set_target) of every member are noexcept and
// allocation-free (tested by interposing malloc/free).
//
// What comes from where:
//   master SMC    target {mm, bm, km} of "master", kf, estimate/law/gains of smc.master
//   slave SMC     target of profile L or H (FactoryOptions::slave_profile), master target, kp, kf,
//                 estimate/law/gains of smc.slave; predictive when smc.<device>.predictive is set
//   surfaces      dt = sample_time, ISMC and integral_limit per device
//   passivity     PassivityObserver (4.32) and NonConservativePassivityObserver (4.33)-(4.37)
//                 (mbar/kbar of the master and of the chosen slave profile), T = sample_time,
//                 trend threshold = switching.energy_threshold, trend tau from FactoryOptions
//   two_state     TwoStateImpedance (Fig. 4.21) from profiles L, H and "switching"
//   adaptation    ContinuousImpedanceAdaptation from profiles L, H and "adaptation"
//   scheduler     control::ImpedanceScheduler (variable impedance at run time, 4.5): the slave-site
//                 passivity observer, contact detection and the two-state ("switching") or
//                 continuous ("adaptation") law on profiles L, H; mode, observer and contact
//                 thresholds from FactoryOptions, T = sample_time, master impedance and kp from
//                 the file; in mode fixed it holds the slave_profile chosen
//   friction      one feed-forward per joint of "friction" (full (B.4)+(B.7), with its velocity lag
//                 when the file has one, and simplified (6.13))
// Variable impedance in the loop, at the slave (the scheduler retargets the running slave SMC
// bumplessly through DeviceSmc::set_target, which keeps its state):
//   c.scheduler->step(slave_signals, *c.slave);  c.slave->step(slave_signals);  f_s = c.slave->force();
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/control/impedance_scheduler.hpp"
#include "teletune/control/levant.hpp"
#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/control/variable_impedance.hpp"
#include "teletune/control_io/smc_section.hpp"
#include "teletune/control_io/tuning.hpp"

namespace teletune::tuning_file {

enum class SlaveProfileChoice : int { kL = 0, kH = 1 };

struct FactoryOptions {
  SlaveProfileChoice slave_profile = SlaveProfileChoice::kL;  ///< target of the slave SMC at construction
  double energy_trend_tau = 1.0;  ///< forgetting time constant of the observers' trend [s], > 0
  /// The scheduler's law: two_state ("switching"), continuous ("adaptation") or fixed (slave_profile).
  control::AdaptationMode scheduler_mode = control::AdaptationMode::kTwoState;
  control::AdaptationObserver scheduler_observer = control::AdaptationObserver::kSlaveReceived;
  double contact_force = 0.5;         ///< the scheduler's contact threshold on f_e [N]
  double contact_release_time = 1.0;  ///< f_e below it this long releases the contact [s], >= 0
};

/// One device's configured sliding controller (law and predictive choice from the file).
template <class Device>
class DeviceSmc {
 public:
  using Signals = typename Device::Signals;
  template <class Law>
  using Plain = control::SlidingController<Device, Law>;
  template <class Law>
  using Predictive = control::PredictiveSlidingController<Device, Law, kMaxPredictiveDelay>;
  using Variant = std::variant<Plain<control::FirstOrderSwitching>, Plain<control::SuperTwisting>,
                               Plain<control::Suboptimal>, Predictive<control::FirstOrderSwitching>,
                               Predictive<control::SuperTwisting>, Predictive<control::Suboptimal>>;

  /// Throws std::invalid_argument (from lib/control) if the parameters are out of range.
  DeviceSmc(const SmcDevice& cfg, const typename Device::Params& device, double dt);

  control::StepStatus step(const Signals& s) noexcept {
    return std::visit([&s](auto& c) noexcept { return c.step(s); }, c_);
  }
  void reset() noexcept {
    std::visit([](auto& c) noexcept { c.reset(); }, c_);
  }
  /// Online change of the desired impedance (e.g. slave profile L <-> H, 4.5) of whichever of the
  /// six controllers is held, bumpless and keeping its state (surface integral, law state, the
  /// predictive controller's buffer of past commands). False (unchanged) for an invalid target.
  bool set_target(const control::ImpedanceTarget& t) noexcept {
    return std::visit([&t](auto& c) noexcept { return c.set_target(t); }, c_);
  }
  const control::ImpedanceTarget& target() const noexcept {
    return std::visit(
        [](const auto& c) noexcept -> const control::ImpedanceTarget& { return c.surface().target(); }, c_);
  }
  double force() const noexcept {  ///< f_m or f_s [N]
    return std::visit([](const auto& c) noexcept { return c.force(); }, c_);
  }
  double v() const noexcept {
    return std::visit([](const auto& c) noexcept { return c.v(); }, c_);
  }
  double v_eq() const noexcept {
    return std::visit([](const auto& c) noexcept { return c.v_eq(); }, c_);
  }
  /// Sigma = sigma - sigma(t_0) (ISMC) or sigma, measured at this sample.
  double Sigma() const noexcept {
    return std::visit([](const auto& c) noexcept { return c.surface().Sigma(); }, c_);
  }
  /// The variable the switching law acted on: Sigma, or Sigma_hat(k+D|k) when predictive.
  double law_input() const noexcept {
    return std::visit(
        [](const auto& c) noexcept {
          if constexpr (requires { c.sigma_hat(); }) return c.sigma_hat();
          else return c.surface().Sigma();
        },
        c_);
  }
  SmcLaw law() const noexcept { return law_; }
  bool predictive() const noexcept { return c_.index() >= 3; }
  const Variant& controller() const noexcept { return c_; }
  Variant& controller() noexcept { return c_; }

 private:
  static Variant make(const SmcDevice& cfg, const typename Device::Params& device, double dt);
  SmcLaw law_;
  Variant c_;
};

using MasterSmcController = DeviceSmc<control::MasterDevice>;
using SlaveSmcController = DeviceSmc<control::SlaveDevice>;

/// Friction feed-forward of one joint (section "friction").
struct FrictionFeedForward {
  int joint = 1;
  control::FrictionModel model;       ///< (B.4) with smoothing (B.7)
  control::FrictionModel simplified;  ///< (6.13)
  /// The model the file selected for run time ("runtime_model"): `model` driven by the velocity
  /// through its lag ("velocity_lag", frictional memory), `model` itself (static_b4) or `simplified`
  /// (simplified_613); stepped at the file's sample_time. This is what identification validated
  /// (ident::memory_friction runs the same class).
  control::FrictionCompensator runtime;
  /// The selected runtime model, one step [N m] (non-finite q or qd: 0, the lag's state kept).
  double step(double q, double qd) noexcept { return runtime.step(q, qd); }
  /// The static curve (B.4)/(B.7) at qd, without the lag.
  double torque(double q, double qd) const noexcept { return control::friction_torque(model, q, qd); }
  double torque_simplified(double qd) const noexcept {
    return control::friction_torque_simplified(simplified, qd);
  }
};

/// Everything a tuning file configures, ready to step.
struct Controllers {
  SmcSection smc;                                  ///< the parsed "smc" section
  SlaveProfileChoice slave_profile = SlaveProfileChoice::kL;
  std::optional<MasterSmcController> master;       ///< if smc.master
  std::optional<SlaveSmcController> slave;         ///< if smc.slave
  std::optional<control::LevantDifferentiator> master_velocity;  ///< if smc.master.differentiator
  std::optional<control::LevantDifferentiator> slave_velocity;   ///< if smc.slave.differentiator
  control::PassivityObserver passivity;            ///< total energy (4.32)
  control::NonConservativePassivityObserver passivity_nc;  ///< (4.33)-(4.37)
  control::TwoStateImpedance two_state;            ///< Fig. 4.21
  control::ContinuousImpedanceAdaptation adaptation;  ///< 4.5.1
  std::optional<control::ImpedanceScheduler> scheduler;  ///< always built by build_controllers
  std::vector<FrictionFeedForward> friction;       ///< one per joint of "friction"
};

/// Builds every configured controller. `file` names the tuning file in errors: InputError (exit
/// 3) for a bad "smc" section or a parameter lib/control rejects.
Controllers build_controllers(const Tuning& t, const std::string& file, const FactoryOptions& opt = {});
/// load_tuning(path) then build_controllers.
Controllers load_controllers(const std::string& path, const FactoryOptions& opt = {});

/// The device parameters the factory gives the master / slave sliding controller.
control::MasterImpedanceConfig master_device_params(const Tuning& t, const SmcDevice& d);
control::SlaveImpedanceConfig slave_device_params(const Tuning& t, const SmcDevice& d, SlaveProfileChoice p);

extern template class DeviceSmc<control::MasterDevice>;
extern template class DeviceSmc<control::SlaveDevice>;

}  // namespace teletune::tuning_file
