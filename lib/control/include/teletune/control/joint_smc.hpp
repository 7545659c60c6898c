#pragma once
// Decentralised joint sliding mode control (thesis section 5.1) for N joints. After inverse
// dynamics, qdd = zeta v + eta (5.2) is treated as N decoupled double integrators (5.3) and each
// joint tracks the joint-space impedance (5.4)
//   Bbar q~dd + Cbar q~d + gbar q~ = -J' h_e,   q~ = q - k q_m^d                 (5.5)
// with Bbar, Cbar, gbar diagonal (desired inertia, damping, stiffness per joint). Per (5.6)-(5.7):
//   sigma = Bbar q~d + Cbar q~ + int (gbar q~ + J' h_e) dt                       (5.6)
//   v^eq  = k qdd_m^d - Bbar^-1 (Cbar q~d + gbar q~ + J' h_e)                     (5.7)
//   v     = v^eq - K s(Sigma),  Sigma = sigma - sigma(t0) (ISMC, theorem 3.3)   (3.40), (3.63)
// On the nominal plant sigma' = Bbar (v - v^eq). sigma has units of N m s per joint; K is an
// acceleration [rad/s^2]. The integral term of sigma can be clamped to +-integral_limit against
// the drift of 6.4.1 (step reports kSaturated while clamped).
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"
#include "teletune/control/robot_model.hpp"
#include "teletune/control/switching.hpp"

namespace teletune::control {

template <int N>
struct JointSmcConfig {
  using Vector = Eigen::Matrix<double, N, 1>;
  Vector Bbar = Vector::Ones();        ///< desired joint inertia b_i [kg m^2] (> 0)
  Vector Cbar = Vector::Constant(10);  ///< desired joint damping c_i [N m s/rad] (>= 0)
  Vector gbar = Vector::Constant(25);  ///< desired joint stiffness g_i [N m/rad] (>= 0)
  Vector K = Vector::Constant(1);      ///< sliding gains [rad/s^2] (>= 0)
  double k = 1.0;                      ///< kinematic scaling of the master reference (5.5) [-]
  Switching switching = Switching::kSaturation;
  double phi = 0.01;                   ///< boundary layer of s(Sigma) [N m s]
  double T = 0.004;                    ///< sample time [s]
  double integral_limit = std::numeric_limits<double>::infinity();  ///< clamp of int(...) [N m s]
  bool integral_sliding = true;        ///< subtract sigma(t0) (ISMC)
};

/// The joint-space impedance of (5.5), per joint: what set_target() changes online.
template <int N>
struct JointImpedance {
  using Vector = Eigen::Matrix<double, N, 1>;
  Vector Bbar = Vector::Ones();        ///< desired joint inertia [kg m^2] (> 0)
  Vector Cbar = Vector::Constant(10);  ///< desired joint damping [N m s/rad] (>= 0)
  Vector gbar = Vector::Constant(25);  ///< desired joint stiffness [N m/rad] (>= 0)
};

template <int N>
struct JointSmcInput {
  using Vector = Eigen::Matrix<double, N, 1>;
  Vector q = Vector::Zero();        ///< joint positions [rad]
  Vector qd = Vector::Zero();       ///< joint velocities [rad/s]
  Vector q_ref = Vector::Zero();    ///< master reference q_m^d [rad]
  Vector qd_ref = Vector::Zero();   ///< its velocity [rad/s]
  Vector qdd_ref = Vector::Zero();  ///< its acceleration [rad/s^2]
  Vector tau_ext = Vector::Zero();  ///< J' h_e [N m]
};

template <int N>
class JointSmc {
 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  explicit JointSmc(const JointSmcConfig<N>& c) : cfg_(c) {
    auto all = [](const Vector& v, bool strict) {
      for (int i = 0; i < N; ++i)
        if (!std::isfinite(v(i)) || (strict ? !(v(i) > 0.0) : !(v(i) >= 0.0))) return false;
      return true;
    };
    if (!all(c.Bbar, true)) throw std::invalid_argument("JointSmcConfig.Bbar must be finite and > 0");
    if (!all(c.Cbar, false)) throw std::invalid_argument("JointSmcConfig.Cbar must be finite and >= 0");
    if (!all(c.gbar, false)) throw std::invalid_argument("JointSmcConfig.gbar must be finite and >= 0");
    if (!all(c.K, false)) throw std::invalid_argument("JointSmcConfig.K must be finite and >= 0");
    if (!std::isfinite(c.k)) throw std::invalid_argument("JointSmcConfig.k must be finite");
    if (!(c.phi > 0.0) || !std::isfinite(c.phi)) throw std::invalid_argument("JointSmcConfig.phi must be finite and > 0");
    if (!(c.T > 0.0) || !std::isfinite(c.T)) throw std::invalid_argument("JointSmcConfig.T must be finite and > 0");
    if (!(c.integral_limit > 0.0)) throw std::invalid_argument("JointSmcConfig.integral_limit must be > 0");
    reset();
  }
  const JointSmcConfig<N>& config() const noexcept { return cfg_; }

