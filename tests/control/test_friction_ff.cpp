// Friction feed-forward (B.4) with the smoothing (B.7), and the simplified model (6.13).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "teletune/control/friction_ff.hpp"

namespace tc = teletune::control;

namespace {
// Table B.1 (joint 7 of YuMi): kappa, tau_c, tau_s, alpha, eta per side.
tc::FrictionModel table_b1() {
  tc::FrictionModel m;
  m.positive = {0.0214, 0.1386, 0.1714, 4.0, 0.0183};
  m.negative = {0.0253, -0.1008, -0.1870, 4.0, 0.0147};
  m.q_o = 0.0;
  m.qd_threshold = 0.005;
  return m;
}
// (B.4) written out independently, with sgn(qd) and unsigned magnitudes per side.
double b4(const tc::FrictionModel& m, double q, double qd) {
  const auto& s = qd >= 0 ? m.positive : m.negative;
  const double sg = qd >= 0 ? 1.0 : -1.0;
  const double tc_ = std::fabs(s.tau_c), ts = std::fabs(s.tau_s);
  return (tc_ + (ts - tc_) * std::exp(-s.alpha * std::fabs(qd))) * sg + s.kappa * qd +
         s.eta * (q + m.q_o);
}
}  // namespace

TEST(FrictionFF, DefaultsAndValidation) {
  tc::FrictionModel m;
  EXPECT_EQ(m.qd_threshold, 0.005);
  EXPECT_EQ(m.q_o, 0.0);
  EXPECT_EQ(tc::friction_model_error(m), nullptr);
  EXPECT_EQ(tc::friction_model_error(table_b1()), nullptr);
  m.qd_threshold = -1;
  EXPECT_STREQ(tc::friction_model_error(m), "FrictionModel.qd_threshold");
  m = table_b1();
  m.negative.alpha = -1;
  EXPECT_STREQ(tc::friction_model_error(m), "FrictionModel.negative");
  m = table_b1();
  m.positive.kappa = NAN;
  EXPECT_STREQ(tc::friction_model_error(m), "FrictionModel.positive");
}

// Outside the threshold the evaluation equals (B.4) written with sgn(qd) (random cases).
TEST(FrictionFF, MatchesB4OutsideThreshold) {
  auto m = table_b1();
  m.q_o = 0.2;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uq(-3.14, 3.14), uqd(0.005, 8.0);
  for (int i = 0; i < 1000; ++i) {
    const double q = uq(rng), qd = (i % 2 ? 1 : -1) * uqd(rng);
    EXPECT_NEAR(tc::friction_torque(m, q, qd), b4(m, q, qd), 1e-14);
  }
  // Stiction peak at qd -> 0+ and Stribeck dip: tau_f(0+) ~ tau_s, then decreasing first.
  m.qd_threshold = 0.0;
  EXPECT_NEAR(tc::friction_torque(m, 0.0, 0.0) - m.positive.eta * m.q_o, 0.1714, 1e-12);
  EXPECT_LT(tc::friction_torque(m, 0.0, 0.2), tc::friction_torque(m, 0.0, 1e-6));
}

// (B.7): continuous at +-qd_th, linear inside, exact values at the ends.
TEST(FrictionFF, SmoothingB7IsContinuousAndLinear) {
  const auto m = table_b1();
  const double th = m.qd_threshold, q = 0.7;
  const double tp = b4(m, q, th), tn = b4(m, q, -th);
  EXPECT_NEAR(tc::friction_torque(m, q, th), tp, 1e-14);
  EXPECT_NEAR(tc::friction_torque(m, q, -th), tn, 1e-14);
  EXPECT_NEAR(tc::friction_torque(m, q, std::nextafter(th, 0.0)), tp, 1e-9);
  EXPECT_NEAR(tc::friction_torque(m, q, std::nextafter(-th, 0.0)), tn, 1e-9);
  EXPECT_NEAR(tc::friction_torque(m, q, 0.0), 0.5 * (tp + tn), 1e-14);
  // second difference of a linear function is 0 inside the band
  const double h = th / 4;
  EXPECT_NEAR(tc::friction_torque(m, q, h) - 2 * tc::friction_torque(m, q, 0) +
                  tc::friction_torque(m, q, -h),
              0.0, 1e-13);
  // no jump anywhere: a fine sweep never changes by more than slope * step + tiny
  double prev = tc::friction_torque(m, q, -0.1);
  for (int i = 1; i <= 20000; ++i) {
    const double qd = -0.1 + i * 1e-5;
    const double v = tc::friction_torque(m, q, qd);
    EXPECT_LT(std::fabs(v - prev), 0.05) << qd;  // slope inside band ~ 0.24/0.01 = 24 -> 2.4e-4
    prev = v;
  }
}

// (6.13) equals (B.7) with tau_s = tau_c and eta = 0; and ignores q.
TEST(FrictionFF, SimplifiedIsB7WithoutStribeckAndSpring) {
  auto m = table_b1();
  m.qd_threshold = 0.001;  // value used in 6.3.2
  auto flat = m;
  flat.positive.tau_s = flat.positive.tau_c;
  flat.negative.tau_s = flat.negative.tau_c;
  flat.positive.eta = flat.negative.eta = 0.0;
  for (double qd = -0.01; qd <= 0.01; qd += 1.3e-4) {
    EXPECT_NEAR(tc::friction_torque_simplified(m, qd), tc::friction_torque(flat, 5.0, qd), 1e-13);
  }
  // Table 6.1 joint 2: 1.5 + 1.4214 * 2 at qd = 2
  tc::FrictionModel j2;
  j2.positive = {1.4214, 1.5, 1.5, 0, 0};
  j2.negative = {1.2527, -1.5, -1.5, 0, 0};
  j2.qd_threshold = 0.001;
  EXPECT_NEAR(tc::friction_torque_simplified(j2, 2.0), 1.5 + 1.4214 * 2.0, 1e-12);
  EXPECT_NEAR(tc::friction_torque_simplified(j2, -2.0), -1.5 - 1.2527 * 2.0, 1e-12);
  EXPECT_NEAR(tc::friction_torque_simplified(j2, 0.0), 0.5 * (1.5014214 - 1.5012527), 1e-12);
}

TEST(FrictionFF, NonFiniteGivesZero) {
  const auto m = table_b1();
  EXPECT_EQ(tc::friction_torque(m, NAN, 1.0), 0.0);
  EXPECT_EQ(tc::friction_torque(m, 0.0, INFINITY), 0.0);
  EXPECT_EQ(tc::friction_torque_simplified(m, NAN), 0.0);
}
