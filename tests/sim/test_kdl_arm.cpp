// The generic N-DOF arm evaluated by orocos-kdl (kdl_arm.hpp):
// - the Table 5.1 arm as a model file against the closed form of arm2dof.hpp (B, C qd, g, fk,
//   J, Jdot qd, forward dynamics, energy) at seeded random configurations, to 1e-10;
// - the Christoffel C: Bdot - 2C skew-symmetric (Bdot by finite differences), C qd = KDL's;
// - the 7-DOF arm: energy conserved by the free frictionless arm under RK4 with gravity,
//   friction dissipates, g = dU/dq, inverse/forward dynamics consistent, a momentum observer
//   on the Christoffel C recovers an external torque during motion;
// - model files: bad ones give InputError (exit 3) with the JSON path; round trip;
// - real-time use: the methods (and the RobotModel adapter) never allocate;
// - simulate_arm: tracking with an exact and a mis-estimated model.
// Measured figures are printed as "[measured] ..." lines.
#include <cstdio>
#include <cstdlib>

// Allocation counter: malloc itself is interposed (operator new and Eigen's aligned_malloc both
// end in malloc; KDL is a shared library, so this also sees its allocations). The one shared
// hook set of the real-time tests: under a sanitizer (GCC's __SANITIZE_ADDRESS__ or clang's
// __has_feature), which owns malloc, nothing is interposed and the test skips itself.
#include "../control/c_alloc_hooks.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>

#include "teletune/control/momentum_observer.hpp"
#include "teletune/core/error.hpp"
#include "teletune/sim/arm2dof.hpp"
#include "teletune/sim/kdl_arm.hpp"

namespace ts = teletune::sim;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

const std::string kArms = std::string(TELETUNE_SOURCE_DIR) + "/data/arms/";

ts::ArmModel planar_model() { return ts::load_arm_model(kArms + "planar2_table51.json"); }
ts::ArmModel arm7_model() { return ts::load_arm_model(kArms + "arm7.json"); }
ts::ArmModel frictionless(ts::ArmModel m) {
  for (auto& l : m.links) l.friction = 0.0;
  return m;
}

VectorXd random_vector(std::mt19937& rng, int n, double lim) {
  std::uniform_real_distribution<double> u(-lim, lim);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = u(rng);
  return v;
}

void measured(const std::string& what, double value) { std::printf("[measured] %s = %.3e\n", what.c_str(), value); }

}  // namespace

// The model file of Table 5.1 evaluated by KDL equals the closed form (5.31)-(5.33) of
// arm2dof.hpp (Siciliano's C): B, C qd, g, fk, J, Jdot qd, qdd (with C_fric = 18), energy.
// 500 seeded configurations, q in [-pi, pi], qd in [-3, 3] rad/s, tau in [-100, 100] N m.
TEST(KdlArm, PlanarTable51MatchesClosedForm) {
  const ts::KdlArm arm(planar_model());
  ASSERT_EQ(arm.joints(), 2);
  const ts::TwoLinkParams p = ts::table51_nominal();
  const ts::TwoLinkArm<2> ref(p);
  std::mt19937 rng(51);
  double eB = 0, eCqd = 0, eCmat = 0, eg = 0, efk = 0, eJ = 0, eJd = 0, eqdd = 0, eE = 0;
  for (int it = 0; it < 500; ++it) {
    const Eigen::Vector2d q = random_vector(rng, 2, M_PI), qd = random_vector(rng, 2, 3.0),
                          tau = random_vector(rng, 2, 100.0);
    Eigen::Matrix2d B0, C0, B, C;
    Eigen::Vector2d g0, g, cqd, x0, Jdqd0;
    ref.inertia(q, B0);
    ref.coriolis(q, qd, C0);
    ref.gravity(q, g0);
    arm.inertia(q, B);
    arm.coriolis_qd(q, qd, cqd);
    arm.coriolis_matrix(q, qd, C);
    arm.gravity(q, g);
    eB = std::max(eB, (B - B0).cwiseAbs().maxCoeff());
    eCqd = std::max(eCqd, (cqd - C0 * qd).cwiseAbs().maxCoeff());
    eCmat = std::max(eCmat, (C - C0).cwiseAbs().maxCoeff());
    eg = std::max(eg, (g - g0).cwiseAbs().maxCoeff());

    Eigen::Vector3d x;
    arm.tool_position(q, x);
    ts::two_link_fk(p, q, x0);
    efk = std::max({efk, (x.head<2>() - x0).cwiseAbs().maxCoeff(), std::fabs(x(2))});
    Eigen::Matrix<double, 6, 2> J;
    Eigen::Matrix2d J0;
    arm.jacobian(q, J);
    ts::two_link_jacobian(p, q, J0);
    Eigen::Matrix<double, 6, 2> Jexp = Eigen::Matrix<double, 6, 2>::Zero();
    Jexp.topRows<2>() = J0;
    Jexp.row(5) << 1.0, 1.0;  // both joints rotate about z
    eJ = std::max(eJ, (J - Jexp).cwiseAbs().maxCoeff());
    Eigen::Matrix<double, 6, 1> Jd;
    arm.jacobian_dot_qd(q, qd, Jd);
    ts::two_link_jdot_qd(p, q, qd, Jdqd0);
    eJd = std::max({eJd, (Jd.head<2>() - Jdqd0).cwiseAbs().maxCoeff(), Jd.tail<4>().cwiseAbs().maxCoeff()});

    Eigen::Vector2d qdd;
    arm.forward_dynamics(q, qd, tau, qdd);
    eqdd = std::max(eqdd, (qdd - ts::two_link_forward_dynamics(p, q, qd, tau)).cwiseAbs().maxCoeff());
    eE = std::max(eE, std::fabs(arm.energy(q, qd) - ts::two_link_energy(p, q, qd)));
  }
  measured("planar2 max|B - B_closed| [kg m^2]", eB);
  measured("planar2 max|C qd - C_closed qd| [N m]", eCqd);
  measured("planar2 max|C_christoffel - C_siciliano| [N m s]", eCmat);
  measured("planar2 max|g - g_closed| [N m]", eg);
  measured("planar2 max|fk - fk_closed| [m]", efk);
  measured("planar2 max|J - J_closed| [m]", eJ);
  measured("planar2 max|Jdot qd - closed| [m/s^2]", eJd);
  measured("planar2 max|qdd - qdd_closed| [rad/s^2]", eqdd);
  measured("planar2 max|E - E_closed| [J]", eE);
  EXPECT_LT(eB, 1e-10);
  EXPECT_LT(eCqd, 1e-10);
  EXPECT_LT(eg, 1e-10);
  EXPECT_LT(efk, 1e-10);
  EXPECT_LT(eJ, 1e-10);
  EXPECT_LT(eJd, 1e-10);
  EXPECT_LT(eqdd, 1e-10);
  EXPECT_LT(eE, 1e-10);
  // Siciliano's C is the Christoffel matrix; ours comes from finite differences of B
  EXPECT_LT(eCmat, 1e-9);
}

