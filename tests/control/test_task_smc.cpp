// Operational-space SMC (5.11)-(5.30) on a 2-DOF planar arm (Siciliano et al. dynamics, not the
// printed C of (5.31)) and a 3-DOF planar arm redundant for the 2-D position task.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "teletune/control/task_smc.hpp"

using namespace teletune::control;

namespace {

struct Arm2Params {  // Table 5.1
  double a1 = 2, a2 = 2, l1 = 1, l2 = 1, m1 = 5, m2 = 3, I1 = 1.5, I2 = 1, grav = 9.81, fric = 0;
};

// 2-link planar arm, Siciliano et al. (Robotics, 2009, sec. 7.3.2):
// B11 = I1 + m1 l1^2 + I2 + m2 (a1^2 + l2^2 + 2 a1 l2 c2), B12 = I2 + m2 (l2^2 + a1 l2 c2),
// B22 = I2 + m2 l2^2; h = -m2 a1 l2 s2, C = [h qd2, h (qd1 + qd2); -h qd1, 0].
class Arm2 : public RobotModel<2, 2> {
 public:
  explicit Arm2(Arm2Params p = {}) : p_(p) {}
  void inertia(const JointVector& q, JointMatrix& B) const noexcept override {
    const double c2 = std::cos(q(1));
    B(0, 0) = p_.I1 + p_.m1 * p_.l1 * p_.l1 + p_.I2 + p_.m2 * (p_.a1 * p_.a1 + p_.l2 * p_.l2 + 2 * p_.a1 * p_.l2 * c2);
    B(0, 1) = B(1, 0) = p_.I2 + p_.m2 * (p_.l2 * p_.l2 + p_.a1 * p_.l2 * c2);
    B(1, 1) = p_.I2 + p_.m2 * p_.l2 * p_.l2;
  }
  void coriolis(const JointVector& q, const JointVector& qd, JointMatrix& C) const noexcept override {
    const double h = -p_.m2 * p_.a1 * p_.l2 * std::sin(q(1));
    C << h * qd(1) + p_.fric, h * (qd(0) + qd(1)), -h * qd(0), p_.fric;
  }
  void gravity(const JointVector& q, JointVector& g) const noexcept override {
    const double c1 = std::cos(q(0)), c12 = std::cos(q(0) + q(1));
    g << (p_.m1 * p_.l1 + p_.m2 * p_.a1) * p_.grav * c1 + p_.m2 * p_.l2 * p_.grav * c12, p_.m2 * p_.l2 * p_.grav * c12;
  }
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override {
    x << p_.a1 * std::cos(q(0)) + p_.a2 * std::cos(q(0) + q(1)), p_.a1 * std::sin(q(0)) + p_.a2 * std::sin(q(0) + q(1));
  }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override {  // (5.33)
    const double s1 = std::sin(q(0)), c1 = std::cos(q(0)), s12 = std::sin(q(0) + q(1)), c12 = std::cos(q(0) + q(1));
    J << -p_.a1 * s1 - p_.a2 * s12, -p_.a2 * s12, p_.a1 * c1 + p_.a2 * c12, p_.a2 * c12;
  }
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& r) const noexcept override {
    const double w1 = qd(0), w12 = qd(0) + qd(1);
    r << -p_.a1 * std::cos(q(0)) * w1 * w1 - p_.a2 * std::cos(q(0) + q(1)) * w12 * w12,
        -p_.a1 * std::sin(q(0)) * w1 * w1 - p_.a2 * std::sin(q(0) + q(1)) * w12 * w12;
  }

 private:
  Arm2Params p_;
};

// 3-link planar arm (links of 1 m), kinematics only (unit inertia): used through (5.2).
class Arm3 : public RobotModel<3, 2> {
 public:
  void inertia(const JointVector&, JointMatrix& B) const noexcept override { B.setIdentity(); }
  void coriolis(const JointVector&, const JointVector&, JointMatrix& C) const noexcept override { C.setZero(); }
  void gravity(const JointVector&, JointVector& g) const noexcept override { g.setZero(); }
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override {
    double ph = 0.0;
    x.setZero();
    for (int i = 0; i < 3; ++i) {
      ph += q(i);
      x(0) += std::cos(ph);
      x(1) += std::sin(ph);
    }
  }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override {
    J.setZero();
    double ph = 0.0;
    for (int i = 0; i < 3; ++i) {
      ph += q(i);
      for (int j = 0; j <= i; ++j) {
        J(0, j) -= std::sin(ph);
        J(1, j) += std::cos(ph);
      }
    }
  }
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& r) const noexcept override {
    r.setZero();
    double ph = 0.0, w = 0.0;
    for (int i = 0; i < 3; ++i) {
      ph += q(i);
      w += qd(i);
      r(0) -= std::cos(ph) * w * w;
      r(1) -= std::sin(ph) * w * w;
    }
  }
};

