// Suboptimal second-order sliding mode (Algorithm 1, 3.5.1) with Levant extremal detection.
#include <gtest/gtest.h>

#include "plants_1dof.hpp"

#include <cmath>
#include <string>

#include "teletune/control/suboptimal.hpp"

namespace tc = teletune::control;

namespace {
using teletune::test::Ideal;
using teletune::test::Plant;

}  // namespace

TEST(Suboptimal, UmaxBound) {
  // max(H0/(a P1), 4 H0/(3 P1 - a P2)) with H0 = 2, P1 = 1, P2 = 1.5, a = 0.5: max(4, 8/2.25)
  EXPECT_NEAR(tc::suboptimal_umax_bound(2, 1, 1.5, 0.5), 4.0, 1e-12);
  EXPECT_NEAR(tc::suboptimal_umax_bound(2, 1, 1.5, 0.9), 8.0 / (3 - 1.35), 1e-12);
  EXPECT_TRUE(std::isnan(tc::suboptimal_umax_bound(2, 1, 1.5, 1.0)));   // alpha* < 1
  EXPECT_TRUE(std::isnan(tc::suboptimal_umax_bound(2, 1, 4.0, 0.8)));   // alpha* < 3 P1/P2
  EXPECT_TRUE(std::isnan(tc::suboptimal_umax_bound(2, 0, 1.0, 0.5)));
  tc::MasterSuboptimalConfig c;
  c.law.alpha_star = 1.0;
  try {
    tc::MasterSuboptimal s(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("alpha_star"), std::string::npos);
  }
}

// Algorithm 1 on its auxiliary system (3.55): Sigma'' = H + p w with constant H = 2 and p = 1.2
// (P1 = 1, P2 = 1.5, H0 = 2.5). With U_max = 1.5 x the bound the state contracts from
// Sigma(0) = 1 to a neighbourhood of 0 and the extremal values z_max shrink.
TEST(Suboptimal, AuxiliarySystemConverges) {
  const double H = 2.0, p = 1.2, dt = 0.001;
  const double ub = tc::suboptimal_umax_bound(2.5, 1.0, 1.5, 0.5);
  tc::Suboptimal law({1.5 * ub, 0.5, 1, 0.0}, dt, "test");
  law.reset();
  double sigma = 1.0, phi = 0.0;  // Sigma' = phi + p u, phi' = H
  double zmax_early = 0, tail = 0;
  for (int k = 0; k < 10000; ++k) {
    const double u = law.step(sigma);
    sigma += dt * (phi + p * u);
    phi += dt * H;
    if (k == 1000) zmax_early = std::fabs(law.z_max());
    if (k > 8000) tail = std::max(tail, std::fabs(sigma));
  }
  std::printf("aux system: |z_max| at 1 s %.3e, max |Sigma| over 8-10 s %.3e\n", zmax_early, tail);
  EXPECT_LT(tail, 0.01);
  EXPECT_LT(tail, 0.1 * zmax_early + 1e-12);
}

// Table 3.1 master with a 5 N operator step: SSOSMC keeps the device near the ideal (3.6).
TEST(Suboptimal, MasterTracksDesiredImpedance) {
  tc::MasterSuboptimalConfig c;
  c.device.estimate = {1.2, 2.6};
  c.device.target = {1.0, 4.0, 4.0};
  c.surface.dt = 0.004;
  c.law = {60.0, 0.5, 1, 0.0};
  tc::MasterSuboptimal ctl(c);
  Plant pl{1.0, 2.0};
  Ideal ideal{1.0, 4.0, 4.0};
  double err = 0, tail = 0;
  for (int k = 0; k < 2500; ++k) {
    const double t = k * 0.004, fh = t >= 1.0 ? 5.0 : 0.0;
    ctl.step({pl.x, pl.v, fh, 0.0});
    if (t > 5) tail = std::max(tail, std::fabs(ctl.surface().Sigma()));
    err = std::max(err, std::fabs(pl.x - ideal.x));
    pl.advance(ctl.force() + fh, 0.004);
    ideal.advance(fh, 0.004);
  }
  std::printf("SSOSMC master: max |x - ideal| %.2e m, max |Sigma| after 5 s %.2e\n", err, tail);
  EXPECT_LT(err, 0.02);  // of a 1.25 m step (impedance alone: 0.12 m)
  EXPECT_LT(tail, 0.05);
}

TEST(Suboptimal, NonFiniteInputZeroForceStateUntouched) {
  tc::MasterSuboptimal m({});
  m.step({0.1, 0.0, 1.0, 0.0});
  m.step({0.1, 0.1, 1.0, 0.0});
  const double zm = m.law().z_max(), rate = m.law().sigma_rate();
  EXPECT_EQ(m.step({INFINITY, 0.1, 1.0, 0.0}), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(m.force(), 0.0);
  EXPECT_EQ(m.law().z_max(), zm);
  EXPECT_EQ(m.law().sigma_rate(), rate);
}