// The RobotModel adapter (what lib/control sees) against TwoLinkArm<2>, task (x, y).
TEST(KdlArm, RobotModelAdapterMatchesTwoLinkArm) {
  const ts::KdlRobotModel<2, 2> kdl(planar_model());
  const ts::TwoLinkArm<2> ref(ts::table51_nominal());
  const teletune::control::RobotModel<2, 2>& a = kdl;
  const teletune::control::RobotModel<2, 2>& b = ref;
  std::mt19937 rng(7);
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d q = random_vector(rng, 2, M_PI), qd = random_vector(rng, 2, 3.0);
    Eigen::Matrix2d Ba, Bb, Ca, Cb, Ja, Jb;
    Eigen::Vector2d ga, gb, xa, xb, da, db, na, nb;
    a.inertia(q, Ba);
    b.inertia(q, Bb);
    a.coriolis(q, qd, Ca);
    b.coriolis(q, qd, Cb);
    a.gravity(q, ga);
    b.gravity(q, gb);
    a.forward_kinematics(q, xa);
    b.forward_kinematics(q, xb);
    a.jacobian(q, Ja);
    b.jacobian(q, Jb);
    a.jacobian_dot_qd(q, qd, da);
    b.jacobian_dot_qd(q, qd, db);
    a.nonlinear_terms(q, qd, na);
    b.nonlinear_terms(q, qd, nb);
    EXPECT_LT((Ba - Bb).norm(), 1e-10);
    EXPECT_LT((Ca - Cb).norm(), 1e-9);
    EXPECT_LT((ga - gb).norm(), 1e-10);
    EXPECT_LT((xa - xb).norm(), 1e-10);
    EXPECT_LT((Ja - Jb).norm(), 1e-10);
    EXPECT_LT((da - db).norm(), 1e-10);
    EXPECT_LT((na - nb).norm(), 1e-10);
  }
  EXPECT_THROW((ts::KdlRobotModel<3, 3>(planar_model())), std::invalid_argument);
  EXPECT_THROW((ts::KdlRobotModel<7, 3>(planar_model())), std::invalid_argument);
}

// A base frame (translation and a 0.4 rad yaw) moves the planar arm: B unchanged, g and fk of
// the closed form at q1 + 0.4, shifted by the base translation.
TEST(KdlArm, BaseFrameIsApplied) {
  ts::ArmModel m = planar_model();
  m.base.translation << 0.3, -0.2, 0.5;
  m.base.rpy << 0.0, 0.0, 0.4;
  const ts::KdlArm arm(m);
  const ts::TwoLinkParams p = ts::table51_nominal();
  const ts::TwoLinkArm<2> ref(p);
  std::mt19937 rng(11);
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d q = random_vector(rng, 2, M_PI);
    const Eigen::Vector2d qs(q(0) + 0.4, q(1));
    Eigen::Matrix2d B, B0;
    Eigen::Vector2d g, g0, x0;
    Eigen::Vector3d x;
    arm.inertia(q, B);
    ref.inertia(qs, B0);
    arm.gravity(q, g);
    ref.gravity(qs, g0);
    arm.tool_position(q, x);
    ts::two_link_fk(p, qs, x0);
    EXPECT_LT((B - B0).norm(), 1e-10);
    EXPECT_LT((g - g0).norm(), 1e-10);
    EXPECT_LT((x - Eigen::Vector3d(x0(0) + 0.3, x0(1) - 0.2, 0.5)).norm(), 1e-12);
  }
}