  void reset() noexcept {
    integral_.setZero();
    prev_term_.setZero();
    new_integral_.setZero();
    new_prev_term_.setZero();
    sigma0_.setZero();
    sigma_.setZero();
    Sigma_.setZero();
    v_eq_.setZero();
    last_qt_.setZero();
    last_qtd_.setZero();
    new_qt_.setZero();
    new_qtd_.setZero();
    started_ = false;
  }

  /// v: commanded joint accelerations (feed to inverse dynamics). Non-finite input, or a command
  /// that overflows from finite input: v = 0, kNonFiniteInput, state untouched.
  StepStatus step(const JointSmcInput<N>& in, Vector& v) noexcept {
    if (!finite(in.q) || !finite(in.qd) || !finite(in.q_ref) || !finite(in.qd_ref) || !finite(in.qdd_ref) ||
        !finite(in.tau_ext)) {
      v.setZero();
      return StepStatus::kNonFiniteInput;
    }
    StepStatus status = StepStatus::kOk;
    const Vector sigma0_old = sigma0_, sigma_old = sigma_, Sigma_old = Sigma_, v_eq_old = v_eq_;
    for (int i = 0; i < N; ++i) {
      const double qt = in.q(i) - cfg_.k * in.q_ref(i);     // (5.5)
      const double qtd = in.qd(i) - cfg_.k * in.qd_ref(i);
      // trapezoidal integral of (gbar q~ + J' h_e) up to this sample (O(T^3) per step, so that
      // Sigma stays at zero on the nominal plant to the discretisation's accuracy)
      const double term = cfg_.gbar(i) * qt + in.tau_ext(i);
      double I = started_ ? integral_(i) + 0.5 * cfg_.T * (prev_term_(i) + term) : integral_(i);
      if (I > cfg_.integral_limit) { I = cfg_.integral_limit; status = StepStatus::kSaturated; }
      if (I < -cfg_.integral_limit) { I = -cfg_.integral_limit; status = StepStatus::kSaturated; }
      new_integral_(i) = I;
      new_prev_term_(i) = term;
      new_qt_(i) = qt;
      new_qtd_(i) = qtd;
      const double s = cfg_.Bbar(i) * qtd + cfg_.Cbar(i) * qt + I;  // (5.6)
      if (!started_) sigma0_(i) = cfg_.integral_sliding ? s : 0.0;
      sigma_(i) = s;
      Sigma_(i) = s - sigma0_(i);
      v_eq_(i) = cfg_.k * in.qdd_ref(i) - (cfg_.Cbar(i) * qtd + cfg_.gbar(i) * qt + in.tau_ext(i)) / cfg_.Bbar(i);  // (5.7)
      v(i) = v_eq_(i) - cfg_.K(i) * switching(cfg_.switching, Sigma_(i), cfg_.phi);
    }
    if (!finite(v) || !finite(new_integral_) || !finite(new_prev_term_) || !finite(sigma_)) {
      sigma0_ = sigma0_old;
      sigma_ = sigma_old;
      Sigma_ = Sigma_old;
      v_eq_ = v_eq_old;
      v.setZero();
      return StepStatus::kNonFiniteInput;
    }
    integral_ = new_integral_;
    prev_term_ = new_prev_term_;
    last_qt_ = new_qt_;
    last_qtd_ = new_qtd_;
    started_ = true;
    return status;
  }

