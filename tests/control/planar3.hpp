#pragma once
// The planar 3-link arm (links of 1 m, joint angles summed along the chain) of the multi-DOF
// controller tests: its task-space kinematics, tip position x = sum_i (cos phi_i, sin phi_i),
// phi_i = q_0 + ... + q_i, the Jacobian and Jdot qd. Each test derives its own dynamics (inertia,
// Coriolis, gravity) and may wrap these to poison them.
#include <cmath>

#include "teletune/control/robot_model.hpp"

namespace teletune::test {

class Planar3Kinematics : public control::RobotModel<3, 2> {
 public:
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override {
    double ph = 0;
    x.setZero();
    for (int i = 0; i < 3; ++i) ph += q(i), x(0) += std::cos(ph), x(1) += std::sin(ph);
  }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override {
    J.setZero();
    double ph = 0;
    for (int i = 0; i < 3; ++i) {
      ph += q(i);
      for (int j = 0; j <= i; ++j) J(0, j) -= std::sin(ph), J(1, j) += std::cos(ph);
    }
  }
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& r) const noexcept override {
    r.setZero();
    double ph = 0, w = 0;
    for (int i = 0; i < 3; ++i) ph += q(i), w += qd(i), r(0) -= std::cos(ph) * w * w, r(1) -= std::sin(ph) * w * w;
  }
};

}  // namespace teletune::test
