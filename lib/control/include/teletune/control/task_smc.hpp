#pragma once
// Operational-space sliding mode control (thesis sections 5.2-5.3) for M joints and an
// N-dimensional task (N <= M), with rows general constraints on v for the QP form.
//
// Desired task impedance (5.9)/(5.37), written for a reference x_d:
//   Mbar x~dd + Dbar x~d + Kbar x~ = h,   x~ = T(q) - x_d,  h = h_h - k_f h_e^d (task force term)
//   S     = Mbar x~d + Dbar x~ + Kbar int x~ - int h                        (5.11), (5.13)
//   Stil  = S - S(t0) - lambda          (bias removed before the projection, (5.35))
//   sigma_op = J' Stil                                                      (5.16)
// Equivalent control on the nominal plant qdd = v (5.20), from I = Sdot = A v - b = 0:
//   A = Mbar J,  b = Mbar xdd_d + h - Mbar Jdot qd - Dbar J qd~ - Kbar x~   (5.21); (5.21) prints
//   "Dbar qd" where (5.19) has Dbar J qd.
//   kInverse:       v^eq = A^-1 b (N == M)                                  (5.22)
//   kPseudoInverse: v^eq = A' (A A')^-1 b                                   (5.24)
//   kQp:            v^eq = argmin |A v - b|^2 + eps |v|^2 s.t. box, rows    (5.23), (5.25)
// Adaptive reaching (3.70) in vector form: lambda = int (A v^eq - b) dt, zero unless a
// constraint makes v^eq differ from a solution of A v = b.
// Null-space sliding surface (5.27)-(5.30) for redundant arms:
//   sigma = sigma_op + w0 P sigma_0,  P = I_M - J' (J J')^-1 J  (M x M; (5.26)-(5.27) print
//   (J'J)^-1 J, singular for M > N),  sigma_0 = qd - qd^eq,  qd^eq = qd(t0) + int v^eq dt
// Control: v = v^eq - K s(sigma) element-wise (K in rad/s^2).
// Helper: gronwall_row_bound() gives the equality bound (5.42) of a task row y = T_r(q) that must
// follow y_p through the stable error dynamics (5.41).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"
#include "teletune/control/robot_model.hpp"
#include "teletune/control/smpc.hpp"
#include "teletune/control/switching.hpp"

