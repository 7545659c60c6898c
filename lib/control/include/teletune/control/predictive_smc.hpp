#pragma once
// Predictive sliding mode control against an actuator delay of D samples (thesis 5.6).
// The switching law acts on the D-step prediction Sigma_hat(k+D|k) (5.43) instead of Sigma(k).
//
// Derivation for any D >= 0 (the printed (5.47)-(5.51) lose the factor T on the input term and
// have inconsistent indices/powers of T). Nominal error model after inverse dynamics, with the
// command delayed by D samples, discretised by forward Euler as in (5.45):
//   e(j+1)    = e(j) + T e'(j)
//   e'(j+1)   = e'(j) + T [v(j-D) - a_ref]
//   iota(j+1) = iota(j) + T [kbar e(j) + u_ext] / mbar
// Propagating from j = k to k+D uses only the past commands v(k-D) .. v(k-1) (kept in a
// fixed-capacity ring buffer): no future command is needed for any D. Unknown terms are held at
// their current value (eta = 0, zeta = 1, u_ext and a_ref constant, i.e. the reference keeps its
// current acceleration). For D = 2 this gives e'(k+2) = e'(k) + T [v(k-2) + v(k-1) - 2 a_ref]
// (cf. (5.49) with its missing factor T), e(k+2) = e(k) + 2T e'(k) + T^2 [v(k-2) - a_ref].
// Then Sigma_hat = e'(k+D) + (bbar/mbar) e(k+D) + iota(k+D) - sigma(t_0). D = 0 is plain SMC.
#include <array>
#include <stdexcept>
#include <string>

#include "teletune/control/smc.hpp"

namespace teletune::control {

template <class Device, class Law>
struct PredictiveSlidingConfig {
  SlidingConfig<Device, Law> base;  ///< device, surface and law as for SlidingController
  int delay_steps = 0;              ///< D = actuator delay / sample time, 0..Capacity
};

template <class Device, class Law, int Capacity>
class PredictiveSlidingController {
  static_assert(Capacity >= 1, "Capacity must be >= 1");

 public:
  using Config = PredictiveSlidingConfig<Device, Law>;
  using Signals = typename Device::Signals;

  explicit PredictiveSlidingController(const Config& c)
      : c_(validated(c)),
        surface_(c.base.device.target, c.base.surface, name()),
        law_(c.base.law, c.base.surface.dt, name()) {}

  void reset() noexcept {
    surface_.reset();
    law_.reset();
    buf_.fill(0.0);
    pos_ = 0;
    f_ = v_ = veq_ = sigma_hat_ = 0.0;
  }

  StepStatus step(const Signals& s) noexcept {
    if (!Device::finite(s)) {
      f_ = 0.0;
      return StepStatus::kNonFiniteInput;
    }
    const ErrorSample m = Device::map(c_.base.device, s);
    const bool clipped = surface_.update(m.e, m.ed, m.u_ext);
    const ImpedanceTarget& t = c_.base.device.target;
    const double T = c_.base.surface.dt, lim = c_.base.surface.integral_limit;
    const int D = c_.delay_steps;
    double e = m.e, ed = m.ed, io = surface_.integral();
    for (int j = 0; j < D; ++j) {  // oldest command first: v(k-D+j)
      const double vp = buf_[static_cast<std::size_t>((pos_ + j) % D)];
      const double e_next = e + T * ed;
      ed += T * (vp - m.a_ref);
      io += T * (t.kbar * e + m.u_ext) / t.mbar;
      io = io > lim ? lim : (io < -lim ? -lim : io);
      e = e_next;
    }
    sigma_hat_ = ed + t.bbar / t.mbar * e + io - surface_.offset();
    veq_ = m.veq;
    v_ = veq_ + law_.step(sigma_hat_);
    if (D > 0) {
      buf_[static_cast<std::size_t>(pos_)] = v_;
      pos_ = (pos_ + 1) % D;
    }
    f_ = Device::force(c_.base.device, s, v_);
    return clipped ? StepStatus::kSaturated : StepStatus::kOk;
  }

  double force() const noexcept { return f_; }
  double v() const noexcept { return v_; }
  double v_eq() const noexcept { return veq_; }
  double sigma_hat() const noexcept { return sigma_hat_; }  ///< Sigma_hat(k+D|k)
  const SlidingSurface& surface() const noexcept { return surface_; }
  const Config& config() const noexcept { return c_; }

 private:
  static std::string name() { return std::string(Device::kName) + "PredictiveSlidingConfig"; }
  static const Config& validated(const Config& c) {
    Device::validate(c.base.device, name() + ".base");
    if (c.delay_steps < 0 || c.delay_steps > Capacity)
      throw std::invalid_argument(name() + ".delay_steps must be in 0..Capacity");
    return c;
  }
  Config c_;
  SlidingSurface surface_;
  Law law_;
  std::array<double, static_cast<std::size_t>(Capacity)> buf_{};
  int pos_ = 0;
  double f_ = 0.0, v_ = 0.0, veq_ = 0.0, sigma_hat_ = 0.0;
};

template <int Capacity = 8>
using PredictiveMasterSmc = PredictiveSlidingController<MasterDevice, FirstOrderSwitching, Capacity>;
template <int Capacity = 8>
using PredictiveSlaveSmc = PredictiveSlidingController<SlaveDevice, FirstOrderSwitching, Capacity>;
using PredictiveMasterSmcConfig = PredictiveSlidingConfig<MasterDevice, FirstOrderSwitching>;
using PredictiveSlaveSmcConfig = PredictiveSlidingConfig<SlaveDevice, FirstOrderSwitching>;

}  // namespace teletune::control
