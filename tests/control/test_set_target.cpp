// Online change of the desired impedance (variable impedance, thesis 4.5) of every controller:
// bumpless Sigma, the equivalent control of the new target, state kept (the predictive
// controller's delay line, the SMPC's and arm SMCs' integrals), rejection of invalid targets.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <utility>

#include "teletune/control/joint_smc.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/smpc.hpp"
#include "teletune/control/task_smc.hpp"

namespace tc = teletune::control;

namespace {
tc::SlaveSmcConfig slave(const tc::ImpedanceTarget& t) {
  tc::SlaveSmcConfig c;
  c.device.estimate = {1.0, 2.0};
  c.device.target = t;
  c.device.master_target = {1.0, 4.0, 4.0};
  c.device.kp = 1.0;
  c.device.kf = 0.3;
  c.surface.dt = 0.004;
  c.surface.integral_sliding = true;
  c.law.K = 5.0;
  c.law.kind = tc::Switching::kSaturation;
  c.law.phi = 0.05;
  return c;
}
tc::SlaveSignals signals(int k) {
  tc::SlaveSignals s;
  const double t = 0.004 * k;
  s.xs = 0.1 * std::sin(t);
  s.xsd = 0.1 * std::cos(t);
  s.xm_d = 0.12 * std::sin(0.9 * t);
  s.xmd_d = 0.108 * std::cos(0.9 * t);
  s.fh_d = 1.0 + 0.2 * std::sin(2 * t);
  s.fe = 0.5 * std::sin(3 * t);
  s.fe_dd = 0.4 * std::sin(3 * t - 0.1);
  return s;
}
}  // namespace

TEST(SetTarget, SameTargetChangesNothing) {
  const tc::ImpedanceTarget H{10.0, 90.0, 1000.0};
  tc::SlaveSmc a(slave(H)), b(slave(H));
  for (int k = 0; k < 500; ++k) {
    a.step(signals(k));
    b.step(signals(k));
    if (k == 250) {
      ASSERT_TRUE(b.set_target(H));
    }
  }
  EXPECT_NEAR(a.force(), b.force(), 1e-12);
  EXPECT_NEAR(a.surface().Sigma(), b.surface().Sigma(), 1e-12);
}

TEST(SetTarget, BumplessAndFollowsTheNewTarget) {
  const tc::ImpedanceTarget H{10.0, 90.0, 1000.0}, L{1.0, 9.0, 100.0};
  tc::SlaveSmc c(slave(H));
  for (int k = 0; k < 300; ++k) c.step(signals(k));
  const double before = c.surface().Sigma();
  ASSERT_TRUE(c.set_target(L));
  EXPECT_NEAR(c.surface().Sigma(), before, 1e-12);  // continuous at the switch
  EXPECT_EQ(c.config().device.target.kbar, L.kbar);
  c.step(signals(300));
  // The equivalent control is memoryless in the target: it equals a fresh controller's with L.
  tc::SlaveSmc fresh(slave(L));
  fresh.step(signals(300));
  EXPECT_NEAR(c.v_eq(), fresh.v_eq(), 1e-12);
  // And Sigma moved by one sample's worth only (no jump from the changed bbar/mbar).
  EXPECT_LT(std::fabs(c.surface().Sigma() - before), 0.05);
}

TEST(SetTarget, RejectsInvalidTargets) {
  const tc::ImpedanceTarget H{10.0, 90.0, 1000.0};
  tc::SlaveSmc c(slave(H));
  c.step(signals(0));
  EXPECT_FALSE(c.set_target({0.0, 1.0, 1.0}));
  EXPECT_FALSE(c.set_target({1.0, -1.0, 1.0}));
  EXPECT_FALSE(c.set_target({1.0, 1.0, std::numeric_limits<double>::quiet_NaN()}));
  EXPECT_EQ(c.config().device.target.mbar, H.mbar);
  EXPECT_EQ(c.surface().target().kbar, H.kbar);
}

// ---- Predictive SMC: the buffer of past commands is the actuator delay line ----
namespace {
tc::PredictiveSlaveSmcConfig predictive(const tc::ImpedanceTarget& t, int D) {
  tc::PredictiveSlaveSmcConfig c;
  c.base = slave(t);
  c.delay_steps = D;
  return c;
}
}  // namespace

