// Sliding-mode MPC (3.69)-(3.70) and the multi-DOF QP equivalent control (5.25).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "teletune/control/smpc.hpp"

using namespace teletune::control;

namespace {

// The master of Table 3.1: real m = 1, b = 2; estimates mhat = 1.2, bhat = 2.6. Inverse dynamics
// f_m = bhat xd - f_h + mhat v turns (3.5) m xdd + b xd = f_m + f_h into
// xdd = (mhat v + (bhat - b) xd) / m (3.21 with zeta = mhat/m, eta = (bhat - b) xd / m).
struct Master {
  double m = 1.0, b = 2.0, mhat = 1.2, bhat = 2.6;
  double x = 0.0, xd = 0.0;
  double acc(double v) const { return (mhat * v + (bhat - b) * xd) / m; }
  void step(double v, double T) {  // exact ZOH update of the linear ODE would be overkill: semi-implicit Euler
    const double a = acc(v);
    xd += T * a;
    x += T * xd;
  }
};

struct SimRun {
  double max_v = 0.0;       // max |v| while the force step is applied
  double max_acc = 0.0;     // max |xdd|
  double max_Sigma = 0.0;
  double t_out = 0.0;       // time with |xdd| > 1.05 m/s^2 [s]
};

SimRun simulate(bool adaptive, bool nominal, bool box_includes_smc = false) {
  SmpcConfig c;
  c.mbar = 1.0;
  c.bbar = 4.0;
  c.kbar = 4.0;
  c.K = 5.0;
  c.phi = 0.01;
  c.T = 0.001;
  c.v_low = -1.0;
  c.v_high = 1.0;
  c.adaptive_reaching = adaptive;
  c.box_includes_smc = box_includes_smc;
  Smpc smpc(c);
  Master p;
  if (nominal) {
    p.mhat = p.m;
    p.bhat = p.b;
  }
  SimRun run;
  for (int k = 0; k < 8000; ++k) {
    const double t = k * c.T;
    const double f_h = t >= 1.0 && t < 5.0 ? 10.0 : 0.0;  // step of the operator force
    SmpcInput in;
    in.e = p.x;
    in.de = p.xd;
    in.f = f_h;  // master: f = f_h - k_f f_e^d, free motion
    SmpcOutput out;
    smpc.step(in, out);
    if (t >= 1.0) {
      run.max_v = std::max(run.max_v, std::fabs(out.v));
      run.max_acc = std::max(run.max_acc, std::fabs(p.acc(out.v)));
      if (std::fabs(p.acc(out.v)) > 1.05) run.t_out += c.T;
    }
    run.max_Sigma = std::max(run.max_Sigma, std::fabs(out.Sigma));
    p.step(out.v, c.T);
  }
  return run;
}

}  // namespace

TEST(Smpc, ConfigValidation) {
  SmpcConfig c;
  EXPECT_NO_THROW(Smpc{c});
  c.mbar = 0.0;
  EXPECT_THROW(Smpc{c}, std::invalid_argument);
  c = SmpcConfig{};
  c.v_low = 2.0;
  c.v_high = 1.0;
  EXPECT_THROW(Smpc{c}, std::invalid_argument);
  c = SmpcConfig{};
  c.phi = -1.0;
  try {
    Smpc s(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("phi"), std::string::npos);
  }
}

TEST(Smpc, NoActiveConstraintEqualsImpedanceLaw) {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  SmpcConfig c;
  c.mbar = 1.3;
  c.bbar = 5.0;
  c.kbar = 20.0;
  c.K = 0.0;
  c.v_low = -1e6;
  c.v_high = 1e6;
  c.rows = 1;
  Smpc smpc(c);
  smpc.set_row(0, 1.0, -1e6, 1e6);
  for (int k = 0; k < 500; ++k) {
    SmpcInput in{N(rng), N(rng), N(rng), 10.0 * N(rng)};
    SmpcOutput out;
    ASSERT_EQ(smpc.step(in, out), StepStatus::kOk);
    // slave form (3.39): v = a_ref + (f - bbar e' - kbar e) / mbar with f = -f_e
    const double v_ref = in.a_ref + (in.f - c.bbar * in.de - c.kbar * in.e) / c.mbar;
    EXPECT_NEAR(out.v_eq, v_ref, 1e-12 * (1 + std::fabs(v_ref)));
    EXPECT_NEAR(out.v, v_ref, 1e-12 * (1 + std::fabs(v_ref)));
  }
}

