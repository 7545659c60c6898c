// Plant-level checks: the integrator conserves the energy of undamped plants, the wall force
// law (2.10), the operator signals, the 2-DOF model's structure (5.31)-(5.33).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "teletune/sim/arm2dof.hpp"
#include "teletune/sim/teleop.hpp"

namespace ts = teletune::sim;

// Wall (2.10): k (x - xe) + b xd inside, 0 outside; the unilateral wall never pulls.
TEST(SimPlant, WallForceLaw) {
  ts::WallSpec w;
  w.enabled = true;
  w.position = 0.1;
  w.stiffness = 6e5;
  w.damping = 100;
  EXPECT_EQ(ts::wall_force(w, 0.0999, 1.0), 0.0);
  EXPECT_NEAR(ts::wall_force(w, 0.101, 0.0), 6e5 * 0.001, 1e-9);
  EXPECT_NEAR(ts::wall_force(w, 0.101, 0.5), 6e5 * 0.001 + 50.0, 1e-9);
  EXPECT_EQ(ts::wall_force(w, 0.1001, -2.0), 0.0);  // 60 - 200 < 0: clipped
  w.unilateral = false;
  EXPECT_NEAR(ts::wall_force(w, 0.1001, -2.0), 60.0 - 200.0, 1e-9);
  w.enabled = false;
  EXPECT_EQ(ts::wall_force(w, 1.0, 0.0), 0.0);
}

TEST(SimPlant, OperatorSignals) {
  ts::OperatorSpec o;
  o.shape = ts::ForceShape::kStep;
  o.amplitude = 5;
  o.start = 10;
  EXPECT_EQ(ts::operator_force(o, 9.999), 0.0);
  EXPECT_EQ(ts::operator_force(o, 10.0), 5.0);
  o.shape = ts::ForceShape::kSine;
  o.frequency = 0.2;
  o.start = 0;
  EXPECT_NEAR(ts::operator_force(o, 2.0), 5 * std::sin(0.4), 1e-12);
}

// The undamped, unforced 2-DOF arm conserves kinetic + potential energy under RK4 at 0.4 ms:
// relative drift below 1e-7 over 5 s of large motion (falling from q = [0, 0]).
TEST(SimPlant, ArmEnergyConservedByIntegrator) {
  ts::TwoLinkParams p = ts::table51_nominal();
  p.friction = 0.0;
  Eigen::Vector2d q(0.0, 0.0), qd(0.0, 0.0);
  const double E0 = ts::two_link_energy(p, q, qd);
  double worst = 0;
  for (int k = 0; k < 12500; ++k) {
    ts::two_link_rk4(p, q, qd, Eigen::Vector2d::Zero(), 0.0004);
    worst = std::max(worst, std::fabs(ts::two_link_energy(p, q, qd) - E0));
  }
  const double scale = std::fabs(E0) + 100.0;  // potential ~ 300 J at q = 0
  EXPECT_LT(worst / scale, 1e-7) << worst;
  EXPECT_GT(qd.norm(), 0.5);  // it did move
}

// Textbook Coriolis matrix: Bdot - 2C skew-symmetric (finite-difference Bdot), and C qd equal to
// the printed (5.31) matrix times qd.
TEST(SimPlant, ArmCoriolisSkewSymmetryAndPrintedEquivalence) {
  const ts::TwoLinkParams p = ts::table51_nominal();
  ts::TwoLinkArm<2> arm(p);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int i = 0; i < 20; ++i) {
    Eigen::Vector2d q(u(rng), u(rng)), qd(u(rng), u(rng));
    Eigen::Matrix2d B1, B2, C;
    const double h = 1e-6;
    arm.inertia(q + h * qd, B1);
    arm.inertia(q - h * qd, B2);
    const Eigen::Matrix2d Bdot = (B1 - B2) / (2 * h);
    arm.coriolis(q, qd, C);
    const Eigen::Matrix2d N = Bdot - 2 * C;
    EXPECT_NEAR((N + N.transpose()).norm(), 0.0, 1e-6);
    const double s2 = std::sin(q(1)), k = p.m2 * p.a1 * p.l2;
    Eigen::Matrix2d printed;
    printed << -2 * k * qd(1) * s2, -k * qd(1) * s2, k * qd(0) * s2, 0;
    EXPECT_NEAR((printed * qd - C * qd).norm(), 0.0, 1e-12);
  }
}