// The Christoffel C of the 7-DOF arm: Bdot - 2C skew-symmetric, with Bdot from central
// differences of B along qd (h = 1e-6, independent of the Christoffel construction), and
// C qd equal to KDL's recursive Newton-Euler C qd.
TEST(KdlArm, ChristoffelCoriolisSkewSymmetry) {
  const ts::KdlArm arm(arm7_model());
  std::mt19937 rng(5);
  double worst_skew = 0, worst_cqd = 0, scale_b = 0;
  for (int it = 0; it < 100; ++it) {
    const VectorXd q = random_vector(rng, 7, M_PI), qd = random_vector(rng, 7, 2.0);
    MatrixXd B1(7, 7), B2(7, 7), C(7, 7);
    const double h = 1e-6;
    const VectorXd qp = q + h * qd, qm = q - h * qd;
    arm.inertia(qp, B1);
    arm.inertia(qm, B2);
    const MatrixXd Bdot = (B1 - B2) / (2 * h);
    arm.coriolis_matrix(q, qd, C);
    const MatrixXd Nm = Bdot - 2 * C;
    worst_skew = std::max(worst_skew, (Nm + Nm.transpose()).cwiseAbs().maxCoeff());
    scale_b = std::max(scale_b, Bdot.cwiseAbs().maxCoeff());
    VectorXd cqd(7);
    arm.coriolis_qd(q, qd, cqd);
    worst_cqd = std::max(worst_cqd, (C * qd - cqd).cwiseAbs().maxCoeff());
  }
  measured("arm7 max|(Bdot - 2C) + (Bdot - 2C)'| [kg m^2/s]", worst_skew);
  measured("arm7 max|Bdot| (scale) [kg m^2/s]", scale_b);
  measured("arm7 max|C_christoffel qd - C_kdl qd| [N m]", worst_cqd);
  EXPECT_LT(worst_skew, 1e-7);
  EXPECT_LT(worst_cqd, 1e-9);
}

// g(q) from KDL's recursive Newton-Euler = dU/dq of the potential -sum m_i gravity . c_i
// (COM positions from the segment frames), central differences h = 1e-6.
TEST(KdlArm, GravityIsGradientOfPotential) {
  for (const ts::ArmModel& m : {arm7_model(), planar_model()}) {
    const ts::KdlArm arm(m);
    const int n = arm.joints();
    std::mt19937 rng(9);
    double worst = 0, scale = 0;
    for (int it = 0; it < 50; ++it) {
      const VectorXd q = random_vector(rng, n, M_PI);
      VectorXd g(n), fd(n), qp = q, qm = q;
      arm.gravity(q, g);
      const double h = 1e-6;
      for (int i = 0; i < n; ++i) {
        qp = q;
        qm = q;
        qp(i) += h;
        qm(i) -= h;
        fd(i) = (arm.potential_energy(qp) - arm.potential_energy(qm)) / (2 * h);
      }
      worst = std::max(worst, (g - fd).cwiseAbs().maxCoeff());
      scale = std::max(scale, g.cwiseAbs().maxCoeff());
    }
    measured(m.name + " max|g - dU/dq| [N m]", worst);
    EXPECT_LT(worst, 1e-7 * std::max(1.0, scale)) << m.name << " scale " << scale;
  }
}