TEST(Smpc, ClosedLoopNominalTracksImpedanceAndStaysOnSurface) {
  // nominal plant, large box: the response is the impedance m e'' + b e' + k e = f, and the
  // integral sliding variable stays at zero (ISMC, theorem 3.3)
  SmpcConfig c;
  c.T = 0.001;
  c.K = 2.0;
  Smpc smpc(c);
  double x = 0.3, xd = 0.0, xi = 0.3, xid = 0.0, max_S = 0.0, max_dx = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double f = k * c.T > 1.0 ? 2.0 : 0.0;
    SmpcOutput out;
    ASSERT_EQ(smpc.step({x, xd, 0.0, f}, out), StepStatus::kOk);
    max_S = std::max(max_S, std::fabs(out.Sigma));
    xd += c.T * out.v;
    x += c.T * xd;
    const double ai = (f - c.bbar * xid - c.kbar * xi) / c.mbar;  // ideal impedance, same integrator
    xid += c.T * ai;
    xi += c.T * xid;
    max_dx = std::max(max_dx, std::fabs(x - xi));
  }
  EXPECT_LT(max_S, 1e-3);
  EXPECT_LT(max_dx, 1e-3);  // the sliding term reacts to the O(T) discretisation drift of Sigma
  EXPECT_NEAR(x, 0.5, 1e-2);  // static deflection f / k
}

TEST(Smpc, LinearRowAndBoxActive) {
  SmpcConfig c;
  c.K = 0.0;
  c.rows = 1;
  Smpc smpc(c);
  smpc.set_row(0, 2.0, -QpSolver::kInf, 1.0);  // 2 v <= 1
  smpc.set_box(-0.2, 10.0);
  SmpcOutput out;
  EXPECT_EQ(smpc.step({0.0, 0.0, 0.0, 5.0}, out), StepStatus::kSaturated);  // v_imp = 5
  EXPECT_NEAR(out.v_eq, 0.5, 1e-12);
  EXPECT_EQ(smpc.step({0.0, 0.0, 0.0, -5.0}, out), StepStatus::kSaturated);
  EXPECT_NEAR(out.v_eq, -0.2, 1e-12);
  // infeasible rows: the box is kept, status saturated, QP status reported
  smpc.set_row(0, 1.0, 20.0, 30.0);
  EXPECT_EQ(smpc.step({0.0, 0.0, 0.0, 5.0}, out), StepStatus::kSaturated);
  EXPECT_EQ(out.qp, QpStatus::kInfeasible);
  EXPECT_NEAR(out.v_eq, 5.0, 1e-12);
}

TEST(Smpc, AdaptiveReachingRespectsLimitFixedViolatesIt) {
  // Fig. 3.24: step of f_h = 10 N drives v_imp to 10 m/s^2 against a [-1, 1] m/s^2 limit.
  const SimRun fixed = simulate(false, false);
  const SimRun adaptive = simulate(true, false);
  std::printf("[smpc] uncertain plant: max |xdd| fixed %.3f, adaptive %.3f; max |v| fixed %.3f, "
              "adaptive %.3f; max |Sigma| fixed %.3f, adaptive %.4f\n",
              fixed.max_acc, adaptive.max_acc, fixed.max_v, adaptive.max_v, fixed.max_Sigma,
              adaptive.max_Sigma);
  // On the uncertain plant the sliding term makes the real acceleration follow v^eq: with the
  // adaptive reaching function it stays in the [-1, 1] m/s^2 limit (up to the boundary layer's
  // sliding accuracy); with the fixed one the sliding term treats the constraint as a
  // disturbance and undoes it. (The total command v may exceed 1 on the uncertain plant: it is
  // what it takes to reject zeta, eta; on the nominal plant v itself stays in the limit.)
  EXPECT_GT(fixed.max_acc, 1.5);
  EXPECT_GT(fixed.max_v, 1.5);
  // the first samples after a step of v^eq see zeta = mhat/m = 1.2 before the sliding term reacts
  EXPECT_LE(adaptive.max_acc, 1.2 + 1e-9);
  EXPECT_LT(adaptive.t_out, 0.05);
  EXPECT_GT(fixed.t_out, 0.5);
  std::printf("[smpc] time with |xdd| > 1.05: fixed %.3f s, adaptive %.3f s\n", fixed.t_out, adaptive.t_out);
  EXPECT_GT(fixed.max_Sigma, 10 * adaptive.max_Sigma);  // Fig. 3.23: no drift of Sigma
  const SimRun nominal = simulate(true, true);
  EXPECT_LE(nominal.max_v, 1.0 + 1e-3);
  EXPECT_LE(nominal.max_acc, 1.0 + 1e-3);
  // box on the total command (as printed in (3.69)): respected even with the fixed reaching
  const SimRun total = simulate(false, false, true);
  EXPECT_LE(total.max_v, 1.0 + 1e-12);
}