template <class Model>
void check_model_derivatives(const Model& m, unsigned seed) {
  using JV = typename Model::JointVector;
  using TV = typename Model::TaskVector;
  using Jac = typename Model::Jacobian;
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    JV q, qd;
    for (int i = 0; i < q.size(); ++i) q(i) = N(rng), qd(i) = N(rng);
    const double h = 1e-6;
    Jac J, Jp, Jm;
    m.jacobian(q, J);
    TV xp, xm, Jdqd;
    for (int j = 0; j < q.size(); ++j) {  // J = dT/dq
      JV dq = JV::Zero();
      dq(j) = h;
      m.forward_kinematics(q + dq, xp);
      m.forward_kinematics(q - dq, xm);
      EXPECT_LT(((xp - xm) / (2 * h) - J.col(j)).norm(), 1e-7);
    }
    m.jacobian(q + h * qd, Jp);
    m.jacobian(q - h * qd, Jm);
    m.jacobian_dot_qd(q, qd, Jdqd);
    EXPECT_LT(((Jp - Jm) / (2 * h) * qd - Jdqd).norm(), 1e-6);
  }
}

}  // namespace

TEST(TaskSmc, TestModelsAreConsistent) {
  Arm2 arm;
  check_model_derivatives(arm, 1);
  check_model_derivatives(Arm3{}, 2);
  // Bdot - 2C skew-symmetric (Siciliano's C), which the printed (5.31) C does not satisfy
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector2d q(N(rng), N(rng)), qd(N(rng), N(rng));
    Eigen::Matrix2d Bp, Bm, C;
    const double h = 1e-6;
    arm.inertia(q + h * qd, Bp);
    arm.inertia(q - h * qd, Bm);
    arm.coriolis(q, qd, C);
    const Eigen::Matrix2d Nm = (Bp - Bm) / (2 * h) - 2 * C;
    EXPECT_LT((Nm + Nm.transpose()).norm(), 1e-6);
  }
}

TEST(TaskSmc, ConfigValidation) {
  Arm3 arm;
  TaskSmcConfig<3, 2> c;
  c.mode = EquivalentControl::kInverse;  // not square
  EXPECT_THROW((TaskSmc<3, 2>{c, arm}), std::invalid_argument);
  c = TaskSmcConfig<3, 2>{};
  c.Mbar(0) = 0.0;
  EXPECT_THROW((TaskSmc<3, 2>{c, arm}), std::invalid_argument);
}

TEST(TaskSmc, EquivalentControlReproducesTaskImpedance) {
  // 5.4.1: x* = [2, -2], theta0 = [-0.5, 1], Mbar = I, Dbar = 4 I, Kbar = 4 I (5.37), nominal
  // plant qdd = v (exact ZOH double integrator). Ideal: x~(t) = (x~0 + 2 x~0 t) e^{-2t}.
  Arm2 arm;
  for (EquivalentControl mode : {EquivalentControl::kInverse, EquivalentControl::kPseudoInverse, EquivalentControl::kQp}) {
    TaskSmcConfig<2, 2> c;
    c.T = 0.001;
    c.mode = mode;
    c.K.setConstant(5.0);
    c.phi = 0.05;
    c.qp.eps = 1e-9;
    TaskSmc<2, 2> smc(c, arm);
    Eigen::Vector2d q(-0.5, 1.0), qd(0, 0), v, x0, x;
    arm.forward_kinematics(q, x0);
    TaskSmcInput<2, 2> in;
    in.x_d << 2.0, -2.0;
    const Eigen::Vector2d xt0 = x0 - in.x_d;
    double worst = 0.0, worst_sigma = 0.0;
    for (int k = 0; k < 4000; ++k) {
      in.q = q;
      in.qd = qd;
      ASSERT_EQ(smc.step(in, v), StepStatus::kOk);
      worst_sigma = std::max(worst_sigma, smc.sigma().cwiseAbs().maxCoeff());
      q += c.T * qd + 0.5 * c.T * c.T * v;
      qd += c.T * v;
      const double t = (k + 1) * c.T;
      arm.forward_kinematics(q, x);
      const Eigen::Vector2d ideal = in.x_d + (xt0 + 2.0 * xt0 * t) * std::exp(-2.0 * t);
      worst = std::max(worst, (x - ideal).norm());
    }
    std::printf("[task_smc] mode %d: max |x - x_ideal| = %.2e m, max |sigma_op| = %.2e\n", static_cast<int>(mode), worst,
                worst_sigma);
    EXPECT_LT(worst, 5e-3);  // O(T) on a 3.6 m motion
    EXPECT_LT(worst_sigma, 0.02);
    // still converging at t = 4 s as the ideal response does: |x~| = 9 e^-8 |x~0|
    EXPECT_NEAR((x - in.x_d).norm(), 9.0 * std::exp(-8.0) * xt0.norm(), 1e-3);
  }
}