TEST(SetTarget, PredictiveKeepsTheDelayLineAndIsBumpless) {
  const tc::ImpedanceTarget H{10.0, 90.0, 1000.0}, L{1.0, 30.0, 50.0};
  constexpr int D = 5;
  tc::PredictiveSlaveSmc<8> a(predictive(H, D));
  for (int k = 0; k < 300; ++k) a.step(signals(k));
  tc::PredictiveSlaveSmc<8> b = a;  // b is retargeted, a keeps H
  double before[D];
  for (int j = 0; j < D; ++j) before[j] = b.past_command(j);
  const double sh = b.sigma_hat();
  ASSERT_TRUE(b.set_target(L));
  for (int j = 0; j < D; ++j) EXPECT_EQ(b.past_command(j), before[j]) << j;  // not zeroed, not rescaled
  EXPECT_EQ(b.sigma_hat(), sh);
  EXPECT_EQ(b.surface().target().kbar, L.kbar);
  a.step(signals(300));
  b.step(signals(300));
  // the delay line advanced by one: the D-1 newest old commands moved down, v(300) appended
  for (int j = 0; j + 1 < D; ++j) EXPECT_EQ(b.past_command(j), before[j + 1]) << j;
  EXPECT_EQ(b.past_command(D - 1), b.v());
  // v_eq is memoryless: that of a fresh controller with L; the switching input Sigma_hat moved by
  // one sample's worth like the unswitched controller's (bumpless), while a controller rebuilt with
  // L (the old simulator's switch: ISMC restarted, buffer zeroed) commands something else.
  tc::PredictiveSlaveSmc<8> fresh(predictive(L, D));
  fresh.step(signals(300));
  EXPECT_NEAR(b.v_eq(), fresh.v_eq(), 1e-12);
  const double jump_b = std::fabs(b.sigma_hat() - sh), jump_a = std::fabs(a.sigma_hat() - sh);
  EXPECT_LT(jump_b, 3.0 * jump_a + 1e-6) << "Sigma_hat jumped at the retarget";
  EXPECT_LT(std::fabs((b.v() - b.v_eq()) - (a.v() - a.v_eq())), 0.2 * b.config().base.law.K);
}

TEST(SetTarget, PredictiveRejectsInvalidTargetsAndDZeroMatchesPlain) {
  const tc::ImpedanceTarget H{10.0, 90.0, 1000.0}, L{1.0, 30.0, 50.0};
  tc::PredictiveSlaveSmc<4> p(predictive(H, 0));
  tc::SlaveSmc s(slave(H));
  for (int k = 0; k < 400; ++k) {
    if (k == 200) {
      ASSERT_TRUE(p.set_target(L));
      ASSERT_TRUE(s.set_target(L));
      EXPECT_FALSE(p.set_target({-1.0, 1.0, 1.0}));
    }
    p.step(signals(k));
    s.step(signals(k));
    ASSERT_NEAR(p.force(), s.force(), 1e-9) << k;  // D = 0 is plain SMC, switch included
  }
  EXPECT_EQ(p.config().base.device.target.mbar, L.mbar);
}

// ---- SMPC: integrals kept, lambda re-based ----
TEST(SetTarget, SmpcBumplessSigma) {
  tc::SmpcConfig c;
  c.mbar = 10.0;
  c.bbar = 90.0;
  c.kbar = 1000.0;
  c.K = 2.0;
  tc::Smpc a(c);
  const tc::ImpedanceTarget L{1.0, 30.0, 50.0};
  tc::SmpcConfig cl = c;
  cl.mbar = L.mbar;
  cl.bbar = L.bbar;
  cl.kbar = L.kbar;
  tc::Smpc fresh(cl);  // same inputs, target L from the start: its raw sigma is what a's becomes
  tc::SmpcOutput oa, of, oa_prev, of_prev;
  auto input = [](int k) {
    const double t = 0.004 * k;
    return tc::SmpcInput{0.05 * std::sin(t), 0.05 * std::cos(t), 0.0, 0.3 * std::sin(2.0 * t)};
  };
  for (int k = 0; k < 250; ++k) {
    oa_prev = oa;
    of_prev = of;
    a.step(input(k), oa);
    fresh.step(input(k), of);
  }
  ASSERT_TRUE(a.set_target(L));
  EXPECT_EQ(a.target().kbar, L.kbar);
  a.step(input(250), oa_prev);
  std::swap(oa, oa_prev);  // oa = sample 250, oa_prev = sample 249
  of_prev = of;
  fresh.step(input(250), of);
  // the integrals are target-independent: a's raw sigma is now the fresh L controller's
  EXPECT_NEAR(oa.sigma, of.sigma, 1e-12);
  // no box, lambda constant: Sigma moves as sigma(L) does over the sample, without the jump
  // sigma_249(L) - sigma_249(H)
  EXPECT_NEAR(oa.Sigma - oa_prev.Sigma, of.sigma - of_prev.sigma, 1e-12);
  EXPECT_GT(std::fabs(of_prev.sigma - oa_prev.sigma), 10.0 * std::fabs(oa.Sigma - oa_prev.Sigma));  // 0.445 vs 0.0104
  EXPECT_FALSE(a.set_target({1.0, std::numeric_limits<double>::infinity(), 1.0}));
  EXPECT_EQ(a.target().bbar, L.bbar);
}

