#pragma once
// Robot model interface for the multi-DOF controllers (thesis chapter 5, model (5.1)):
//   B(q) qdd + C(q, qd) qd + g(q) = tau - J(q)' h_e,   x = T(q),  xd = J qd,  xdd = J qdd + Jdot qd
//
// Design: an abstract class template on the sizes (N joints, NT task coordinates) with virtual
// functions writing into fixed-size outputs. Virtual dispatch costs a few ns per call against a
// 4 ms cycle, and it lets one controller instance work with any robot (test arms, a model built
// from a description file at start-up) without templating every controller on the model type, as
// a CRTP interface would. Implementations must be allocation-free and noexcept (they are called
// inside step()). Fixed sizes keep every quantity on the stack.
//
// What a momentum observer (6.1)-(6.7) needs, p = B qd and pdot = tau + C' qd - g - tau_ext, is
// provided by inertia(), coriolis() (the matrix, so that C' qd is available) and gravity(); the
// matrix must satisfy the skew-symmetry of Bdot - 2C (Siciliano's choice) for that observer.
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "teletune/control/common.hpp"

namespace teletune::control {

template <int N, int NT>
class RobotModel {
 public:
  static_assert(N >= 1 && NT >= 1, "RobotModel: sizes must be positive");
  static constexpr int kJoints = N;
  static constexpr int kTask = NT;
  using JointVector = Eigen::Matrix<double, N, 1>;
  using JointMatrix = Eigen::Matrix<double, N, N>;
  using TaskVector = Eigen::Matrix<double, NT, 1>;
  using Jacobian = Eigen::Matrix<double, NT, N>;

  virtual ~RobotModel() = default;

  /// B(q), symmetric positive definite.
  virtual void inertia(const JointVector& q, JointMatrix& B) const noexcept = 0;
  /// C(q, qd) with Bdot - 2 C skew-symmetric.
  virtual void coriolis(const JointVector& q, const JointVector& qd, JointMatrix& C) const noexcept = 0;
  /// g(q).
  virtual void gravity(const JointVector& q, JointVector& g) const noexcept = 0;
  /// x = T(q), task coordinates.
  virtual void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept = 0;
  /// J(q) = dT/dq.
  virtual void jacobian(const JointVector& q, Jacobian& J) const noexcept = 0;
  /// Jdot(q, qd) qd.
  virtual void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& Jdqd) const noexcept = 0;

  /// n(q, qd) = C(q, qd) qd + g(q); override when a recursive algorithm is cheaper.
  virtual void nonlinear_terms(const JointVector& q, const JointVector& qd, JointVector& n) const noexcept {
    JointMatrix C;
    coriolis(q, qd, C);
    gravity(q, n);
    n.noalias() += C * qd;
  }
};

/// Inverse dynamics (3.1)-(3.3): tau = B(q) v + n(q, qd) + J' h_e turns (5.1) into qdd = v when
/// the model is exact; `tau_ext` is J' h_e (pass zero when not compensated).
template <int N, int NT>
void inverse_dynamics(const RobotModel<N, NT>& model, const Eigen::Matrix<double, N, 1>& q,
                      const Eigen::Matrix<double, N, 1>& qd, const Eigen::Matrix<double, N, 1>& v,
                      const Eigen::Matrix<double, N, 1>& tau_ext, Eigen::Matrix<double, N, 1>& tau) noexcept {
  Eigen::Matrix<double, N, N> B;
  model.inertia(q, B);
  model.nonlinear_terms(q, qd, tau);
  tau.noalias() += B * v;
  tau += tau_ext;
}

/// The safe torque of an arm (common.hpp NaN contract): the model's gravity g(q) alone, joint by
/// joint where it is finite, 0 where it is not (and 0 everywhere when q itself is not finite).
template <int N, int NT>
void safe_torque(const RobotModel<N, NT>& model, const Eigen::Matrix<double, N, 1>& q,
                 Eigen::Matrix<double, N, 1>& tau) noexcept {
  if (!q.allFinite()) {
    tau.setZero();
    return;
  }
  model.gravity(q, tau);
  for (int i = 0; i < N; ++i)
    if (!std::isfinite(tau(i))) tau(i) = 0.0;
}

/// Inverse dynamics with the NaN contract: tau = B(q) v + n(q, qd) + tau_ext and kOk when the
/// inputs and the model's B, n are finite and so is tau; otherwise the safe torque (safe_torque)
/// with kNonFiniteInput (q, qd, v or tau_ext not finite) or kModelFault (B, n or tau not finite).
template <int N, int NT>
StepStatus checked_inverse_dynamics(const RobotModel<N, NT>& model, const Eigen::Matrix<double, N, 1>& q,
                                    const Eigen::Matrix<double, N, 1>& qd, const Eigen::Matrix<double, N, 1>& v,
                                    const Eigen::Matrix<double, N, 1>& tau_ext,
                                    Eigen::Matrix<double, N, 1>& tau) noexcept {
  if (!q.allFinite() || !qd.allFinite() || !v.allFinite() || !tau_ext.allFinite()) {
    safe_torque(model, q, tau);
    return StepStatus::kNonFiniteInput;
  }
  Eigen::Matrix<double, N, N> B;
  model.inertia(q, B);
  model.nonlinear_terms(q, qd, tau);
  if (!B.allFinite() || !tau.allFinite()) {
    safe_torque(model, q, tau);
    return StepStatus::kModelFault;
  }
  tau.noalias() += B * v;
  tau += tau_ext;
  if (!tau.allFinite()) {
    safe_torque(model, q, tau);
    return StepStatus::kModelFault;
  }
  return StepStatus::kOk;
}

}  // namespace teletune::control