  /// step() followed by the inverse dynamics (3.1)-(3.3) of `model`: tau = B v + n + J' h_e, with
  /// the NaN contract of common.hpp. The model is evaluated first: B or n not finite gives
  /// kModelFault with tau = the safe torque (gravity where finite, else 0) and the controller's
  /// state untouched; a non-finite input gives kNonFiniteInput with the same safe torque.
  template <int NT>
  StepStatus step_torque(const JointSmcInput<N>& in, const RobotModel<N, NT>& model, Vector& tau) noexcept {
    if (!finite(in.q) || !finite(in.qd)) {
      safe_torque(model, in.q, tau);
      return StepStatus::kNonFiniteInput;
    }
    Eigen::Matrix<double, N, N> B;
    Vector n;
    model.inertia(in.q, B);
    model.nonlinear_terms(in.q, in.qd, n);
    if (!B.allFinite() || !n.allFinite()) {
      safe_torque(model, in.q, tau);
      return StepStatus::kModelFault;
    }
    Vector v;
    const StepStatus st = step(in, v);
    if (is_fault(st)) {
      safe_torque(model, in.q, tau);
      return st;
    }
    tau = n;
    tau.noalias() += B * v;
    tau += in.tau_ext;
    if (!finite(tau)) {
      safe_torque(model, in.q, tau);
      return StepStatus::kModelFault;
    }
    return st;
  }

  /// Online change of the joint impedance (Bbar, Cbar, gbar), bumpless: the integral of
  /// (gbar q~ + J' h_e) is kept, its trapezoidal memory takes the new gbar, and with ISMC the
  /// offset sigma(t0) is re-based so that Sigma of the last sample, re-evaluated with the new
  /// impedance, is unchanged. False (nothing changed) for a non-finite, Bbar <= 0 or negative
  /// Cbar/gbar entry. noexcept, allocation-free.
  bool set_target(const JointImpedance<N>& t) noexcept {
    for (int i = 0; i < N; ++i)
      if (!(t.Bbar(i) > 0.0) || !std::isfinite(t.Bbar(i)) || !(t.Cbar(i) >= 0.0) || !std::isfinite(t.Cbar(i)) ||
          !(t.gbar(i) >= 0.0) || !std::isfinite(t.gbar(i)))
        return false;
    if (started_) {
      for (int i = 0; i < N; ++i) {
        const double s = t.Bbar(i) * last_qtd_(i) + t.Cbar(i) * last_qt_(i) + integral_(i);
        if (cfg_.integral_sliding) sigma0_(i) += s - sigma_(i);
        sigma_(i) = s;
        Sigma_(i) = s - sigma0_(i);
        prev_term_(i) += (t.gbar(i) - cfg_.gbar(i)) * last_qt_(i);
      }
    }
    cfg_.Bbar = t.Bbar;
    cfg_.Cbar = t.Cbar;
    cfg_.gbar = t.gbar;
    return true;
  }
  JointImpedance<N> target() const noexcept { return {cfg_.Bbar, cfg_.Cbar, cfg_.gbar}; }

  const Vector& sigma() const noexcept { return sigma_; }
  const Vector& Sigma() const noexcept { return Sigma_; }
  const Vector& v_eq() const noexcept { return v_eq_; }

 private:
  static bool finite(const Vector& x) noexcept {
    for (int i = 0; i < N; ++i)
      if (!std::isfinite(x(i))) return false;
    return true;
  }
  JointSmcConfig<N> cfg_;
  Vector integral_, prev_term_, new_integral_, new_prev_term_, sigma0_, sigma_, Sigma_, v_eq_;
  Vector last_qt_, last_qtd_, new_qt_, new_qtd_;  // q~, q~' of the last sample (set_target)
  bool started_ = false;
};

}  // namespace teletune::control
