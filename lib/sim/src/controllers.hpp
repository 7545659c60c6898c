#pragma once
// Adapters giving the runtime controllers of teletune::control one interface for the loop.
// Private to lib/sim.
#include <memory>
#include <optional>

#include "teletune/control/impedance.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/smpc.hpp"
#include "teletune/control/levant.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/control_io/factory.hpp"
#include "teletune/sim/teleop.hpp"

namespace teletune::sim::detail {

/// One device's controller: step() sets f (force command), v (commanded acceleration) and sigma.
template <class Device>
class DeviceController {
 public:
  using Params = typename Device::Params;
  using Signals = typename Device::Signals;
  virtual ~DeviceController() = default;
  virtual void step(const Signals& s) noexcept = 0;
  /// The velocity this device's controller measures from the plant's x and x' at a sample: x'
  /// itself, or the estimate of a velocity differentiator stepped on x (the runtime factory's
  /// Levant differentiator of the tuning file). Called once per sample, before step().
  virtual double measure_velocity(double x, double xd) noexcept {
    (void)x;
    return xd;
  }
  /// New desired impedance (variable slave impedance, from the runtime ImpedanceScheduler): the
  /// controller's own bumpless set_target, its state kept (the stateless impedance controller is
  /// rebuilt). Throws std::invalid_argument for an invalid target.
  virtual void retarget(const control::ImpedanceTarget& t) = 0;
  double f = 0.0, v = 0.0, sigma = 0.0;
};

template <class Device>
using ControllerPtr = std::unique_ptr<DeviceController<Device>>;

/// Builds the controller of `spec` for a device whose parameters (estimate, target, scalings)
/// are in `params`. T is the sample time.
template <class Device>
ControllerPtr<Device> make_controller(const ControllerSpec& spec, const typename Device::Params& params,
                                      double T);

/// The controller the runtime factory built from a tuning file (tuning_file::build_controllers):
/// its DeviceSmc, stepped as is, retargeted with DeviceSmc::set_target, and its Levant velocity
/// differentiator when the file configures one (measure_velocity then returns its estimate).
template <class Device>
ControllerPtr<Device> make_runtime_controller(tuning_file::DeviceSmc<Device> smc,
                                              std::optional<control::LevantDifferentiator> velocity);

}  // namespace teletune::sim::detail