TEST(SetTarget, SmpcSettersReturnAStatus) {
  tc::SmpcConfig c;
  c.rows = 1;
  tc::Smpc s(c);
  EXPECT_TRUE(s.set_box(-1.0, 1.0));
  EXPECT_FALSE(s.set_box(1.0, -1.0));
  EXPECT_FALSE(s.set_box(std::numeric_limits<double>::quiet_NaN(), 1.0));
  EXPECT_EQ(s.config().v_low, -1.0);
  EXPECT_TRUE(s.set_row(0, 2.0, -1.0, 1.0));
  EXPECT_FALSE(s.set_row(1, 2.0, -1.0, 1.0));
  EXPECT_FALSE(s.set_row(0, std::numeric_limits<double>::infinity(), -1.0, 1.0));
  EXPECT_FALSE(s.set_row(0, 1.0, 2.0, 1.0));
  tc::SmpcQpConfig qc;
  qc.rows = 1;
  tc::SmpcQp<2, 1> q(qc);
  EXPECT_FALSE(q.set_box(Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)));
  EXPECT_TRUE(q.set_box(Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1)));
  EXPECT_FALSE(q.set_row(0, Eigen::RowVector2d(1, std::numeric_limits<double>::quiet_NaN()), 0, 1));
  EXPECT_FALSE(q.set_row(2, Eigen::RowVector2d(1, 1), 0, 1));
  EXPECT_TRUE(q.set_row(0, Eigen::RowVector2d(1, 1), 0, 1));
  EXPECT_FALSE(q.set_task_weights(Eigen::Matrix<double, 1, 1>(-1.0)));
  EXPECT_TRUE(q.set_task_weights(Eigen::Matrix<double, 1, 1>(2.0)));
}

// ---- SmpcController (1-DOF SMPC with inverse dynamics) ----
TEST(SetTarget, SmpcControllerRetargetsItsInverseDynamicsTarget) {
  tc::SmpcControllerConfig<tc::SlaveDevice> c;
  c.device = slave({10.0, 90.0, 1000.0}).device;
  tc::SlaveSmpc s(c);
  EXPECT_EQ(s.smpc().config().kbar, 1000.0);  // the device's target is the SMPC's
  for (int k = 0; k < 100; ++k) s.step(signals(k));
  ASSERT_TRUE(s.set_target({1.0, 30.0, 50.0}));
  EXPECT_EQ(s.device().target.kbar, 50.0);
  EXPECT_EQ(s.smpc().config().kbar, 50.0);
  EXPECT_FALSE(s.set_target({0.0, 30.0, 50.0}));
  EXPECT_EQ(s.step(signals(100)), tc::StepStatus::kOk);
  // the force is the slave inverse dynamics of the SMPC's command
  const tc::SlaveSignals g = signals(100);
  EXPECT_NEAR(s.force(), c.device.estimate.b_hat * g.xsd + g.fe + c.device.estimate.m_hat * s.v(), 1e-12);
}

// ---- Joint and task SMC ----
namespace {
class TwoLink : public tc::RobotModel<2, 2> {  // planar 2-link, unit lengths, unit inertia
 public:
  void inertia(const JointVector&, JointMatrix& B) const noexcept override { B.setIdentity(); }
  void coriolis(const JointVector&, const JointVector&, JointMatrix& C) const noexcept override { C.setZero(); }
  void gravity(const JointVector& q, JointVector& g) const noexcept override { g << std::cos(q(0)), 0.5; }
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override {
    x << std::cos(q(0)) + std::cos(q(0) + q(1)), std::sin(q(0)) + std::sin(q(0) + q(1));
  }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override {
    const double s1 = std::sin(q(0)), c1 = std::cos(q(0)), s12 = std::sin(q(0) + q(1)), c12 = std::cos(q(0) + q(1));
    J << -s1 - s12, -s12, c1 + c12, c12;
  }
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& r) const noexcept override {
    const double w1 = qd(0), w12 = qd(0) + qd(1);
    r << -std::cos(q(0)) * w1 * w1 - std::cos(q(0) + q(1)) * w12 * w12,
        -std::sin(q(0)) * w1 * w1 - std::sin(q(0) + q(1)) * w12 * w12;
  }
};
tc::JointSmcInput<2> joint_input(int k) {
  tc::JointSmcInput<2> in;
  const double t = 0.004 * k;
  in.q << 0.1 * std::sin(t), 0.2 * std::cos(t);
  in.qd << 0.1 * std::cos(t), -0.2 * std::sin(t);
  in.q_ref << 0.12 * std::sin(0.9 * t), 0.1;
  in.qd_ref << 0.108 * std::cos(0.9 * t), 0.0;
  in.tau_ext << 0.3 * std::sin(3 * t), 0.0;
  return in;
}
}  // namespace