namespace teletune::control {

enum class EquivalentControl : int { kInverse = 0, kPseudoInverse = 1, kQp = 2 };

/// (5.42): bound of the equality J_r v = bound that imposes (5.41)
///   ydd = ydd_p - (chi1 + chi2)(yd - yd_p) - chi1 chi2 (y - y_p)
/// Jr_qd = J_r qd, Jdot_qd_r = (Jdot qd)_r, y = T_r(q).
inline double gronwall_row_bound(double y, double Jr_qd, double Jdot_qd_r, double y_p, double yd_p, double ydd_p,
                                 double chi1, double chi2) noexcept {
  return ydd_p - Jdot_qd_r - (chi1 + chi2) * (Jr_qd - yd_p) - chi1 * chi2 * (y - y_p);
}

template <int M, int N>
struct TaskSmcConfig {
  using TaskVector = Eigen::Matrix<double, N, 1>;
  using JointVector = Eigen::Matrix<double, M, 1>;
  TaskVector Mbar = TaskVector::Ones();         ///< desired task inertia [kg]
  TaskVector Dbar = TaskVector::Constant(4.0);  ///< desired task damping [N s/m]
  TaskVector Kbar = TaskVector::Constant(4.0);  ///< desired task stiffness [N/m]
  JointVector K = JointVector::Constant(1.0);   ///< sliding gains [rad/s^2] (>= 0)
  Switching switching = Switching::kSaturation;
  double phi = 0.01;              ///< boundary layer of s(sigma) [units of sigma]
  double T = 0.004;               ///< sample time [s]
  EquivalentControl mode = EquivalentControl::kPseudoInverse;
  bool adaptive_reaching = true;  ///< (3.70); matters only when constraints are active (kQp)
  bool null_space_surface = false;  ///< add w0 P sigma_0 (5.27)-(5.30)
  double w0 = 1.0;                ///< weight of the null-space term [N m s / (rad/s)] (> 0)
  SmpcQpConfig qp{};              ///< kQp: eps, number of rows, QP options
};

/// The task impedance of (5.9): what TaskSmc::set_target() changes online.
template <int N>
struct TaskImpedance {
  using TaskVector = Eigen::Matrix<double, N, 1>;
  TaskVector Mbar = TaskVector::Ones();         ///< desired task inertia [kg] (> 0)
  TaskVector Dbar = TaskVector::Constant(4.0);  ///< desired task damping [N s/m] (>= 0)
  TaskVector Kbar = TaskVector::Constant(4.0);  ///< desired task stiffness [N/m] (>= 0)
};

template <int M, int N>
struct TaskSmcInput {
  using TaskVector = Eigen::Matrix<double, N, 1>;
  using JointVector = Eigen::Matrix<double, M, 1>;
  JointVector q = JointVector::Zero();      ///< [rad]
  JointVector qd = JointVector::Zero();     ///< [rad/s]
  TaskVector x_d = TaskVector::Zero();      ///< task reference [m]
  TaskVector xd_d = TaskVector::Zero();     ///< [m/s]
  TaskVector xdd_d = TaskVector::Zero();    ///< [m/s^2]
  TaskVector h = TaskVector::Zero();        ///< h_h - k_f h_e^d [N]
};

template <int M, int N>
class TaskSmc {
 public:
  static_assert(N <= M, "TaskSmc: the task dimension cannot exceed the number of joints");
  using TaskVector = Eigen::Matrix<double, N, 1>;
  using JointVector = Eigen::Matrix<double, M, 1>;
  using JointMatrix = Eigen::Matrix<double, M, M>;
  using Jacobian = Eigen::Matrix<double, N, M>;
  using Model = RobotModel<M, N>;

  TaskSmc(const TaskSmcConfig<M, N>& c, const Model& model) : cfg_(c), model_(&model), qp_(c.qp) {
    auto ok = [](const auto& v, bool strict) {
      for (int i = 0; i < v.size(); ++i)
        if (!std::isfinite(v(i)) || (strict ? !(v(i) > 0.0) : !(v(i) >= 0.0))) return false;
      return true;
    };
    if (!ok(c.Mbar, true)) throw std::invalid_argument("TaskSmcConfig.Mbar must be finite and > 0");
    if (!ok(c.Dbar, false)) throw std::invalid_argument("TaskSmcConfig.Dbar must be finite and >= 0");
    if (!ok(c.Kbar, false)) throw std::invalid_argument("TaskSmcConfig.Kbar must be finite and >= 0");
    if (!ok(c.K, false)) throw std::invalid_argument("TaskSmcConfig.K must be finite and >= 0");
    if (!(c.phi > 0.0) || !std::isfinite(c.phi)) throw std::invalid_argument("TaskSmcConfig.phi must be finite and > 0");
    if (!(c.T > 0.0) || !std::isfinite(c.T)) throw std::invalid_argument("TaskSmcConfig.T must be finite and > 0");
    if (!(c.w0 > 0.0) || !std::isfinite(c.w0)) throw std::invalid_argument("TaskSmcConfig.w0 must be finite and > 0");
    if (c.mode == EquivalentControl::kInverse && N != M)
      throw std::invalid_argument("TaskSmcConfig.mode: kInverse needs a square task (N == M)");
    reset();
  }
  const TaskSmcConfig<M, N>& config() const noexcept { return cfg_; }
  /// QP of the kQp mode: set its box and rows (5.25) here, e.g. with gronwall_row_bound().
  SmpcQp<M, N>& qp() noexcept { return qp_; }

  void reset() noexcept {
    int_x_.setZero();
    int_h_.setZero();
    lambda_.setZero();
    S0_.setZero();
    qd_eq_.setZero();
    sigma_.setZero();
    v_eq_.setZero();
    last_xt_.setZero();
    last_xtd_.setZero();
    last_int_x_.setZero();
    last_int_h_.setZero();
    last_S_.setZero();
    started_ = false;
  }