// tau = B qdd + C qd + g + F qd and qdd = B^-1 (...) are inverse; the link COM of the last link
// moves with the tool frame.
TEST(KdlArm, InverseAndForwardDynamicsAgree) {
  const ts::KdlArm arm(arm7_model());
  std::mt19937 rng(13);
  double worst = 0;
  for (int it = 0; it < 50; ++it) {
    const VectorXd q = random_vector(rng, 7, M_PI), qd = random_vector(rng, 7, 2.0),
                   tau = random_vector(rng, 7, 50.0);
    VectorXd qdd(7), tau2(7), n(7), c(7), g(7), f(7);
    MatrixXd B(7, 7);
    arm.forward_dynamics(q, qd, tau, qdd);
    arm.inverse_dynamics(q, qd, qdd, tau2);
    worst = std::max(worst, (tau2 - tau).cwiseAbs().maxCoeff());
    arm.nonlinear_terms(q, qd, n);
    arm.coriolis_qd(q, qd, c);
    arm.gravity(q, g);
    arm.inertia(q, B);
    arm.friction_torque(qd, f);
    EXPECT_LT((n - c - g).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LT((B * qdd + c + g + f - tau).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((B - B.transpose()).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(B).eigenvalues().minCoeff(), 0.0);
  }
  EXPECT_LT(worst, 1e-9);
  // the tool point is link 7's frame origin moved by its frame (0, 0, 0.045): COM (0, 0, 0.02)
  const VectorXd q = VectorXd::Constant(7, 0.3);
  Eigen::Vector3d x, c;
  Eigen::Matrix3d R;
  arm.tool_pose(q, x, R);
  arm.link_com(q, 6, c);
  EXPECT_LT((c - (x - R.col(2) * 0.025)).norm(), 1e-12);
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

// The free, frictionless 7-DOF arm under gravity conserves kinetic + potential energy: RK4 at
// h = 0.5 ms over 5 s, from a bent pose with joint speeds up to 2 rad/s; it falls through a
// ~110 J potential swing and the light wrist (B77 = 0.001 kg m^2) spins up to ~110 rad/s.
// Measured drift 1.0e-7 of the energy scale (|E0| + the potential swing), 1.6e-6 at h = 1 ms
// (the h^4 of RK4); bound 3e-7.
TEST(KdlArm, EnergyConservedByFreeFrictionlessArm) {
  const ts::KdlArm arm(frictionless(arm7_model()));
  VectorXd q(7), qd(7);
  q << 0.3, 0.8, -0.4, -1.2, 0.5, 0.9, -0.3;
  qd << 0.5, -0.5, 0.8, 0.3, -1.0, 1.0, 2.0;
  const VectorXd tau = VectorXd::Zero(7);
  const double E0 = arm.energy(q, qd);
  double worst = 0, Umin = 1e300, Umax = -1e300, vmax = 0;
  for (int k = 0; k < 10000; ++k) {
    arm.rk4_step(q, qd, tau, 5e-4);
    worst = std::max(worst, std::fabs(arm.energy(q, qd) - E0));
    const double U = arm.potential_energy(q);
    Umin = std::min(Umin, U);
    Umax = std::max(Umax, U);
    vmax = std::max(vmax, qd.cwiseAbs().maxCoeff());
  }
  const double scale = std::fabs(E0) + (Umax - Umin);
  measured("arm7 free fall 5 s: potential swing [J]", Umax - Umin);
  measured("arm7 free fall 5 s: max joint speed [rad/s]", vmax);
  measured("arm7 free fall 5 s, RK4 h = 0.5 ms: max|E - E0| [J]", worst);
  measured("arm7 free fall 5 s, RK4 h = 0.5 ms: max|E - E0| / scale", worst / scale);
  EXPECT_GT(Umax - Umin, 10.0);  // it fell a long way
  EXPECT_LT(worst / scale, 3e-7) << worst;
}

// With the file's viscous friction (0.5 N m s/rad per joint) the energy decreases: dE/dt =
// -qd' F qd <= 0 sample to sample (to the integrator's 1e-9 J), and by the dissipated integral.
TEST(KdlArm, FrictionDissipates) {
  const ts::KdlArm arm(arm7_model());
  VectorXd q(7), qd(7);
  q << 0.3, 0.8, -0.4, -1.2, 0.5, 0.9, -0.3;
  qd << 0.5, -0.5, 0.8, 0.3, -1.0, 1.0, 2.0;
  const VectorXd tau = VectorXd::Zero(7);
  const double h = 1e-3;
  double E = arm.energy(q, qd);
  const double E0 = E;
  double dissipated = 0, worst_rise = 0, worst_balance = 0;
  VectorXd f(7);
  for (int k = 0; k < 5000; ++k) {
    arm.friction_torque(qd, f);
    const double P0 = qd.dot(f);
    arm.rk4_step(q, qd, tau, h);
    arm.friction_torque(qd, f);
    const double step_loss = 0.5 * h * (P0 + qd.dot(f));  // trapezoid of qd' F qd
    dissipated += step_loss;
    const double E1 = arm.energy(q, qd);
    worst_rise = std::max(worst_rise, E1 - E);
    E = E1;
    worst_balance = std::max(worst_balance, std::fabs(E0 - E - dissipated));
  }
  measured("arm7 with friction 5 s: energy dissipated [J]", E0 - E);
  measured("arm7 with friction 5 s: max|E0 - E - int qd'F qd| [J]", worst_balance);
  EXPECT_LT(worst_rise, 1e-9);
  EXPECT_GT(E0 - E, 1.0);
  EXPECT_LT(worst_balance, 1e-3 * (E0 - E));
}

// The momentum observer of lib/control (6.5) on the KDL model, with the Christoffel C,
// recovers a constant external torque while the arm tracks 0.5 Hz sines under computed torque
// (T = 1 ms, K = 50/s). Its residual error is the sampling's ~T/2 |d beta/dt| (measured 0.04 N m
// on tau_ext up to 4 N m); the same observer given C = 0 misses C' qd (error > 5x larger).
TEST(KdlArm, MomentumObserverWithChristoffelCoriolis) {
  const ts::ArmModel m = frictionless(arm7_model());
  const ts::KdlArm plant(m);
  const ts::KdlRobotModel<7, 3> model(m);
  using V = Eigen::Matrix<double, 7, 1>;
  using M7 = Eigen::Matrix<double, 7, 7>;
  teletune::control::MomentumObserverConfig<7> oc;
  oc.gains = V::Constant(50.0);
  oc.dt = 0.001;
  teletune::control::MomentumObserver<7> obs(oc), obs_no_c(oc);
  V tau_ext;
  tau_ext << 4.0, -3.0, 2.0, -2.0, 1.0, 0.5, -0.3;
  V center, amp;
  center << 0.2, 0.6, -0.3, -1.2, 0.4, 0.8, 0.0;
  amp << 0.5, 0.3, 0.5, 0.4, 0.6, 0.5, 0.8;
  VectorXd q = center, qd = VectorXd::Zero(7);
  double worst = 0, worst_no_c = 0, worst_cqd = 0;
  const double w = 2 * M_PI * 0.5;
  for (int k = 0; k <= 3000; ++k) {
    const double t = k * oc.dt;
    const V qv = q, qdv = qd;
    const V qr = center + amp * std::sin(w * t), qdr = amp * (w * std::cos(w * t)),
            qddr = amp * (-w * w * std::sin(w * t));
    const V v = qddr + 40.0 * (qdr - qdv) + 400.0 * (qr - qv), zero = V::Zero();
    V tau;
    teletune::control::inverse_dynamics(model, qv, qdv, v, zero, tau);
    M7 B, C;
    V g;
    model.inertia(qv, B);
    model.coriolis(qv, qdv, C);
    model.gravity(qv, g);
    obs.step(B, C, qdv, tau, g, zero);
    obs_no_c.step(B, M7::Zero(), qdv, tau, g, zero);
    if (t > 1.0) {
      worst = std::max(worst, (obs.residual() - tau_ext).cwiseAbs().maxCoeff());
      worst_no_c = std::max(worst_no_c, (obs_no_c.residual() - tau_ext).cwiseAbs().maxCoeff());
    }
    worst_cqd = std::max(worst_cqd, qdv.cwiseAbs().maxCoeff());
    const VectorXd applied = tau + tau_ext;
    for (int s = 0; s < 5; ++s) plant.rk4_step(q, qd, applied, oc.dt / 5);
  }
  measured("arm7 momentum observer (K = 50/s, T = 1 ms): max|r - tau_ext| after 1 s [N m]", worst);
  measured("arm7 momentum observer with C = 0: max|r - tau_ext| after 1 s [N m]", worst_no_c);
  EXPECT_GT(worst_cqd, 1.0);  // it moved
  EXPECT_LT(worst, 0.06);
  EXPECT_GT(worst_no_c, 5.0 * worst);
}

// ------------------------------------------------------------------------------- model files

namespace {

std::string planar_text(const std::string& link0_extra = "", const std::string& top_extra = "") {
  return R"({"format": "teletune-arm", "version": 1, "gravity": [0, -9.81, 0],)" + top_extra + R"(
  "links": [
    {"joint": "revolute", "axis": "z", "frame": {"translation": [2, 0, 0]}, "mass": 5, "com": [1, 0, 0],
     "inertia": {"ixx": 0.05, "iyy": 1.5, "izz": 1.5})" +
         link0_extra + R"(},
    {"joint": "revolute", "axis": "z", "frame": {"translation": [2, 0, 0]}, "mass": 3, "com": [1, 0, 0],
     "inertia": {"ixx": 0.05, "iyy": 1.0, "izz": 1.0}}]})";
}

// The InputError of a document, or a failure.
teletune::InputError error_of(const std::string& text) {
  try {
    ts::arm_model_from_json(teletune::parse_json_text(text, "bad.json"), "bad.json");
  } catch (const teletune::InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return teletune::InputError({"none"}, "none");
}

void expect_error(const std::string& text, const std::string& path, const std::string& words) {
  const teletune::InputError e = error_of(text);
  EXPECT_EQ(e.where().json_path, path) << e.what();
  EXPECT_EQ(e.where().file, "bad.json");
  EXPECT_EQ(e.code(), teletune::ExitCode::kBadInput);
  EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return s.replace(p, from.size(), to);
}

}  // namespace

TEST(KdlArmModelFile, ExamplesLoadAndRoundTrip) {
  for (const char* f : {"planar2_table51.json", "arm7.json"}) {
    const ts::ArmModel m = ts::load_arm_model(kArms + f);
    const ts::ArmModel back = ts::arm_model_from_json(ts::arm_model_to_json(m), "round-trip");
    ASSERT_EQ(back.links.size(), m.links.size());
    EXPECT_EQ(back.name, m.name);
    EXPECT_EQ(back.gravity, m.gravity);
    EXPECT_EQ(back.base.translation, m.base.translation);
    for (std::size_t i = 0; i < m.links.size(); ++i) {
      EXPECT_EQ(back.links[i].mass, m.links[i].mass);
      EXPECT_EQ(back.links[i].com, m.links[i].com);
      EXPECT_EQ(back.links[i].inertia, m.links[i].inertia);
      EXPECT_EQ(back.links[i].frame.rpy, m.links[i].frame.rpy);
      EXPECT_EQ(back.links[i].friction, m.links[i].friction);
    }
  }
  EXPECT_EQ(ts::load_arm_model(kArms + "arm7.json").links.size(), 7u);
  EXPECT_NO_THROW(ts::arm_model_from_json(teletune::parse_json_text(planar_text(), "ok.json"), "ok.json"));
}

TEST(KdlArmModelFile, BadFilesNameTheJsonPath) {
  expect_error(planar_text("", R"( "gravty": [0, 0, -9.81],)"), "/gravty", "unknown key");
  expect_error(planar_text(R"(, "mas": 5)"), "/links/0/mas", "unknown key");
  expect_error(replace(planar_text(), R"("mass": 3)", R"("mass": -3)"), "/links/1/mass", "> 0");
  expect_error(replace(planar_text(), R"("mass": 5)", R"("mass": 0)"), "/links/0/mass", "> 0");
  expect_error(replace(planar_text(), R"("ixx": 0.05, "iyy": 1.5)", R"("ixx": -0.05, "iyy": 1.5)"),
               "/links/0/inertia", "not positive definite");
  expect_error(replace(planar_text(), R"("izz": 1.5})", R"("izz": 1.5, "ixy": 2})"), "/links/0/inertia",
               "not positive definite");
  expect_error(replace(planar_text(), R"("ixx": 0.05, "iyy": 1.5, "izz": 1.5)", R"("ixx": 0.05, "iyy": 0.1, "izz": 1.5)"),
               "/links/0/inertia", "triangle inequality");
  expect_error(replace(planar_text(), R"("inertia": {"ixx": 0.05, "iyy": 1.5)", R"("inertia": {"ixx": 0.05, "iyy": 1.5, "iz": 1)"),
               "/links/0/inertia/iz", "unknown key");
  expect_error(replace(planar_text(), R"("axis": "z")", R"("axis": "w")"), "/links/0/axis", "expected x, y or z");
  expect_error(replace(planar_text(), R"("axis": "z")", R"("axis": 2)"), "/links/0/axis", "expected a string");
  expect_error(replace(planar_text(), R"("joint": "revolute")", R"("joint": "spherical")"), "/links/0/joint",
               "revolute or prismatic");
  expect_error(replace(planar_text(), R"("com": [1, 0, 0])", R"("com": [1, 0])"), "/links/0/com", "3 numbers");
  expect_error(replace(planar_text(), R"("frame": {"translation": [2, 0, 0]})", R"("frame": {"rpy": [0, 0, 0]})"),
               "/links/0/frame/translation", "missing required key");
  expect_error(planar_text(R"(, "friction": -1)"), "/links/0/friction", ">= 0");
  expect_error(R"({"gravity": [0, 0, -9.81], "links": []})", "/links", "at least one link");
  expect_error(R"({"links": []})", "/gravity", "missing required key");
  expect_error(replace(planar_text(), R"("teletune-arm")", R"("teletune-scenario")"), "/format", "teletune-arm");
  expect_error(replace(planar_text(), R"("version": 1)", R"("version": 2)"), "/version", "unsupported version");
  // a missing file is an input error too (exit 3)
  EXPECT_THROW(ts::load_arm_model(kArms + "no_such_arm.json"), teletune::Error);
}

TEST(KdlArmModelFile, ProgrammaticModelsAreValidated) {
  ts::ArmModel m = planar_model();
  m.links[1].mass = -1;
  try {
    ts::KdlArm arm(m);
    ADD_FAILURE() << "accepted a negative mass";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("links[1].mass"), std::string::npos) << e.what();
  }
  m = planar_model();
  m.links[0].inertia(0, 1) = 0.3;  // not symmetric
  EXPECT_THROW(ts::KdlArm{m}, std::invalid_argument);
  m = planar_model();
  m.links.clear();
  EXPECT_THROW(ts::KdlArm{m}, std::invalid_argument);
  EXPECT_THROW(ts::scaled_inertial(planar_model(), 0.0), std::invalid_argument);
  // scaling the inertial parameters scales B and g
  const ts::KdlArm a(planar_model()), b(ts::scaled_inertial(planar_model(), 0.8));
  const Eigen::Vector2d q(0.3, -1.1);
  Eigen::Matrix2d Ba, Bb;
  Eigen::Vector2d ga, gb;
  a.inertia(q, Ba);
  b.inertia(q, Bb);
  a.gravity(q, ga);
  b.gravity(q, gb);
  EXPECT_LT((0.8 * Ba - Bb).norm(), 1e-12);
  EXPECT_LT((0.8 * ga - gb).norm(), 1e-12);
  // copies are independent and equal
  ts::KdlArm c = a;
  Eigen::Matrix2d Bc;
  c.inertia(q, Bc);
  EXPECT_EQ(Bc, Ba);
}

// ------------------------------------------------------------------------ real-time safety

// Every KdlArm method and every RobotModel override allocates nothing once constructed.
TEST(KdlArm, MethodsDoNotAllocate) {
#if !TELETUNE_RT_ALLOC_HOOKS
  GTEST_SKIP() << "malloc is owned by the sanitizer runtime";
#else
  const ts::KdlArm arm(arm7_model());
  const ts::KdlRobotModel<7, 3> model(arm7_model());
  using V = Eigen::Matrix<double, 7, 1>;
  using M7 = Eigen::Matrix<double, 7, 7>;
  VectorXd q = VectorXd::Constant(7, 0.2), qd = VectorXd::Constant(7, 0.1), tau = VectorXd::Constant(7, 1.0),
           out(7);
  MatrixXd B(7, 7), C(7, 7), J(6, 7);
  Eigen::Matrix<double, 6, 1> jd;
  Eigen::Vector3d x, c;
  Eigen::Matrix3d R;
  V qv = V::Constant(0.2), qdv = V::Constant(0.1), vv, nv, tv;
  M7 Bv, Cv;
  Eigen::Matrix<double, 3, 7> Jv;
  Eigen::Vector3d xv, jdv;
  double sink = 0;
  // the counter works
  long probe_count = 0;
  void* volatile probe = nullptr;
  {
    rt_alloc::Scope scope;
    probe = std::malloc(16);
    probe_count = scope.count();
  }
  std::free(probe);
  ASSERT_EQ(probe_count, 1);
  auto allocations = [&](const char* what, const auto& call) {
    call();  // warm-up
    long n = 0;
    {
      rt_alloc::Scope scope;
      for (int i = 0; i < 5; ++i) call();
      n = scope.count();
    }
    EXPECT_EQ(n, 0) << what;
  };
  allocations("inertia", [&] { arm.inertia(q, B); });
  allocations("coriolis_qd", [&] { arm.coriolis_qd(q, qd, out); });
  allocations("coriolis_matrix", [&] { arm.coriolis_matrix(q, qd, C); });
  allocations("gravity", [&] { arm.gravity(q, out); });
  allocations("nonlinear_terms", [&] { arm.nonlinear_terms(q, qd, out); });
  allocations("friction_torque", [&] { arm.friction_torque(qd, out); });
  allocations("inverse_dynamics", [&] { arm.inverse_dynamics(q, qd, tau, out); });
  allocations("forward_dynamics", [&] { arm.forward_dynamics(q, qd, tau, out); });
  allocations("rk4_step", [&] { arm.rk4_step(q, qd, tau, 1e-4); });
  allocations("tool_position", [&] { arm.tool_position(q, x); });
  allocations("tool_pose", [&] { arm.tool_pose(q, x, R); });
  allocations("jacobian", [&] { arm.jacobian(q, J); });
  allocations("jacobian_dot_qd", [&] { arm.jacobian_dot_qd(q, qd, jd); });
  allocations("link_com", [&] { arm.link_com(q, 3, c); });
  allocations("energy", [&] { sink += arm.energy(q, qd) + arm.kinetic_energy(q, qd) + arm.potential_energy(q); });
  allocations("RobotModel::inertia", [&] { model.inertia(qv, Bv); });
  allocations("RobotModel::coriolis", [&] { model.coriolis(qv, qdv, Cv); });
  allocations("RobotModel::gravity", [&] { model.gravity(qv, vv); });
  allocations("RobotModel::forward_kinematics", [&] { model.forward_kinematics(qv, xv); });
  allocations("RobotModel::jacobian", [&] { model.jacobian(qv, Jv); });
  allocations("RobotModel::jacobian_dot_qd", [&] { model.jacobian_dot_qd(qv, qdv, jdv); });
  allocations("RobotModel::nonlinear_terms", [&] { model.nonlinear_terms(qv, qdv, nv); });
  allocations("control::inverse_dynamics", [&] { teletune::control::inverse_dynamics(model, qv, qdv, vv, nv, tv); });
  EXPECT_TRUE(std::isfinite(sink));
#endif
}

// ------------------------------------------------------------------------------ simulation

namespace {
ts::JointReference arm7_sine() {
  VectorXd center(7), amp(7);
  center << 0.2, 0.6, -0.3, -1.2, 0.4, 0.8, 0.0;
  amp << 0.5, 0.3, 0.5, 0.4, 0.6, 0.5, 0.8;
  return ts::sine_reference(center, amp, 0.5);
}
}  // namespace

// Frictionless plant and model (the sampling alone), T = 4 ms, RK4 at T/10, 0.5 Hz sines of
// 0.3-0.8 rad on every joint. Computed torque (kp = 400, kd = 40) with the exact model tracks to
// the zero-order hold's O(T) lag; with masses and inertias underestimated by 20 % (thesis 5.5,
// "n underestimated by 20 %") the PD loop alone leaves a bounded error ~30x larger; the joint
// SMC of 5.1 (Bbar = 1, Cbar = 10, gbar = 25, K = 20, ISMC) rejects it (the thesis's claim).
TEST(KdlArmSimulation, TracksWithExactAndMisestimatedModels) {
  const ts::ArmModel m = frictionless(arm7_model());
  const ts::KdlArm plant(m), exact(m), wrong(ts::scaled_inertial(m, 0.8));
  ts::ArmSimOptions o;
  o.duration = 4.0;
  const ts::ArmSimResult r_exact = ts::simulate_arm(plant, exact, arm7_sine(), o);
  const ts::ArmSimResult r_wrong = ts::simulate_arm(plant, wrong, arm7_sine(), o);
  o.controller = ts::ArmControllerKind::kJointSmc;
  const ts::ArmSimResult s_exact = ts::simulate_arm(plant, exact, arm7_sine(), o);
  const ts::ArmSimResult s_wrong = ts::simulate_arm(plant, wrong, arm7_sine(), o);
  measured("arm7 frictionless T = 4 ms, computed torque, exact model: max error [rad]", r_exact.max_error);
  measured("arm7 frictionless T = 4 ms, computed torque, 0.8 model: max error [rad]", r_wrong.max_error);
  measured("arm7 frictionless T = 4 ms, joint SMC, exact model: max error [rad]", s_exact.max_error);
  measured("arm7 frictionless T = 4 ms, joint SMC, 0.8 model: max error [rad]", s_wrong.max_error);
  measured("arm7 frictionless T = 4 ms, computed torque, exact: max torque [N m]", r_exact.max_torque);
  for (const auto* r : {&r_exact, &r_wrong, &s_exact, &s_wrong}) EXPECT_FALSE(r->diverged);
  EXPECT_LT(r_exact.max_error, 2e-3);
  EXPECT_LT(r_wrong.max_error, 0.06);
  EXPECT_GT(r_wrong.max_error, 5.0 * r_exact.max_error);
  EXPECT_LT(s_exact.max_error, 5e-4);
  EXPECT_LT(s_wrong.max_error, 5e-3);
  EXPECT_LT(s_wrong.max_error, r_wrong.max_error / 5.0);
  // trace layout: one row per sample, t = k T
  const ts::Trace& tr = r_exact.trace;
  EXPECT_EQ(tr.rows(), 1001u);
  for (const char* col : {"t", "q1", "q7", "q_ref7", "e3", "qd5", "tau7", "x", "y", "z", "E"}) EXPECT_TRUE(tr.has(col)) << col;
  EXPECT_FALSE(tr.has("sigma1"));
  EXPECT_TRUE(s_exact.trace.has("sigma7"));
  EXPECT_NEAR(tr["t"].back(), 4.0, 1e-12);
  EXPECT_NEAR(tr["e3"][500], tr["q_ref3"][500] - tr["q3"][500], 0.0);
}

// With the file's friction (0.5 N m s/rad on every joint) the wrist is the hard joint, as the
// thesis notes for its own arm (appendix B: high friction, small inertia): joint 7's friction
// pole f/B77 = 500 rad/s is faster than the 4 ms loop, and the compensation F qd(t_k) held over
// the sample misses f (qd(t) - qd(t_k)) ~ f qdd T/2, an acceleration error of f T/(2 B77) = 100 %
// of qdd at T = 4 ms (25 % at 1 ms). Computed torque: joint 7 error ~ (f T/(2 B77)) |qdd_ref7| / kp
// = 5e-3 rad at T = 1 ms; the joint SMC rejects it at T = 4 ms, even with the 0.8 model.
TEST(KdlArmSimulation, WristFrictionAndSampleTime) {
  const ts::KdlArm plant(arm7_model()), exact(arm7_model()), wrong(ts::scaled_inertial(arm7_model(), 0.8));
  ts::ArmSimOptions o;
  o.duration = 4.0;
  const ts::ArmSimResult ct4 = ts::simulate_arm(plant, exact, arm7_sine(), o);
  o.controller = ts::ArmControllerKind::kJointSmc;
  const ts::ArmSimResult smc4 = ts::simulate_arm(plant, wrong, arm7_sine(), o);
  o.controller = ts::ArmControllerKind::kComputedTorque;
  o.T = 0.001;
  o.substeps = 4;
  const ts::ArmSimResult ct1 = ts::simulate_arm(plant, exact, arm7_sine(), o);
  auto max_abs = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m = std::max(m, std::fabs(x));
    return m;
  };
  const double qdd7 = 0.8 * std::pow(2 * M_PI * 0.5, 2);  // |qdd_ref7| peak
  const double predicted1 = (0.5 * 0.001 / (2 * 0.001)) * qdd7 / 400.0;
  measured("arm7 friction, computed torque exact, T = 4 ms: max error joint 7 [rad]", max_abs(ct4.trace["e7"]));
  measured("arm7 friction, computed torque exact, T = 1 ms: max error joint 7 [rad]", max_abs(ct1.trace["e7"]));
  measured("arm7 friction, computed torque exact, T = 1 ms: predicted joint 7 [rad]", predicted1);
  measured("arm7 friction, computed torque exact, T = 1 ms: max error joints 1-6 [rad]",
           std::max({max_abs(ct1.trace["e1"]), max_abs(ct1.trace["e2"]), max_abs(ct1.trace["e3"]),
                     max_abs(ct1.trace["e4"]), max_abs(ct1.trace["e5"]), max_abs(ct1.trace["e6"])}));
  measured("arm7 friction, joint SMC 0.8 model, T = 4 ms: max error [rad]", smc4.max_error);
  EXPECT_GT(max_abs(ct4.trace["e7"]), 3.0 * max_abs(ct1.trace["e7"]));  // ~ linear in T
  EXPECT_NEAR(max_abs(ct1.trace["e7"]), predicted1, 0.3 * predicted1);
  for (const char* e : {"e1", "e2", "e3", "e4", "e5", "e6"}) EXPECT_LT(max_abs(ct1.trace[e]), 1e-3) << e;
  EXPECT_LT(smc4.max_error, 5e-3);
}

