// Super-twisting algorithm (3.59) and its sufficient gain conditions (Levant 1998 / (A.5)).
#include <gtest/gtest.h>

#include "plants_1dof.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "teletune/control/super_twisting.hpp"

namespace tc = teletune::control;

namespace {
using teletune::test::Ideal;
using teletune::test::Plant;


template <class Ctl, class Cfg>
void run(Cfg c, double& err, double& sigma_tail, double& chatter) {
  Ctl ctl(c);
  Plant p{1.0, 2.0};
  Ideal ideal{1.0, 4.0, 4.0};
  err = sigma_tail = 0;
  double sq = 0, prevf = 0;
  int n = 0;
  for (int k = 0; k < 2500; ++k) {  // 10 s, f_h = 5 N from 1 s
    const double t = k * 0.004, fh = t >= 1.0 ? 5.0 : 0.0;
    ctl.step({p.x, p.v, fh, 0.0});
    if (t > 5.0) {
      sigma_tail = std::max(sigma_tail, std::fabs(ctl.surface().Sigma()));
      sq += std::pow(ctl.force() - prevf, 2);
      ++n;
    }
    prevf = ctl.force();
    err = std::max(err, std::fabs(p.x - ideal.x));
    p.advance(ctl.force() + fh, 0.004);
    ideal.advance(fh, 0.004);
  }
  chatter = std::sqrt(sq / n);
}

template <class Cfg>
Cfg table31() {
  Cfg c;
  c.device.estimate = {1.2, 2.6};
  c.device.target = {1.0, 4.0, 4.0};
  c.surface.dt = 0.004;
  c.surface.integral_sliding = true;
  return c;
}
}  // namespace

TEST(SuperTwisting, GainConditions) {
  EXPECT_EQ(tc::sta_gain_conditions(15, 12, 8), tc::StaGainCheck::kOk);
  EXPECT_EQ(tc::sta_gain_conditions(15, 8, 8), tc::StaGainCheck::kK2TooSmall);
  // k1^2 = 4 C (k2 + C)/(k2 - C) = 4*8*20/4 = 160 is the boundary
  EXPECT_EQ(tc::sta_gain_conditions(std::sqrt(160.0) - 1e-9, 12, 8), tc::StaGainCheck::kK1TooSmall);
  EXPECT_EQ(tc::sta_gain_conditions(std::sqrt(160.0) + 1e-9, 12, 8), tc::StaGainCheck::kOk);
  EXPECT_EQ(tc::sta_gain_conditions(NAN, 12, 8), tc::StaGainCheck::kInvalidInput);
  EXPECT_EQ(tc::sta_gain_conditions(1, 2, -1), tc::StaGainCheck::kInvalidInput);
  try {
    tc::MasterStaConfig c;
    c.law.k2 = -1;
    tc::MasterSta s(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("law.k2"), std::string::npos);
  }
}

// Levant 1993 with an uncertain control gain: both zeta_min and zeta_max enter the k1 bound.
TEST(SuperTwisting, GainConditionsWithGainUncertaintyUseBothBounds) {
  const double C = 8, k2 = 12, zm = 0.8, zM = 1.25;
  // boundary k1^2 = 4 C (zM k2 + C) / (zm^2 (zm k2 - C)) = 4*8*23/(0.64*1.6) = 718.75
  const double k1b = std::sqrt(4 * C * (zM * k2 + C) / (zm * zm * (zm * k2 - C)));
  EXPECT_NEAR(k1b * k1b, 718.75, 1e-9);
  EXPECT_NEAR(tc::sta_k1_bound(k2, C, zm, zM), k1b, 1e-12 * k1b);
  EXPECT_EQ(tc::sta_gain_conditions(k1b * (1 - 1e-9), k2, C, zm, zM), tc::StaGainCheck::kK1TooSmall);
  EXPECT_EQ(tc::sta_gain_conditions(k1b * (1 + 1e-9), k2, C, zm, zM), tc::StaGainCheck::kOk);
  // the old form (zeta_min in place of zeta_max) accepted gains below this bound
  const double k1_old = std::sqrt(4 * C * (zm * k2 + C) / (zm * zm * (zm * k2 - C)));
  EXPECT_LT(k1_old, k1b);
  EXPECT_EQ(tc::sta_gain_conditions(0.5 * (k1_old + k1b), k2, C, zm, zM), tc::StaGainCheck::kK1TooSmall);
  // the bound grows with zeta_max and with 1/zeta_min; zeta = 1 gives Levant 1998's
  EXPECT_GT(tc::sta_k1_bound(k2, C, zm, 2 * zM), k1b);
  EXPECT_GT(tc::sta_k1_bound(k2, C, 0.9 * zm, zM), k1b);
  EXPECT_NEAR(tc::sta_k1_bound(12, 8, 1, 1), std::sqrt(160.0), 1e-12);
  // k2 bound: zeta_min k2 > C
  EXPECT_EQ(tc::sta_gain_conditions(100, C / zm, C, zm, zM), tc::StaGainCheck::kK2TooSmall);
  EXPECT_NEAR(tc::sta_k2_bound(C, zm), C / zm, 0);
  EXPECT_TRUE(std::isnan(tc::sta_k1_bound(C / zm, C, zm, zM)));
  // invalid gain bounds
  EXPECT_EQ(tc::sta_gain_conditions(10, 12, 8, 0.0, 1.0), tc::StaGainCheck::kInvalidInput);
  EXPECT_EQ(tc::sta_gain_conditions(10, 12, 8, 1.2, 1.0), tc::StaGainCheck::kInvalidInput);
  EXPECT_EQ(tc::sta_gain_conditions(10, 12, 8, 0.8, NAN), tc::StaGainCheck::kInvalidInput);
}

