#include "teletune/sim/arm2dof.hpp"

#include <Eigen/LU>
#include <cmath>

namespace teletune::sim {

TwoLinkParams table51_nominal() {
  TwoLinkParams p;
  p.friction = 18.0;
  return p;
}
TwoLinkParams table51_estimated() {
  TwoLinkParams p;
  p.m1 = 4;
  p.m2 = 4;
  p.I1 = 1;
  p.I2 = 0.7;
  p.friction = 0.0;
  return p;
}

namespace {
void inertia2(const TwoLinkParams& p, const Eigen::Vector2d& q, Eigen::Matrix2d& B) {
  const double c2 = std::cos(q(1));
  B(0, 0) = p.m1 * p.l1 * p.l1 + p.I1 + p.m2 * (p.a1 * p.a1 + p.l2 * p.l2 + 2 * p.a1 * p.l2 * c2) + p.I2;
  B(0, 1) = B(1, 0) = p.m2 * (p.l2 * p.l2 + p.a1 * p.l2 * c2) + p.I2;
  B(1, 1) = p.m2 * p.l2 * p.l2 + p.I2;
}
void coriolis2(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd, Eigen::Matrix2d& C) {
  const double h = -p.m2 * p.a1 * p.l2 * std::sin(q(1));  // Siciliano (7.83)
  C(0, 0) = h * qd(1);
  C(0, 1) = h * (qd(0) + qd(1));
  C(1, 0) = -h * qd(0);
  C(1, 1) = 0.0;
}
void gravity2(const TwoLinkParams& p, const Eigen::Vector2d& q, Eigen::Vector2d& g) {
  const double c1 = std::cos(q(0)), c12 = std::cos(q(0) + q(1));
  g(0) = (p.m1 * p.l1 + p.m2 * p.a1) * p.g * c1 + p.m2 * p.g * p.l2 * c12;
  g(1) = p.m2 * p.l2 * p.g * c12;
}
}  // namespace

void two_link_fk(const TwoLinkParams& p, const Eigen::Vector2d& q, Eigen::Vector2d& x) noexcept {
  x(0) = p.a1 * std::cos(q(0)) + p.a2 * std::cos(q(0) + q(1));  // (5.32)
  x(1) = p.a1 * std::sin(q(0)) + p.a2 * std::sin(q(0) + q(1));
}
void two_link_jacobian(const TwoLinkParams& p, const Eigen::Vector2d& q, Eigen::Matrix2d& J) noexcept {
  const double s1 = std::sin(q(0)), c1 = std::cos(q(0)), s12 = std::sin(q(0) + q(1)), c12 = std::cos(q(0) + q(1));
  J << -p.a1 * s1 - p.a2 * s12, -p.a2 * s12, p.a1 * c1 + p.a2 * c12, p.a2 * c12;  // (5.33)
}
void two_link_jdot_qd(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                      Eigen::Vector2d& Jdqd) noexcept {
  const double s1 = std::sin(q(0)), c1 = std::cos(q(0)), s12 = std::sin(q(0) + q(1)), c12 = std::cos(q(0) + q(1));
  const double w1 = qd(0), w12 = qd(0) + qd(1);
  Jdqd(0) = -p.a1 * c1 * w1 * w1 - p.a2 * c12 * w12 * w12;
  Jdqd(1) = -p.a1 * s1 * w1 * w1 - p.a2 * s12 * w12 * w12;
}

Eigen::Vector2d two_link_forward_dynamics(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                                          const Eigen::Vector2d& tau) noexcept {
  Eigen::Matrix2d B, C;
  Eigen::Vector2d g;
  inertia2(p, q, B);
  coriolis2(p, q, qd, C);
  gravity2(p, q, g);
  const Eigen::Vector2d rhs = tau - C * qd - p.friction * qd - g;
  return B.inverse() * rhs;
}

double two_link_energy(const TwoLinkParams& p, const Eigen::Vector2d& q, const Eigen::Vector2d& qd) noexcept {
  Eigen::Matrix2d B;
  inertia2(p, q, B);
  const double y1 = p.l1 * std::sin(q(0)), y2 = p.a1 * std::sin(q(0)) + p.l2 * std::sin(q(0) + q(1));
  return 0.5 * qd.dot(B * qd) + p.g * (p.m1 * y1 + p.m2 * y2);
}

void two_link_rk4(const TwoLinkParams& p, Eigen::Vector2d& q, Eigen::Vector2d& qd, const Eigen::Vector2d& tau,
                  double h) noexcept {
  const Eigen::Vector2d k1q = qd, k1v = two_link_forward_dynamics(p, q, qd, tau);
  const Eigen::Vector2d k2q = qd + 0.5 * h * k1v, k2v = two_link_forward_dynamics(p, q + 0.5 * h * k1q, k2q, tau);
  const Eigen::Vector2d k3q = qd + 0.5 * h * k2v, k3v = two_link_forward_dynamics(p, q + 0.5 * h * k2q, k3q, tau);
  const Eigen::Vector2d k4q = qd + h * k3v, k4v = two_link_forward_dynamics(p, q + h * k3q, k4q, tau);
  q += h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q);
  qd += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
}

template <int NT>
void TwoLinkArm<NT>::inertia(const JointVector& q, JointMatrix& B) const noexcept {
  inertia2(p_, q, B);
}
template <int NT>
void TwoLinkArm<NT>::coriolis(const JointVector& q, const JointVector& qd, JointMatrix& C) const noexcept {
  coriolis2(p_, q, qd, C);
}
template <int NT>
void TwoLinkArm<NT>::gravity(const JointVector& q, JointVector& g) const noexcept {
  gravity2(p_, q, g);
}
template <int NT>
void TwoLinkArm<NT>::forward_kinematics(const JointVector& q, TaskVector& x) const noexcept {
  Eigen::Vector2d full;
  two_link_fk(p_, q, full);
  x = full.template head<NT>();
}
template <int NT>
void TwoLinkArm<NT>::jacobian(const JointVector& q, Jacobian& J) const noexcept {
  Eigen::Matrix2d full;
  two_link_jacobian(p_, q, full);
  J = full.template topRows<NT>();
}
template <int NT>
void TwoLinkArm<NT>::jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& Jdqd) const noexcept {
  Eigen::Vector2d full;
  two_link_jdot_qd(p_, q, qd, full);
  Jdqd = full.template head<NT>();
}

template class TwoLinkArm<1>;
template class TwoLinkArm<2>;

}  // namespace teletune::sim