// The planar Table 5.1 arm: a quintic move with the estimated arm of Table 5.1 as the model
// (m1 = 4, m2 = 4, I1 = 1, I2 = 0.7 against the real 5, 3, 1.5, 1 with friction 18).
TEST(KdlArmSimulation, PlanarQuinticMoveWithTable51Estimate) {
  const ts::ArmModel real = planar_model();
  ts::ArmModel est = real;
  est.links[0].mass = 4;
  est.links[1].mass = 4;
  est.links[0].inertia.diagonal() << 0.05, 1.0, 1.0;
  est.links[1].inertia.diagonal() << 0.05, 0.7, 0.7;
  for (auto& l : est.links) l.friction = 0;
  const ts::KdlArm plant(real), model(est);
  const ts::JointReference ref = ts::quintic_reference(Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.0, -0.8), 2.0);
  ts::ArmSimOptions o;
  o.duration = 3.0;
  o.controller = ts::ArmControllerKind::kJointSmc;
  o.smc_K = 20;
  const ts::ArmSimResult r = ts::simulate_arm(plant, model, ref, o);
  measured("planar2 joint SMC quintic move, Table 5.1 estimate: max error [rad]", r.max_error);
  EXPECT_FALSE(r.diverged);
  EXPECT_LT(r.max_error, 0.05);
  const auto& q1 = r.trace["q1"];
  const auto& q2 = r.trace["q2"];
  EXPECT_NEAR(q1.back(), 1.0, 0.01);
  EXPECT_NEAR(q2.back(), -0.8, 0.01);
}