// Brute force on Sigma' = zeta(t) u + rho(t): with gains meeting the two-sided condition the
// super-twisting law reaches Sigma = 0 for adversarial zeta(t) in [zeta_min, zeta_max] (switched
// with the sign of Sigma nu, the worst case) and |rho'| <= C (rho' = C sgn(Sigma), pushing away).
TEST(SuperTwisting, ConvergesForWorstCaseGainInsideTheBounds) {
  const double C = 2, zm = 0.5, zM = 2.0, dt = 1e-5;
  const double k2 = 1.5 * tc::sta_k2_bound(C, zm);
  const double k1 = 1.05 * tc::sta_k1_bound(k2, C, zm, zM);
  ASSERT_EQ(tc::sta_gain_conditions(k1, k2, C, zm, zM), tc::StaGainCheck::kOk);
  tc::SuperTwisting st({k1, k2}, dt, "test");
  double sigma = 1.0, rho = 0.0, tail = 0;
  for (int i = 0; i < 2000000; ++i) {  // 20 s
    const double u = st.step(sigma);
    const double zeta = (sigma * st.integral() > 0) ? zM : zm;
    const double sg = sigma > 0 ? 1.0 : -1.0;
    rho += C * sg * dt;
    rho = std::clamp(rho, -1.0, 1.0);
    sigma += (zeta * u + rho) * dt;
    if (i > 1800000) tail = std::max(tail, std::fabs(sigma));
  }
  EXPECT_LT(tail, 1e-4);
}

// Table 3.1 master, 5 N operator step. rho = eta + (zeta - 1) v_eq has |rho'| <= C ~ 8 away
// from the step (0.6 |x''| + 0.2 |v_eq'| with |x''| <= 5, |v_eq'| <= 24), so k1 = 15, k2 = 12
// satisfy the conditions. STA converges to Sigma ~ 0, tracks the ideal (3.6), and its force is
// continuous: far less chattering than sign SMC with K = 10.
TEST(SuperTwisting, ConvergesAndTracksWithContinuousControl) {
  ASSERT_EQ(tc::sta_gain_conditions(15, 12, 8), tc::StaGainCheck::kOk);
  auto c = table31<tc::MasterStaConfig>();
  c.law = {15.0, 12.0};
  double err, tail, chat;
  run<tc::MasterSta>(c, err, tail, chat);
  auto s = table31<tc::MasterSmcConfig>();
  s.law.K = 10.0;
  double err_s, tail_s, chat_s;
  run<tc::MasterSmc>(s, err_s, tail_s, chat_s);
  std::printf("STA: max |x - ideal| %.2e m, max |Sigma| after 5 s %.2e, force-increment rms %.2e\n",
              err, tail, chat);
  std::printf("sign SMC: %.2e m, %.2e, %.2e\n", err_s, tail_s, chat_s);
  EXPECT_LT(err, 0.005);   // of a 1.25 m step
  EXPECT_LT(tail, 5e-3);   // real second-order sliding at 4 ms
  EXPECT_LT(chat, 0.1 * chat_s);
  EXPECT_LT(tail, 0.2 * tail_s);
}

// Gains violating the conditions by far (k1 = 1, k2 = 0.5) do not reject the uncertainty.
TEST(SuperTwisting, WeakGainsLoseSliding) {
  auto c = table31<tc::MasterStaConfig>();
  c.law = {1.0, 0.5};
  double err, tail, chat;
  run<tc::MasterSta>(c, err, tail, chat);
  EXPECT_GT(err, 0.02);
}

TEST(SuperTwisting, NonFiniteInputZeroForceStateUntouched) {
  tc::MasterSta m(table31<tc::MasterStaConfig>());
  m.step({0.1, 0.0, 1.0, 0.0});
  m.step({0.1, 0.1, 1.0, 0.0});
  const double nu = m.law().integral();
  EXPECT_EQ(m.step({0.1, 0.1, NAN, 0.0}), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(m.force(), 0.0);
  EXPECT_EQ(m.law().integral(), nu);
}
