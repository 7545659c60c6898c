#pragma once
// 2-DOF planar arm of thesis 5.4, (5.31)-(5.33), with the parameters of Table 5.1.
//   B(q) qdd + (C(q, qd) + C_fric) qd + g(q) = tau
// B and g as printed in (5.31) (the printed B21 "m2 (I2^2 + ...)" is read l2^2: B is symmetric).
// C is the textbook matrix of Siciliano et al. (Robotics: Modelling, Planning and Control, 2009,
// (7.83)):  h = -m2 a1 l2 sin q2,  C = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]],
// for which Bdot - 2C is skew-symmetric. The printed (5.31) C gives the same C qd (so the same
// motion) but not that property, which the momentum observer of 6.2 relies on.
// C_fric = diag(18, 18) N m s/rad is joint viscous friction of the real arm only.
#include <Eigen/Core>

#include "teletune/control/robot_model.hpp"

namespace teletune::sim {

struct TwoLinkParams {
  double a1 = 2, a2 = 2;    ///< link lengths [m]
  double l1 = 1, l2 = 1;    ///< centre-of-mass distances [m]
  double m1 = 5, m2 = 3;    ///< link masses [kg]
  double I1 = 1.5, I2 = 1;  ///< link inertias about the centre of mass [kg m^2]
  double g = 9.81;          ///< gravity [m/s^2], acting along -y
  double friction = 0.0;    ///< diagonal viscous friction C_fric [N m s/rad]
};
/// Table 5.1 nominal (real) arm, with C_fric = diag(18, 18).
TwoLinkParams table51_nominal();
/// Table 5.1 estimated arm (what the controller knows), no friction.
TwoLinkParams table51_estimated();

/// The arm as a RobotModel with task x = T(q): NT = 2 (x, y) or NT = 1 (x only, the redundant
/// task of 5.4.2).
template <int NT>
class TwoLinkArm final : public control::RobotModel<2, NT> {
 public:
  using Base = control::RobotModel<2, NT>;
  using typename Base::Jacobian;
  using typename Base::JointMatrix;
  using typename Base::JointVector;
  using typename Base::TaskVector;
  explicit TwoLinkArm(const TwoLinkParams& p) : p_(p) {}
  const TwoLinkParams& params() const noexcept { return p_; }
  void inertia(const JointVector& q, JointMatrix& B) const noexcept override;
  void coriolis(const JointVector& q, const JointVector& qd, JointMatrix& C) const noexcept override;
  void gravity(const JointVector& q, JointVector& g) const noexcept override;
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override;
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override;
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& Jdqd) const noexcept override;

 private:
  TwoLinkParams p_;
};

/// Full planar position (x, y), its Jacobian and Jdot qd, whatever the task size.
void two_link_fk(const TwoLinkParams& p, const Eigen::Vector2d& q, Eigen::Vector2d& x) noexcept;
void two_link_jacobian(const TwoLinkParams& p, const Eigen::Vector2d& q, Eigen::Matrix2d& J) noexcept;
void two_link_jdot_qd(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                      Eigen::Vector2d& Jdqd) noexcept;

/// qdd of the real arm (5.31) with friction under torque tau.
Eigen::Vector2d two_link_forward_dynamics(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                                          const Eigen::Vector2d& tau) noexcept;
/// Kinetic + potential energy (potential zero at y = 0 of each centre of mass) [J].
double two_link_energy(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) noexcept;

/// One RK4 step of length h of the real arm with tau held.
void two_link_rk4(const TwoLinkParams& p, Eigen::Vector2d& q, Eigen::Vector2d& qd, const Eigen::Vector2d& tau,
                  double h) noexcept;

extern template class TwoLinkArm<1>;
extern template class TwoLinkArm<2>;

}  // namespace teletune::sim