  /// v: commanded joint accelerations. kSaturated when the QP failed (v^eq falls back to the
  /// pseudo-inverse) or the Jacobian is singular; kNonFiniteInput: v = 0, state untouched;
  /// kModelFault (the model's kinematics, Jacobian or Jdot qd not finite, or a command that is
  /// not finite): v = 0, state untouched.
  StepStatus step(const TaskSmcInput<M, N>& in, JointVector& v) noexcept {
    if (!finite(in.q) || !finite(in.qd) || !finite(in.x_d) || !finite(in.xd_d) || !finite(in.xdd_d) || !finite(in.h)) {
      v.setZero();
      return StepStatus::kNonFiniteInput;
    }
    StepStatus status = StepStatus::kOk;
    TaskVector x, Jdqd;
    Jacobian J;
    model_->forward_kinematics(in.q, x);
    model_->jacobian(in.q, J);
    model_->jacobian_dot_qd(in.q, in.qd, Jdqd);
    if (!finite(x) || !J.allFinite() || !finite(Jdqd)) {
      v.setZero();
      return StepStatus::kModelFault;
    }
    const TaskVector xt = x - in.x_d;
    const TaskVector xtd = J * in.qd - in.xd_d;
    const TaskVector S = cfg_.Mbar.cwiseProduct(xtd) + cfg_.Dbar.cwiseProduct(xt) + cfg_.Kbar.cwiseProduct(int_x_) - int_h_;  // (5.11)
    const TaskVector S0 = started_ ? S0_ : S;  // (5.35)
    const JointVector qd_eq = started_ ? qd_eq_ : in.qd;
    const TaskVector St = S - S0 - lambda_;
    // (5.21)
    const Jacobian A = cfg_.Mbar.asDiagonal() * J;
    const TaskVector b = cfg_.Mbar.cwiseProduct(in.xdd_d - Jdqd) + in.h - cfg_.Dbar.cwiseProduct(xtd) - cfg_.Kbar.cwiseProduct(xt);
    const Eigen::Matrix<double, N, N> JJt = J * J.transpose();
    const Eigen::LDLT<Eigen::Matrix<double, N, N>> JJt_ldlt(JJt);
    const bool singular = !(JJt_ldlt.vectorD().minCoeff() > 1e-12 * (1.0 + JJt.diagonal().maxCoeff()));
    JointVector veq;
    bool have = false;
    if (cfg_.mode == EquivalentControl::kQp) {
      have = qp_.solve(A, b, veq) == QpStatus::kOptimal;
    } else if (cfg_.mode == EquivalentControl::kInverse && !singular) {
      if constexpr (N == M) {
        veq = Eigen::PartialPivLU<Eigen::Matrix<double, N, N>>(A).solve(b);  // (5.22)
        have = true;
      }
    }
    if (!have) {
      if (singular) {
        status = StepStatus::kSaturated;
        veq = A.transpose() * (A * A.transpose() + 1e-6 * Eigen::Matrix<double, N, N>::Identity()).ldlt().solve(b);
      } else {
        veq = A.transpose() * (A * A.transpose()).ldlt().solve(b);  // (5.24)
        if (cfg_.mode != EquivalentControl::kPseudoInverse) status = StepStatus::kSaturated;
      }
    }
    // (5.16), (5.27)
    JointVector sigma = J.transpose() * St;
    if (cfg_.null_space_surface && !singular) {
      const JointVector s0 = in.qd - qd_eq;  // (5.30)
      const JointVector Ps0 = s0 - J.transpose() * JJt_ldlt.solve(J * s0);
      sigma += cfg_.w0 * Ps0;
    }
    for (int i = 0; i < M; ++i) v(i) = veq(i) - cfg_.K(i) * switching(cfg_.switching, sigma(i), cfg_.phi);
    if (!finite(v) || !finite(veq) || !finite(sigma) || !finite(S)) {
      v.setZero();
      return StepStatus::kModelFault;
    }
    sigma_ = sigma;
    v_eq_ = veq;
    // state update
    last_xt_ = xt;
    last_xtd_ = xtd;
    last_int_x_ = int_x_;
    last_int_h_ = int_h_;
    last_S_ = S;
    S0_ = S0;
    qd_eq_ = qd_eq;
    started_ = true;
    int_x_ += cfg_.T * xt;
    int_h_ += cfg_.T * in.h;
    if (cfg_.adaptive_reaching) lambda_ += cfg_.T * (A * veq - b);  // (3.70)
    qd_eq_ += cfg_.T * veq;
    return status;
  }

