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

// Frictional memory at run time (VelocityLag, FrictionCompensator).
namespace {
// T dv/dt = u - v integrated by RK4 on a fine grid with u held over the step: an independent
// check of the exact discretisation a = exp(-h / T).
double rk4_lag(double v, double u, double h, double T, int substeps) {
  const double s = h / substeps;
  for (int i = 0; i < substeps; ++i) {
    auto f = [&](double x) { return (u - x) / T; };
    const double k1 = f(v), k2 = f(v + 0.5 * s * k1), k3 = f(v + 0.5 * s * k2), k4 = f(v + s * k3);
    v += s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return v;
}
}  // namespace

TEST(FrictionMemoryFF, LagIsTheExactFirstOrderResponse) {
  // A step 0 -> 1: v_L(k h) = 1 - exp(-k h / T) (closed form), at the nominal step.
  const double h = 0.001, T = 0.02;
  tc::VelocityLag lag(T, h);
  EXPECT_EQ(lag.update(0.0), 0.0);  // primes
  for (int k = 1; k <= 100; ++k) EXPECT_NEAR(lag.update(1.0), 1.0 - std::exp(-k * h / T), 1e-14) << k;
  // Jittered steps and a varying velocity against a fine RK4 integration (brute force).
  tc::VelocityLag j(T, h);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> step(0.0002, 0.003);
  double v = 0.3, t = 0;
  j.update(0.3, h);
  for (int k = 0; k < 300; ++k) {
    const double hk = step(rng);
    t += hk;
    const double u = std::sin(40 * t) + 0.2;
    v = rk4_lag(v, u, hk, T, 50);
    ASSERT_NEAR(j.update(u, hk), v, 1e-12) << k;
  }
  // T_L = 0 is no lag; a negative or NaN time constant is treated as 0.
  for (double T0 : {0.0, -1.0, double(NAN)}) {
    tc::VelocityLag z(T0, h);
    z.update(5.0);
    EXPECT_EQ(z.update(-2.0), -2.0) << T0;
    EXPECT_EQ(z.time_constant(), 0.0);
  }
}

TEST(FrictionMemoryFF, CompensatorIsTheStaticCurveAtTheLaggedVelocity) {
  const auto m = table_b1();
  const double h = 0.004, T = 0.03;
  tc::FrictionCompensator c(m, T, h);
  tc::VelocityLag lag(T, h);
  for (int k = 0; k < 500; ++k) {
    const double q = 0.1 * std::sin(0.01 * k), qd = 0.5 * std::cos(0.02 * k);
    ASSERT_EQ(c.step(q, qd), tc::friction_torque(m, q, lag.update(qd))) << k;
  }
  EXPECT_TRUE(c.has_memory());
  EXPECT_EQ(c.memory_time(), T);
  // Without a lag it is the static feed-forward, sample by sample.
  tc::FrictionCompensator s(m, 0.0, h);
  EXPECT_FALSE(s.has_memory());
  for (double qd : {-1.0, -0.003, 0.0, 0.002, 0.7}) EXPECT_EQ(s.step(0.2, qd), tc::friction_torque(m, 0.2, qd));
}

TEST(FrictionMemoryFF, NonFiniteInputGivesZeroAndKeepsTheState) {
  const auto m = table_b1();
  const double h = 0.004, T = 0.05;
  tc::FrictionCompensator c(m, T, h), ref(m, T, h);
  for (int k = 0; k < 50; ++k) c.step(0.0, 0.4), ref.step(0.0, 0.4);
  for (double bad : {double(NAN), double(INFINITY), -double(INFINITY)}) {
    EXPECT_EQ(c.step(bad, 0.4), 0.0);
    EXPECT_EQ(c.step(0.0, bad), 0.0);
  }
  // The bad samples did not move the lag: the next good step is the reference's.
  EXPECT_EQ(c.step(0.0, -0.2), ref.step(0.0, -0.2));
  // A step that is not > 0 (or not finite) falls back to the nominal sample time.
  tc::VelocityLag a(T, h), b(T, h);
  a.update(1.0), b.update(1.0);
  for (double bad_h : {0.0, -0.1, double(NAN), double(INFINITY)}) EXPECT_EQ(a.update(0.0, bad_h), b.update(0.0)) << bad_h;
  // Without a nominal step either, the state is held (no division by zero, no NaN).
  tc::VelocityLag held(T, 0.0);
  held.update(1.0);
  EXPECT_EQ(held.update(0.0), 1.0);
  EXPECT_EQ(held.update(0.0, 0.004), std::exp(-0.004 / T));
  // reset(): the next sample primes again.
  c.reset();
  tc::VelocityLag fresh(T, h);
  EXPECT_EQ(c.step(0.0, 0.9), tc::friction_torque(m, 0.0, fresh.update(0.9)));
}

// Position-driven LuGre at run time (PositionLugre).
TEST(PositionLugreFF, SteadySlidingIsTheStaticModelAndTheBristleLawIsExact) {
  const auto m = table_b1();
  const double h = 0.001, sigma0 = 200.0;
  tc::PositionLugre lg(m, sigma0, 0.0, h);
  // Constant speed 0.3 rad/s for 2 s: the bristles saturate (s -> 1), the torque is (B.4) of the
  // positive branch (no smoothing: far above qd_threshold).
  double q = 0.0, tau = 0.0;
  for (int k = 0; k < 2000; ++k, q += 0.3 * h) tau = lg.step(q, 0.3);
  EXPECT_NEAR(lg.state(), 1.0, 1e-12);
  EXPECT_NEAR(tau, tc::friction_torque(m, q - 0.3 * h, 0.3), 1e-12);
  // Brute force of ds/d|x| = (sgn(dx) - s) / delta: a symmetric model without spring or Stribeck
  // (D = g constant, M = 0 at qd = 0) stepped by tiny increments, against fine Euler in x.
  tc::FrictionModel c;
  c.positive = {0.0, 0.2, 0.2, 0.0, 0.0};
  c.negative = {0.0, -0.2, -0.2, 0.0, 0.0};
  c.qd_threshold = 0.0;
  tc::PositionLugre b(c, sigma0, 0.0, h);
  b.reset(-0.5);
  const double delta = 0.2 / sigma0;
  double s = -0.5, x = 0.0;
  b.step(x, 0.0);
  for (int k = 0; k < 400; ++k) {
    const double dq = (k < 250 ? 1.0 : -1.0) * 2e-5;  // a reversal at k = 250
    x += dq;
    const double sg = dq > 0 ? 1.0 : -1.0, dx = std::fabs(dq) / 100;  // RK4 in the travel |x|, 100 substeps
    auto f = [&](double y) { return (sg - y) / delta; };
    for (int i = 0; i < 100; ++i) {
      const double k1 = f(s), k2 = f(s + 0.5 * dx * k1), k3 = f(s + 0.5 * dx * k2), k4 = f(s + dx * k3);
      s += dx / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    ASSERT_NEAR(b.step(x, 0.0), 0.2 * s, 1e-9) << k;
  }
}

TEST(PositionLugreFF, DampingIsTheBackwardDifferenceAndBadInputIsSafe) {
  const auto m = table_b1();
  const double h = 0.002, sigma0 = 150.0, sigma1 = 0.8;
  tc::PositionLugre with(m, sigma0, sigma1, h), without(m, sigma0, 0.0, h);
  double s_prev = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * h, q = 0.01 * std::sin(3 * t), qd = 0.03 * std::cos(3 * t);
    const double a = with.step(q, qd), b = without.step(q, qd);
    double M, D;
    tc::detail::branch_mid_gap(m, q, qd, M, D);
    const double delta = tc::detail::gap_floor(D) / sigma0;
    ASSERT_EQ(with.state(), without.state());
    ASSERT_NEAR(a - b, k == 0 ? 0.0 : sigma1 * delta * (with.state() - s_prev) / h, 1e-12) << k;
    s_prev = with.state();
  }
  // Non-finite input: 0, and the state is kept (the next good sample continues from it).
  tc::PositionLugre ref = with;
  for (double bad : {double(NAN), double(INFINITY)}) {
    EXPECT_EQ(with.step(bad, 0.1), 0.0);
    EXPECT_EQ(with.step(0.0, bad), 0.0);
  }
  EXPECT_EQ(with.step(0.02, 0.01), ref.step(0.02, 0.01));
  // reset(s0) clamps; the compensator forwards to it.
  with.reset(3.0);
  with.step(0.0, 0.0);
  EXPECT_EQ(with.state(), 1.0);
  tc::FrictionCompensator fc = tc::FrictionCompensator::lugre(m, sigma0, sigma1, h);
  tc::PositionLugre direct(m, sigma0, sigma1, h);
  for (int k = 0; k < 50; ++k) ASSERT_EQ(fc.step(0.001 * k, 0.5), direct.step(0.001 * k, 0.5));
  EXPECT_TRUE(fc.has_lugre());
  EXPECT_EQ(fc.step(NAN, 0.0), 0.0);
}
