// Integral sliding mode (3.60)-(3.63), Theorem 3.3, and the saturation of sigma's integral
// against drift (6.4.1-6.4.2).
#include <gtest/gtest.h>

#include "plants_1dof.hpp"

#include <cmath>

#include "teletune/control/smc.hpp"

namespace tc = teletune::control;

namespace {
using teletune::test::Ideal;
using teletune::test::Plant;


tc::MasterSmcConfig table31(bool ismc) {
  tc::MasterSmcConfig c;
  c.device.estimate = {1.2, 2.6};
  c.device.target = {1.0, 4.0, 4.0};
  c.surface.dt = 0.004;
  c.surface.integral_sliding = ismc;
  c.law.K = 10.0;
  c.law.kind = tc::Switching::kSigmoid;
  c.law.phi = 0.05;
  return c;
}
}  // namespace

// Fig. 3.20: x(0) = 1 m at rest, f_h = 0. With ISMC, Sigma(0) = 0 and the uncertain device
// follows the ideal free response of (3.6) from t_0 (ideal x(0) = 1 m); standard SMC starts at
// sigma(0) = bbar/mbar x(0) = 4 and shows a reaching phase.
TEST(Ismc, StartsOnTheSurfaceAndRemovesReachingPhase) {
  double err[2], sigma0[2];
  for (int ismc = 0; ismc <= 1; ++ismc) {
    tc::MasterSmc ctl(table31(ismc));
    Plant p{1.0, 2.0, 1.0, 0.0};
    Ideal ideal{1.0, 4.0, 4.0, 1.0, 0.0};
    double e = 0;
    for (int k = 0; k < 2500; ++k) {
      ctl.step({p.x, p.v, 0.0, 0.0});
      if (k == 0) sigma0[ismc] = ctl.surface().Sigma();
      e = std::max(e, std::fabs(p.x - ideal.x));
      p.advance(ctl.force(), 0.004);
      ideal.advance(0.0, 0.004);
    }
    err[ismc] = e;
  }
  EXPECT_EQ(sigma0[1], 0.0);
  EXPECT_NEAR(sigma0[0], 4.0, 1e-12);
  EXPECT_LT(err[1], 0.01);          // 1 % of the initial offset
  EXPECT_GT(err[0], 10 * err[1]);   // the reaching phase of standard SMC
  std::printf("max |x - ideal| from x0 = 1: SMC %.3e m, ISMC %.3e m\n", err[0], err[1]);
}

// Theorem 3.3: the offset is sigma(t_0) and Sigma = sigma - sigma(t_0) thereafter; reset()
// re-arms it.
TEST(Ismc, OffsetIsSigmaAtT0AndResetRearms) {
  tc::MasterSmc ctl(table31(true));
  ctl.step({0.5, 0.2, 0.0, 0.0});
  const double s0 = 0.2 + 4.0 * 0.5;
  EXPECT_NEAR(ctl.surface().offset(), s0, 1e-12);
  ctl.step({0.6, 0.1, 1.0, 0.0});
  EXPECT_NEAR(ctl.surface().Sigma(), ctl.surface().sigma() - s0, 1e-12);
  ctl.reset();
  ctl.step({-1.0, 0.0, 0.0, 0.0});
  EXPECT_NEAR(ctl.surface().offset(), -4.0, 1e-12);
  EXPECT_EQ(ctl.surface().Sigma(), 0.0);
}

// 6.4.1: with the device blocked off target (x = 0.5 m held, e.g. by stiction or a wall) the
// integral of sigma drifts linearly (kbar/mbar * 0.5 per second); the saturation stops it at the
// limit and step() reports kSaturated; after release the windup causes a large overshoot that
// the limited integral avoids.
TEST(Ismc, IntegralSaturationAgainstDrift) {
  double overshoot[2], integral_at_release[2];
  for (int lim = 0; lim <= 1; ++lim) {
    auto c = table31(true);
    c.surface.integral_limit = lim ? 0.2 : std::numeric_limits<double>::infinity();
    tc::MasterSmc ctl(c);
    Plant p{1.0, 2.0, 0.5, 0.0};
    double os = 0;
    bool saw_saturated = false;
    for (int k = 0; k < 3000; ++k) {
      const bool blocked = k < 1250;  // 5 s blocked
      const auto st = ctl.step({p.x, p.v, 0.0, 0.0});
      saw_saturated |= st == tc::StepStatus::kSaturated;
      if (blocked) {
        p.v = 0.0;  // held in place
      } else {
        if (k == 1250) integral_at_release[lim] = ctl.surface().integral();
        p.advance(ctl.force(), 0.004);
        os = std::max(os, -p.x);  // crossing below the target 0
      }
    }
    overshoot[lim] = os;
    EXPECT_EQ(saw_saturated, lim == 1);
  }
  EXPECT_NEAR(integral_at_release[0], 4.0 * 0.5 * 5.0, 0.05);  // kbar/mbar e t
  EXPECT_NEAR(integral_at_release[1], 0.2, 1e-12);
  EXPECT_GT(overshoot[0], 3 * overshoot[1]);
  std::printf("overshoot after 5 s blocked: unlimited integral %.3f m, limited %.3f m\n",
              overshoot[0], overshoot[1]);
}

// integral_limit = 0 removes the integral part: sigma = e' + bbar/mbar e (6.14).
TEST(Ismc, ZeroLimitRemovesIntegral) {
  auto c = table31(false);
  c.surface.integral_limit = 0.0;
  tc::MasterSmc ctl(c);
  for (int k = 0; k < 100; ++k) {
    const double x = 0.3 + 0.01 * k, xd = 0.5;
    ctl.step({x, xd, 1.0, 0.0});
    EXPECT_NEAR(ctl.surface().sigma(), xd + 4.0 * x, 1e-12);
  }
  c.surface.integral_limit = -1.0;
  EXPECT_THROW(tc::MasterSmc{c}, std::invalid_argument);
}