  /// step() followed by the inverse dynamics of the model: tau = B v + n + tau_ext (tau_ext = J' h_e
  /// when compensated, else 0), with the NaN contract of common.hpp: B or n not finite gives
  /// kModelFault with the safe torque (gravity where finite, else 0) and the state untouched; a
  /// fault of step() gives its status with the same safe torque.
  StepStatus step_torque(const TaskSmcInput<M, N>& in, const JointVector& tau_ext, JointVector& tau) noexcept {
    if (!finite(in.q) || !finite(in.qd) || !finite(tau_ext)) {
      safe_torque(*model_, in.q, tau);
      return StepStatus::kNonFiniteInput;
    }
    JointMatrix B;
    JointVector n;
    model_->inertia(in.q, B);
    model_->nonlinear_terms(in.q, in.qd, n);
    if (!B.allFinite() || !finite(n)) {
      safe_torque(*model_, in.q, tau);
      return StepStatus::kModelFault;
    }
    JointVector v;
    const StepStatus st = step(in, v);
    if (is_fault(st)) {
      safe_torque(*model_, in.q, tau);
      return st;
    }
    tau = n;
    tau.noalias() += B * v;
    tau += tau_ext;
    if (!finite(tau)) {
      safe_torque(*model_, in.q, tau);
      return StepStatus::kModelFault;
    }
    return st;
  }

  /// Online change of the task impedance (Mbar, Dbar, Kbar), bumpless: the integrals of x~ and h
  /// and the reaching term lambda are kept, and S(t0) is re-based so that Stil (hence sigma) of
  /// the last sample, re-evaluated with the new impedance, is unchanged. False (nothing changed)
  /// for a non-finite, Mbar <= 0 or negative Dbar/Kbar entry. noexcept, allocation-free.
  bool set_target(const TaskImpedance<N>& t) noexcept {
    for (int i = 0; i < N; ++i)
      if (!(t.Mbar(i) > 0.0) || !std::isfinite(t.Mbar(i)) || !(t.Dbar(i) >= 0.0) || !std::isfinite(t.Dbar(i)) ||
          !(t.Kbar(i) >= 0.0) || !std::isfinite(t.Kbar(i)))
        return false;
    if (started_) {
      const TaskVector S = t.Mbar.cwiseProduct(last_xtd_) + t.Dbar.cwiseProduct(last_xt_) +
                           t.Kbar.cwiseProduct(last_int_x_) - last_int_h_;
      S0_ += S - last_S_;
      last_S_ = S;
    }
    cfg_.Mbar = t.Mbar;
    cfg_.Dbar = t.Dbar;
    cfg_.Kbar = t.Kbar;
    return true;
  }
  TaskImpedance<N> target() const noexcept { return {cfg_.Mbar, cfg_.Dbar, cfg_.Kbar}; }
  const JointVector& sigma() const noexcept { return sigma_; }
  const JointVector& v_eq() const noexcept { return v_eq_; }

 private:
  template <class V>
  static bool finite(const V& x) noexcept {
    for (int i = 0; i < x.size(); ++i)
      if (!std::isfinite(x(i))) return false;
    return true;
  }
  TaskSmcConfig<M, N> cfg_;
  const Model* model_;
  SmpcQp<M, N> qp_;
  TaskVector int_x_, int_h_, lambda_, S0_;
  TaskVector last_xt_, last_xtd_, last_int_x_, last_int_h_, last_S_;  // the last sample (set_target)
  JointVector qd_eq_, sigma_, v_eq_;
  bool started_ = false;
};

}  // namespace teletune::control