TEST(TaskSmc, RobustToTable51Uncertainty) {
  // real arm of Table 5.1 with joint friction C_fric = 18 I, inverse dynamics with the estimated
  // parameters; with operational-space SMC the goal is reached, without it there is an offset.
  Arm2Params real;
  real.fric = 18.0;
  Arm2Params est;
  est.m1 = 4;
  est.m2 = 4;
  est.I1 = 1;
  est.I2 = 0.7;
  Arm2 arm_real(real), arm_est(est);
  Eigen::Vector2d final_without, final_with;
  for (int with_smc = 0; with_smc < 2; ++with_smc) {
    TaskSmcConfig<2, 2> c;
    c.T = 0.001;
    c.mode = EquivalentControl::kPseudoInverse;
    c.K.setConstant(with_smc ? 60.0 : 0.0);
    c.phi = 0.2;
    TaskSmc<2, 2> smc(c, arm_est);
    Eigen::Vector2d q(-0.5, 1.0), qd(0, 0), v, tau, x;
    TaskSmcInput<2, 2> in;
    in.x_d << 2.0, -2.0;
    for (int k = 0; k < 10000; ++k) {
      in.q = q;
      in.qd = qd;
      smc.step(in, v);
      inverse_dynamics(arm_est, q, qd, v, Eigen::Vector2d::Zero().eval(), tau);
      // real dynamics, RK4 over the sample with tau held
      auto f = [&](const Eigen::Vector2d& qq, const Eigen::Vector2d& vv) {
        Eigen::Matrix2d B;
        Eigen::Vector2d n;
        arm_real.inertia(qq, B);
        arm_real.nonlinear_terms(qq, vv, n);
        return Eigen::Vector2d(B.ldlt().solve(tau - n));
      };
      const double T = c.T;
      const Eigen::Vector2d k1q = qd, k1v = f(q, qd);
      const Eigen::Vector2d k2q = qd + 0.5 * T * k1v, k2v = f(q + 0.5 * T * k1q, qd + 0.5 * T * k1v);
      const Eigen::Vector2d k3q = qd + 0.5 * T * k2v, k3v = f(q + 0.5 * T * k2q, qd + 0.5 * T * k2v);
      const Eigen::Vector2d k4q = qd + T * k3v, k4v = f(q + T * k3q, qd + T * k3v);
      q += T / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      qd += T / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    arm_real.forward_kinematics(q, x);
    (with_smc ? final_with : final_without) = x;
  }
  std::printf("[task_smc] Table 5.1 arm, final pose without SMC [%.3f, %.3f] (thesis [1.608, -0.977] with its C), "
              "with SMC [%.4f, %.4f]\n",
              final_without(0), final_without(1), final_with(0), final_with(1));
  const Eigen::Vector2d goal(2.0, -2.0);
  EXPECT_GT((final_without - goal).norm(), 0.1);
  EXPECT_LT((final_with - goal).norm(), 0.01);
}

TEST(TaskSmc, NullSpaceSurfaceKeepsSecondaryObjective) {
  // 3-DOF arm, 2-D task (redundant), QP equivalent control (5.25) with a Groenwall equality row
  // (5.41)-(5.42) holding the end-effector orientation phi = q1 + q2 + q3 at phi_p. The plant
  // (5.2) has a joint disturbance eta; sigma_op rejects its task-space part only.
  Arm3 arm;
  const double chi1 = 2.0, chi2 = 3.0, phi_p = 0.3;
  double err_phi[2] = {0, 0}, err_x[2] = {0, 0};
  for (int ns = 0; ns < 2; ++ns) {
    TaskSmcConfig<3, 2> c;
    c.T = 0.001;
    c.mode = EquivalentControl::kQp;
    c.qp.rows = 1;
    c.qp.eps = 1e-6;
    c.K.setConstant(10.0);
    c.phi = 0.05;
    c.null_space_surface = ns == 1;
    TaskSmc<3, 2> smc(c, arm);
    Eigen::Vector3d q(0.2, 0.8, -0.7), qd = Eigen::Vector3d::Zero(), v;
    TaskSmcInput<3, 2> in;
    in.x_d << 1.5, 1.2;
    Eigen::Vector2d x0;
    arm.forward_kinematics(q, x0);
    const Eigen::Vector2d xt0 = x0 - in.x_d;
    const Eigen::RowVector3d Jphi(1.0, 1.0, 1.0);  // phi = q1 + q2 + q3, Jdot_phi = 0
    for (int k = 0; k < 6000; ++k) {
      const double t = k * c.T;
      const double phi = q.sum();
      smc.qp().set_row(0, Jphi, 0.0, 0.0);
      const double bound = gronwall_row_bound(phi, Jphi.dot(qd), 0.0, phi_p, 0.0, 0.0, chi1, chi2);
      smc.qp().set_row(0, Jphi, bound, bound);
      in.q = q;
      in.qd = qd;
      ASSERT_EQ(smc.step(in, v), StepStatus::kOk) << k;
      const Eigen::Vector3d eta = t > 1.0 ? Eigen::Vector3d(1.0, -0.5, 2.0) : Eigen::Vector3d::Zero();
      const Eigen::Vector3d qdd = v + eta;
      q += c.T * qd + 0.5 * c.T * c.T * qdd;
      qd += c.T * qdd;
      if (t > 2.0) {
        Eigen::Vector2d x;
        arm.forward_kinematics(q, x);
        const double tn = t + c.T;
        const Eigen::Vector2d ideal = in.x_d + (xt0 + 2.0 * xt0 * tn) * std::exp(-2.0 * tn);
        err_phi[ns] = std::max(err_phi[ns], std::fabs(q.sum() - phi_p));
        err_x[ns] = std::max(err_x[ns], (x - ideal).norm());
      }
    }
  }
  std::printf("[task_smc] redundant arm after the disturbance: |phi - phi_p| without sigma_0 %.4f rad, with %.5f rad; "
              "|x - x_ideal| %.5f / %.5f m\n",
              err_phi[0], err_phi[1], err_x[0], err_x[1]);
  EXPECT_GT(err_phi[0], 0.05);              // the disturbance drifts the null-space motion
  EXPECT_LT(err_phi[1], 0.1 * err_phi[0]);  // sigma_0 rejects it
  EXPECT_LT(err_x[0], 0.01);                // the task itself is kept by sigma_op in both cases
  EXPECT_LT(err_x[1], 0.01);
}

TEST(TaskSmc, NullSpaceProjectorDimensions) {
  // P = I - J'(J J')^-1 J (M x M) annihilates the task: J P = 0, P^2 = P, rank M - N
  Arm3 arm;
  std::mt19937 rng(4);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector3d q(N(rng), N(rng), N(rng));
    Eigen::Matrix<double, 2, 3> J;
    arm.jacobian(q, J);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - J.transpose() * (J * J.transpose()).inverse() * J;
    EXPECT_LT((J * P).norm(), 1e-9);
    EXPECT_LT((P * P - P).norm(), 1e-9);
    EXPECT_NEAR(P.trace(), 1.0, 1e-9);
  }
}

TEST(TaskSmc, NonFiniteInput) {
  Arm2 arm;
  TaskSmcConfig<2, 2> c;
  TaskSmc<2, 2> smc(c, arm);
  TaskSmcInput<2, 2> in;
  in.q << -0.5, 1.0;
  Eigen::Vector2d v;
  ASSERT_EQ(smc.step(in, v), StepStatus::kOk);
  const Eigen::Vector2d s = smc.sigma();
  in.qd(0) = INFINITY;
  EXPECT_EQ(smc.step(in, v), StepStatus::kNonFiniteInput);
  EXPECT_EQ(v.norm(), 0.0);
  EXPECT_EQ((smc.sigma() - s).norm(), 0.0);
}