TEST(KdlArmSimulation, RejectsBadInput) {
  const ts::KdlArm a(planar_model()), b(arm7_model());
  const ts::JointReference ref2 = ts::sine_reference(Eigen::Vector2d::Zero(), Eigen::Vector2d::Ones(), 1.0);
  EXPECT_THROW(ts::simulate_arm(a, b, ref2), std::invalid_argument);  // plant/model sizes
  EXPECT_THROW(ts::simulate_arm(b, b, ref2), std::invalid_argument);  // reference size
  ts::ArmSimOptions o;
  o.T = 0;
  EXPECT_THROW(ts::simulate_arm(a, a, ref2, o), std::invalid_argument);
  o = {};
  o.substeps = 0;
  EXPECT_THROW(ts::simulate_arm(a, a, ref2, o), std::invalid_argument);
  o = {};
  o.q0 = VectorXd::Zero(3);
  EXPECT_THROW(ts::simulate_arm(a, a, ref2, o), std::invalid_argument);
  ts::ArmControllerKind k;
  EXPECT_TRUE(ts::arm_controller_from_string("joint_smc", k));
  EXPECT_EQ(k, ts::ArmControllerKind::kJointSmc);
  EXPECT_STREQ(ts::to_string(ts::ArmControllerKind::kComputedTorque), "computed_torque");
  EXPECT_FALSE(ts::arm_controller_from_string("pid", k));
}
