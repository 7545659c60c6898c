// Super-twisting algorithm (3.59) and its sufficient gain conditions (Levant 1998 / (A.5)).
#include <gtest/gtest.h>

#include "plants_1dof.hpp"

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