TEST(Smpc, NonFiniteInput) {
  SmpcConfig c;
  Smpc smpc(c);
  SmpcOutput out;
  ASSERT_EQ(smpc.step({0.1, 0.0, 0.0, 1.0}, out), StepStatus::kOk);
  const SmpcOutput ref_next = [&] {
    Smpc copy = smpc;
    SmpcOutput o;
    copy.step({0.1, 0.0, 0.0, 1.0}, o);
    return o;
  }();
  EXPECT_EQ(smpc.step({std::nan(""), 0.0, 0.0, 1.0}, out), StepStatus::kNonFiniteInput);
  EXPECT_EQ(out.v, 0.0);
  EXPECT_EQ(smpc.step({0.1, 0.0, 0.0, INFINITY}, out), StepStatus::kNonFiniteInput);
  EXPECT_EQ(out.v, 0.0);
  smpc.step({0.1, 0.0, 0.0, 1.0}, out);  // state untouched: same as if the bad samples never came
  EXPECT_DOUBLE_EQ(out.v, ref_next.v);
  EXPECT_DOUBLE_EQ(out.sigma, ref_next.sigma);
}

TEST(SmpcQp, SquareRedundantAndConstrained) {
  std::mt19937 rng(11);
  std::normal_distribution<double> N(0.0, 1.0);
  // square: v = A^-1 b (5.22)
  SmpcQpConfig cs;
  cs.eps = 1e-8;  // bias ~ eps / sigma_min^2, rounding ~ 1e-16 / eps
  SmpcQp<3, 3> sq(cs);
  // redundant 2-D task, 3 joints: -> pseudo-inverse (5.24) as eps -> 0
  SmpcQp<3, 2> rd(cs);
  SmpcQpConfig cc;
  cc.rows = 1;
  SmpcQp<3, 2> con(cc);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Matrix3d A3;
    for (int i = 0; i < 9; ++i) A3(i) = N(rng);
    A3 += 2.0 * Eigen::Matrix3d::Identity();
    Eigen::Vector3d b3(N(rng), N(rng), N(rng)), v;
    ASSERT_EQ(sq.solve(A3, b3, v), QpStatus::kOptimal);
    // the QP solves the regularised normal equations exactly ...
    const Eigen::Vector3d v3 = (A3.transpose() * A3 + cs.eps * Eigen::Matrix3d::Identity()).ldlt().solve(A3.transpose() * b3);
    EXPECT_LT((v - v3).norm(), 1e-8 * (1 + v3.norm()) / std::pow(Eigen::JacobiSVD<Eigen::Matrix3d>(A3).singularValues()(2), 2));
    // ... which is (5.22) for a well conditioned A
    if (Eigen::JacobiSVD<Eigen::Matrix3d>(A3).singularValues()(2) > 0.3) {
      EXPECT_LT((v - A3.partialPivLu().solve(b3)).norm(), 1e-6 * (1 + v.norm()));
    }
    Eigen::Matrix<double, 2, 3> A2;
    for (int i = 0; i < 6; ++i) A2(i) = N(rng);
    Eigen::Vector2d b2(N(rng), N(rng));
    ASSERT_EQ(rd.solve(A2, b2, v), QpStatus::kOptimal);
    const Eigen::Vector3d vp = A2.transpose() * (A2 * A2.transpose()).inverse() * b2;
    if (Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>>(A2).singularValues()(1) > 0.3) {
      EXPECT_LT((v - vp).norm(), 1e-6 * (1 + vp.norm()));  // (5.24)
    }
    // equality row c v = 0.3 (Groenwall form (5.42)) selects the solution in the null space
    const Eigen::RowVector3d crow(N(rng), N(rng), N(rng));
    con.set_row(0, crow, 0.3, 0.3);
    ASSERT_EQ(con.solve(A2, b2, v), QpStatus::kOptimal);
    EXPECT_NEAR(crow.dot(v), 0.3, 1e-9);
    Eigen::Matrix3d Aa;
    Aa << A2, crow;
    // if [A; c] is well conditioned, the task is still met (up to the eps bias)
    if (Eigen::JacobiSVD<Eigen::Matrix3d>(Aa).singularValues()(2) > 0.3) {
      EXPECT_LT((A2 * v - b2).norm(), 1e-4 * (1 + b2.norm()));
    }
  }
}
