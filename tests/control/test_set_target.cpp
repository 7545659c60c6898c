// Online change of the desired impedance (variable impedance, thesis 4.5): bumpless Sigma, the
// equivalent control of the new target, rejection of invalid targets.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "teletune/control/smc.hpp"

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
