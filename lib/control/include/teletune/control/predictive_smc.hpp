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
// The buffer mirrors the actuator's delay line at every sample, faults included (see step()),
// and set_target() changes the impedance online without touching it.
#include <array>
#include <cmath>
#include <limits>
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
    pred_e_.fill(0.0);
    pos_ = 0;
    f_ = v_ = veq_ = sigma_hat_ = 0.0;
    pred_offset_ = pred_e_end_ = pred_ed_end_ = last_u_ext_ = 0.0;
    has_pred_ = false;
    last_valid_ = Signals{};
  }

  /// One sample. The buffer of past commands is the controller's copy of the actuator delay line:
  /// it advances by one entry at every call, valid or not. On a non-finite input (or a command
  /// that overflows from finite input) the force is 0 (the 1-DOF safe command), kNonFiniteInput
  /// is returned, surface and law keep their state, and the entry pushed is the acceleration
  /// equivalent of that zero force at the last valid sample, v_safe = -f(v = 0)/m_hat (0 before
  /// any valid sample): finite, and what the delayed actuator will really apply. After D valid
  /// samples the buffer again holds only commands of the control law.
  StepStatus step(const Signals& s) noexcept {
    if (!Device::finite(s)) return fault();
    const SlidingSurface surface0 = surface_;  // committed only if the command is finite
    const Law law0 = law_;
    const ErrorSample m = Device::map(c_.base.device, s);
    const bool clipped = surface_.update(m.e, m.ed, m.u_ext);
    const ImpedanceTarget& t = c_.base.device.target;
    const double T = c_.base.surface.dt;
    const int D = c_.delay_steps;
    std::array<double, static_cast<std::size_t>(Capacity)> pe;  // e(k+j|k), j = 0..D-1
    double e = m.e, ed = m.ed;
    for (int j = 0; j < D; ++j) {  // oldest command first: v(k-D+j)
      const double vp = buf_[static_cast<std::size_t>((pos_ + j) % D)];
      pe[static_cast<std::size_t>(j)] = e;
      const double e_next = e + T * ed;
      ed += T * (vp - m.a_ref);
      e = e_next;
    }
    const double io = predicted_integral(surface_.integral(), pe, m.u_ext, t);
    const double sh = ed + t.bbar / t.mbar * e + io - surface_.offset() - pred_offset_;
    const double v = m.veq + law_.step(sh);
    const double f = Device::force(c_.base.device, s, v);
    if (!all_finite(sh, v, f, m.veq)) {
      surface_ = surface0;
      law_ = law0;
      return fault();
    }
    pred_e_ = pe;
    pred_e_end_ = e;
    pred_ed_end_ = ed;
    last_u_ext_ = m.u_ext;
    has_pred_ = true;
    last_valid_ = s;
    sigma_hat_ = sh;
    veq_ = m.veq;
    v_ = v;
    f_ = f;
    push(v);
    return clipped ? StepStatus::kSaturated : StepStatus::kOk;
  }

  /// Online change of the desired impedance (variable impedance, 4.5), bumpless: the surface keeps
  /// iota and re-bases its ISMC offset (SlidingSurface::set_target), and with ISMC the prediction
  /// offset is re-based so that Sigma_hat of the last sample, re-evaluated with the new target, is
  /// unchanged. The buffer of past commands is neither zeroed nor reinterpreted: its entries are
  /// commands already in the actuator's delay line, independent of the target. Returns false
  /// (nothing changed) for an invalid target. noexcept, allocation-free.
  bool set_target(const ImpedanceTarget& t) noexcept {
    if (!surface_.set_target(t)) return false;
    c_.base.device.target = t;
    if (has_pred_ && c_.base.surface.integral_sliding) {
      // e(k+D|k), e'(k+D|k) do not depend on the target; iota(k+D|k) and the sum do.
      const double io = predicted_integral(surface_.integral(), pred_e_, last_u_ext_, t);
      const double sh = pred_ed_end_ + t.bbar / t.mbar * pred_e_end_ + io - surface_.offset() - pred_offset_;
      pred_offset_ += sh - sigma_hat_;
    }
    return true;
  }

  double force() const noexcept { return f_; }
  double v() const noexcept { return v_; }
  double v_eq() const noexcept { return veq_; }
  double sigma_hat() const noexcept { return sigma_hat_; }  ///< Sigma_hat(k+D|k)
  /// Past command j of the delay line, j = 0 the oldest (v(k-D+1) after step k), D-1 the newest
  /// (v(k)) [m/s^2]; NaN for j outside [0, D).
  double past_command(int j) const noexcept {
    const int D = c_.delay_steps;
    if (j < 0 || j >= D) return std::numeric_limits<double>::quiet_NaN();
    return buf_[static_cast<std::size_t>((pos_ + j) % D)];
  }
  int delay_steps() const noexcept { return c_.delay_steps; }
  const SlidingSurface& surface() const noexcept { return surface_; }
  const Law& law() const noexcept { return law_; }
  const Config& config() const noexcept { return c_; }

 private:
  static std::string name() { return std::string(Device::kName) + "PredictiveSlidingConfig"; }
  static const Config& validated(const Config& c) {
    Device::validate(c.base.device, name() + ".base");
    if (c.delay_steps < 0 || c.delay_steps > Capacity)
      throw std::invalid_argument(name() + ".delay_steps must be in 0..Capacity");
    return c;
  }
  // iota(k+D|k) from iota(k) along the predicted errors pe[0..D-1], with the anti-windup clip.
  double predicted_integral(double io, const std::array<double, static_cast<std::size_t>(Capacity)>& pe,
                            double u_ext, const ImpedanceTarget& t) const noexcept {
    const double T = c_.base.surface.dt, lim = c_.base.surface.integral_limit;
    for (int j = 0; j < c_.delay_steps; ++j) {
      io += T * (t.kbar * pe[static_cast<std::size_t>(j)] + u_ext) / t.mbar;
      io = io > lim ? lim : (io < -lim ? -lim : io);
    }
    return io;
  }
  void push(double v) noexcept {
    const int D = c_.delay_steps;
    if (D > 0) {
      buf_[static_cast<std::size_t>(pos_)] = v;
      pos_ = (pos_ + 1) % D;
    }
  }
  StepStatus fault() noexcept {
    f_ = 0.0;
    double vs = -Device::force(c_.base.device, last_valid_, 0.0) / c_.base.device.estimate.m_hat;
    if (!std::isfinite(vs)) vs = 0.0;
    v_ = vs;
    push(vs);
    return StepStatus::kNonFiniteInput;
  }
  Config c_;
  SlidingSurface surface_;
  Law law_;
  std::array<double, static_cast<std::size_t>(Capacity)> buf_{};
  std::array<double, static_cast<std::size_t>(Capacity)> pred_e_{};  // errors of the last prediction
  int pos_ = 0;
  double f_ = 0.0, v_ = 0.0, veq_ = 0.0, sigma_hat_ = 0.0;
  double pred_offset_ = 0.0;  // ISMC re-basing of Sigma_hat at target changes
  double pred_e_end_ = 0.0, pred_ed_end_ = 0.0, last_u_ext_ = 0.0;
  bool has_pred_ = false;
  Signals last_valid_{};
};

template <int Capacity = 8>
using PredictiveMasterSmc = PredictiveSlidingController<MasterDevice, FirstOrderSwitching, Capacity>;
template <int Capacity = 8>
using PredictiveSlaveSmc = PredictiveSlidingController<SlaveDevice, FirstOrderSwitching, Capacity>;
using PredictiveMasterSmcConfig = PredictiveSlidingConfig<MasterDevice, FirstOrderSwitching>;
using PredictiveSlaveSmcConfig = PredictiveSlidingConfig<SlaveDevice, FirstOrderSwitching>;

}  // namespace teletune::control