TEST(SetTarget, JointSmcBumplessAndMemorylessEquivalentControl) {
  tc::JointSmcConfig<2> c;
  c.integral_limit = 10.0;
  tc::JointSmc<2> a(c);
  Eigen::Vector2d v;
  for (int k = 0; k < 200; ++k) a.step(joint_input(k), v);
  tc::JointSmc<2> b = a;
  tc::JointImpedance<2> L;
  L.Bbar << 0.5, 2.0;
  L.Cbar << 3.0, 30.0;
  L.gbar << 5.0, 80.0;
  const Eigen::Vector2d Sigma = b.Sigma();
  ASSERT_TRUE(b.set_target(L));
  EXPECT_NEAR((b.Sigma() - Sigma).norm(), 0.0, 1e-12);
  Eigen::Vector2d va, vb;
  a.step(joint_input(200), va);
  b.step(joint_input(200), vb);
  tc::JointSmcConfig<2> cl = c;
  cl.Bbar = L.Bbar;
  cl.Cbar = L.Cbar;
  cl.gbar = L.gbar;
  tc::JointSmc<2> fresh(cl);
  Eigen::Vector2d vf;
  fresh.step(joint_input(200), vf);
  EXPECT_NEAR((b.v_eq() - fresh.v_eq()).norm(), 0.0, 1e-12);
  // Sigma moves by one sample's worth: within a few times the unswitched controller's step
  EXPECT_LT((b.Sigma() - Sigma).norm(), 5.0 * (a.Sigma() - Sigma).norm() + 1e-9);
  tc::JointImpedance<2> bad = L;
  bad.Bbar(1) = 0.0;
  EXPECT_FALSE(b.set_target(bad));
  EXPECT_EQ(b.target().Bbar(1), 2.0);
}

TEST(SetTarget, TaskSmcBumplessSigma) {
  // kInverse on a square, regular task: A v^eq = b, so lambda stays 0 and Stil = J^-T sigma. The
  // integrals of x~ and h do not depend on the target, so after the switch Stil must move exactly
  // as that of a controller that had L from the start (fed the same inputs), without the jump
  // S_L - S_H.
  TwoLink arm;
  tc::TaskSmcConfig<2, 2> c;
  c.mode = tc::EquivalentControl::kInverse;
  tc::TaskImpedance<2> L;
  L.Mbar << 0.5, 3.0;
  L.Dbar << 20.0, 2.0;
  L.Kbar << 100.0, 1.0;
  tc::TaskSmcConfig<2, 2> cl = c;
  cl.Mbar = L.Mbar;
  cl.Dbar = L.Dbar;
  cl.Kbar = L.Kbar;
  tc::TaskSmc<2, 2> a(c, arm), fresh(cl, arm);
  auto input = [](int k) {
    tc::TaskSmcInput<2, 2> in;
    const double t = 0.004 * k;
    in.q << 0.3 + 0.2 * std::sin(t), 0.9 + 0.1 * std::cos(2 * t);
    in.qd << 0.2 * std::cos(t), -0.2 * std::sin(2 * t);
    in.x_d << 1.2, 1.0;
    in.h << 0.2 * std::sin(3 * t), 0.0;
    return in;
  };
  auto Stil = [&](const tc::TaskSmc<2, 2>& smc, int k) {
    Eigen::Matrix2d J;
    arm.jacobian(input(k).q, J);
    return Eigen::Vector2d(J.transpose().lu().solve(smc.sigma()));
  };
  Eigen::Vector2d v;
  for (int k = 0; k < 150; ++k) {
    ASSERT_EQ(a.step(input(k), v), tc::StepStatus::kOk);
    fresh.step(input(k), v);
  }
  const Eigen::Vector2d St_a = Stil(a, 149), St_f = Stil(fresh, 149);
  tc::TaskSmc<2, 2> b = a;
  ASSERT_TRUE(b.set_target(L));
  b.step(input(150), v);
  fresh.step(input(150), v);
  EXPECT_NEAR((Stil(b, 150) - St_a - (Stil(fresh, 150) - St_f)).norm(), 0.0, 1e-9);
  EXPECT_LT((Stil(b, 150) - St_a).norm(), 0.1) << "Stil jumped at the retarget";
  tc::TaskImpedance<2> bad = L;
  bad.Kbar(0) = -1.0;
  EXPECT_FALSE(b.set_target(bad));
  EXPECT_EQ(b.target().Kbar(0), 100.0);
}