// Jacobian (5.33) against finite differences of (5.32); Jdot qd against finite differences of J.
TEST(SimPlant, ArmKinematicsAgainstFiniteDifferences) {
  const ts::TwoLinkParams p = ts::table51_nominal();
  Eigen::Vector2d q(-0.5, 1.0), qd(0.3, -0.7);
  Eigen::Matrix2d J, Jp, Jm;
  ts::two_link_jacobian(p, q, J);
  const double h = 1e-6;
  for (int j = 0; j < 2; ++j) {
    Eigen::Vector2d dq = Eigen::Vector2d::Zero(), xp, xm;
    dq(j) = h;
    ts::two_link_fk(p, q + dq, xp);
    ts::two_link_fk(p, q - dq, xm);
    EXPECT_NEAR(((xp - xm) / (2 * h) - J.col(j)).norm(), 0.0, 1e-8);
  }
  ts::two_link_jacobian(p, q + h * qd, Jp);
  ts::two_link_jacobian(p, q - h * qd, Jm);
  Eigen::Vector2d Jdqd;
  ts::two_link_jdot_qd(p, q, qd, Jdqd);
  EXPECT_NEAR(((Jp - Jm) / (2 * h) * qd - Jdqd).norm(), 0.0, 1e-7);
}

// 1-DOF: the master alone, b = 0, the impedance law on an exact model with bbar = 0 realises
// mbar x'' + kbar x = 0 at 4 ms; the ideal model integrated alongside by RK4 matches x0 cos(2 t).
TEST(SimPlant, UndampedImpedanceLoopNearlyConservesEnergy) {
  ts::TeleopScenario s;
  s.slave_enabled = false;
  s.duration = 5.0;
  s.master.m = 1.0;
  s.master.b = 0.0;
  s.master.x0 = 0.1;
  s.master.controller.kind = ts::ControllerKind::kImpedance;
  s.master.controller.estimate = {1.0, 0.0};
  s.master.controller.target = {1.0, 0.0, 4.0};
  s.channel.kf = 0.0;
  s.verdict.oscillation_amplitude = 1.0;  // the undamped oscillation is intended
  const ts::TeleopResult r = ts::simulate_teleop(s);
  const auto& x = r.trace["xm"];
  const auto& v = r.trace["vm"];
  const double E0 = 0.5 * 4.0 * 0.1 * 0.1;
  // A spring force held over the sample (ZOH) is active (Colgate's sampled virtual wall): on
  // x'' = -w^2 x(t_k) the energy grows as exp(w^2 T t / 2) to first order in w T; here
  // w = 2 rad/s, T = 4 ms, t = 5 s: +4.1 %. Checks the loop's timing (sample, hold, integrate).
  const std::size_t n = x.size();
  const double E_end = 0.5 * v[n - 1] * v[n - 1] + 2.0 * x[n - 1] * x[n - 1];
  const double predicted = std::exp(4.0 * 0.004 * (static_cast<double>(n - 1) * 0.004) / 2.0);
  EXPECT_NEAR(E_end / E0, predicted, 0.005) << E_end / E0;
  // and the continuous ideal model (integrated by RK4 along) conserves it to 1e-9
  const auto& xi = r.trace["x_ideal"];
  EXPECT_NEAR(xi.back(), 0.1 * std::cos(2.0 * (static_cast<double>(x.size() - 1) * 0.004)), 1e-6);
}
