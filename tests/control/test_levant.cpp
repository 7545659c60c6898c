// Levant's robust exact differentiator (appendix A, (A.4)-(A.8), (A.12), Tables A.1-A.2).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"

namespace tc = teletune::control;

namespace {

// (A.7) f = sin t + 0.01 cos 10t and its derivatives ((A.8) is the first).
double f_a7(double t, int k) {
  switch (k) {
    case 0: return std::sin(t) + 0.01 * std::cos(10 * t);
    case 1: return std::cos(t) - 0.1 * std::sin(10 * t);
    case 2: return -std::sin(t) - 1.0 * std::cos(10 * t);
    case 3: return -std::cos(t) + 10.0 * std::sin(10 * t);
    default: return 0.0;
  }
}

// Time after which |z_k - f^(k)| stays below tol (returns +inf if it never settles).
double settle_time(const std::vector<double>& err, double dt, double tol) {
  for (std::size_t i = err.size(); i-- > 0;)
    if (std::fabs(err[i]) > tol) return (i + 1 == err.size()) ? INFINITY : (i + 1) * dt;
  return 0.0;
}

double rms(const std::vector<double>& e, std::size_t from) {
  double s = 0;
  for (std::size_t i = from; i < e.size(); ++i) s += e[i] * e[i];
  return std::sqrt(s / static_cast<double>(e.size() - from));
}

}  // namespace

TEST(Levant, ConfigValidationNamesField) {
  auto msg = [](tc::LevantConfig c) {
    try {
      tc::LevantDifferentiator d(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  tc::LevantConfig c;
  EXPECT_EQ(msg(c), "");  // defaults are valid
  c.order = 0;
  EXPECT_NE(msg(c).find("order"), std::string::npos);
  c = {};
  c.order = 6;
  EXPECT_NE(msg(c).find("order"), std::string::npos);
  c = {};
  c.lipschitz = 0;
  EXPECT_NE(msg(c).find("lipschitz"), std::string::npos);
  c = {};
  c.dt = -1;
  EXPECT_NE(msg(c).find("dt"), std::string::npos);
  c = {};
  c.substeps = 0;
  EXPECT_NE(msg(c).find("substeps"), std::string::npos);
}

TEST(Levant, StandardLambdasAndFirstOrderIsSuperTwisting) {
  EXPECT_DOUBLE_EQ(tc::levant_standard_lambda(0), 1.1);
  EXPECT_DOUBLE_EQ(tc::levant_standard_lambda(1), 1.5);
  EXPECT_DOUBLE_EQ(tc::levant_standard_lambda(5), 8.0);
  EXPECT_TRUE(std::isnan(tc::levant_standard_lambda(6)));
  // One Euler step of (A.4) by hand: z0' = -1.5 sqrt(L) |e|^1/2 sign e + z1, z1' = -1.1 L sign e.
  const double L = 4.0, dt = 0.01, f = 0.25;
  tc::LevantDifferentiator d({1, L, dt, 1});
  d.reset(0.0);
  ASSERT_EQ(d.step(f), tc::StepStatus::kOk);
  EXPECT_EQ(d.estimate(0), 0.0);  // the estimate at t_0 is the reset state
  ASSERT_EQ(d.step(f), tc::StepStatus::kOk);  // now reports the state integrated to t_1
  const double e = -0.25;
  EXPECT_NEAR(d.estimate(0), dt * (1.5 * std::sqrt(L) * std::sqrt(-e)), 1e-15);
  EXPECT_NEAR(d.estimate(1), dt * 1.1 * L, 1e-15);
  EXPECT_TRUE(std::isnan(d.estimate(2)));
  EXPECT_TRUE(std::isnan(d.estimate(-1)));
}

// Finite-time convergence on the test signal (A.7) from a wrong initial derivative (z1(0) = 0,
// f'(0) = 1). L = 10 for order 1 (|f''| <= 2, Table A.1), L = 20 for order 2 (|f'''| <= 11).
TEST(Levant, FiniteTimeConvergenceOnA7) {
  const double dt = 0.004;
  for (int order : {1, 2}) {
    const double L = order == 1 ? 10.0 : 20.0;
    tc::LevantDifferentiator d({order, L, dt, 1});
    d.reset(f_a7(0, 0));
    std::vector<double> e1;
    for (int i = 1; i <= 2500; ++i) {  // 10 s
      const double t = i * dt;
      ASSERT_EQ(d.step(f_a7(t, 0)), tc::StepStatus::kOk);
      e1.push_back(d.estimate(1) - f_a7(t, 1));
    }
    EXPECT_GT(std::fabs(e1.front()), 0.5);  // the transient is real
    // Settling into a band on f' within 1 s: 0.1 for order 1 (its chattering is ~1.1 L dt),
    // 0.01 for order 2.
    const double ts = settle_time(e1, dt, order == 1 ? 0.1 : 0.01);
    EXPECT_LT(ts, 1.0) << "order " << order;
    RecordProperty("settle_time_order_" + std::to_string(order), std::to_string(ts));
    std::printf("order %d: settles within %.2f of f' after %.3f s\n", order,
                order == 1 ? 0.1 : 0.01, ts);
  }
}

// Exactness without noise: after convergence the residual error of z_k is the sampling error
// O(L dt^(n+1-k)) (Levant 2003, Livne & Levant 2014): bounded by mu L dt^(n+1-k) with mu = 20,
// and halving dt must shrink it by at least 2^(n+1-k) / 1.5.
TEST(Levant, ExactAfterConvergenceAndDiscretisationOrder) {
  for (int order = 1; order <= 3; ++order) {
    const double L = 2.0;  // |d^(n+1)/dt^(n+1) sin t| <= 1 < L
    std::vector<std::vector<double>> worst;  // [dt index][k]
    for (double dt : {0.004, 0.002}) {
      tc::LevantDifferentiator d({order, L, dt, 1});
      d.reset(0.0);
      std::vector<double> w(static_cast<std::size_t>(order + 1), 0.0);
      const int N = static_cast<int>(std::lround(30.0 / dt));
      for (int i = 0; i <= N; ++i) {  // 30 s, measured after 15 s
        const double t = i * dt;
        d.step(std::sin(t));
        for (int k = 0; k <= order; ++k) {
          const double truth = std::sin(t + k * M_PI / 2);
          if (t > 15.0)
            w[static_cast<std::size_t>(k)] =
                std::max(w[static_cast<std::size_t>(k)], std::fabs(d.estimate(k) - truth));
        }
      }
      worst.push_back(w);
    }
    for (int k = 0; k <= order; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const double p = order + 1 - k;
      EXPECT_LT(worst[0][ku], 20.0 * L * std::pow(0.004, p)) << "order " << order << " k " << k;
      EXPECT_GT(worst[0][ku] / worst[1][ku], std::pow(2.0, p) / 1.5)
          << "order " << order << " k " << k;
      std::printf("order %d k %d: max |z_k - f^(k)| dt=4ms %.3g, dt=2ms %.3g (ratio %.2f, ideal %g)\n",
                  order, k, worst[0][ku], worst[1][ku], worst[0][ku] / worst[1][ku],
                  std::pow(2.0, p));
    }
  }
}

// z_1 of a second-order differentiator is accurate to O(dt^2), the first-order one only to
// O(dt): why Table A.2 shows the 2nd-order Levant more accurate than the 1st.
TEST(Levant, LowerDerivativesOfHigherOrderAreMoreAccurate) {
  const double dt = 0.004;
  double err[3] = {0, 0, 0};
  for (int order = 1; order <= 2; ++order) {
    tc::LevantDifferentiator d({order, 2.0, dt, 1});
    d.reset(0.0);
    for (int i = 1; i <= 5000; ++i) {
      const double t = i * dt;
      d.step(std::sin(t));
      if (t > 10) err[order] = std::max(err[order], std::fabs(d.estimate(1) - std::cos(t)));
    }
  }
  EXPECT_LT(err[2], 0.1 * err[1]);
  EXPECT_LT(err[2], 1e-3);
}

// Closed-form derivatives up to order 5 for f = sin(2t) + 0.5 t^2 (f^(6) = -64 sin 2t, L = 80).
TEST(Levant, HigherOrdersAgainstClosedForm) {
  auto fk = [](double t, int k) {
    const double w = 2.0;
    double s = std::pow(w, k) * std::sin(w * t + k * M_PI / 2);
    if (k == 0) s += 0.5 * t * t;
    if (k == 1) s += t;
    if (k == 2) s += 1.0;
    return s;
  };
  for (int order = 3; order <= 5; ++order) {
    const double L = 1.25 * std::pow(2.0, order + 1);
    tc::LevantDifferentiator d({order, L, 0.001, 1});
    d.reset(fk(0, 0));
    std::vector<double> worst(static_cast<std::size_t>(order + 1), 0.0);
    for (int i = 1; i <= 20000; ++i) {  // 20 s, measured over the last 10 s
      const double t = i * 0.001;
      ASSERT_EQ(d.step(fk(t, 0)), tc::StepStatus::kOk);
      if (t > 10)
        for (int k = 0; k <= order; ++k)
          worst[static_cast<std::size_t>(k)] =
              std::max(worst[static_cast<std::size_t>(k)], std::fabs(d.estimate(k) - fk(t, k)));
    }
    // f^(k) has amplitude 2^k; require relative error < 1 % on every k <= order - 1 and < 10 %
    // on the chattering top derivative.
    for (int k = 1; k <= order; ++k) {
      const double amp = std::pow(2.0, k);
      EXPECT_LT(worst[static_cast<std::size_t>(k)] / amp, k < order ? 0.01 : 0.1)
          << "order " << order << " k " << k;
    }
    std::printf("order %d: relative max error of z_1 %.2e, z_n %.2e\n", order, worst[1] / 2,
                worst[static_cast<std::size_t>(order)] / std::pow(2.0, order));
  }
}

// Table A.2, qualitatively: RMS error of f' on (A.7) with and without noise (band-limited white
// noise of power 1e-5 at 4 ms, i.e. variance 1e-5/0.004, sigma = 0.05), measured over 2..20 s.
// Without noise: Levant-2 < Levant-1, Levant-2 < HF < LF. With noise: Levant-2 and Levant-1 beat
// both linear filters, and HF degrades by orders of magnitude.
TEST(Levant, AccuracyOrderingOfTableA2) {
  const double dt = 0.004;
  const int N = 5000;
  std::mt19937 rng(20240611);
  std::normal_distribution<double> noise(0.0, std::sqrt(1e-5 / dt));
  std::vector<double> n(N + 1);
  for (auto& v : n) v = noise(rng);

  auto run = [&](bool noisy, double out[4]) {
    tc::DirtyDerivative lf({1.0, dt}), hf({100.0, dt});
    tc::LevantDifferentiator l1({1, 10.0, dt, 1}), l2({2, 20.0, dt, 1});
    std::vector<double> e[4];
    for (int i = 0; i <= N; ++i) {
      const double t = i * dt;
      const double f = f_a7(t, 0) + (noisy ? n[static_cast<std::size_t>(i)] : 0.0);
      lf.step(f);
      hf.step(f);
      l1.step(f);
      l2.step(f);
      const double d = f_a7(t, 1);
      e[0].push_back(lf.derivative() - d);
      e[1].push_back(hf.derivative() - d);
      e[2].push_back(l1.estimate(1) - d);
      e[3].push_back(l2.estimate(1) - d);
    }
    for (int k = 0; k < 4; ++k) out[k] = rms(e[k], 500);
  };
  double clean[4], noisy[4];
  run(false, clean);
  run(true, noisy);
  std::printf("RMS error of f'   LF      HF      Levant1 Levant2\n");
  std::printf("  no noise       %.4f  %.4f  %.4f  %.4f   (thesis 0.4975 0.0100 0.0184 0.0026)\n",
              clean[0], clean[1], clean[2], clean[3]);
  std::printf("  noise          %.4f  %.4f  %.4f  %.4f   (thesis 0.5033 4.5472 0.1745 0.1635)\n",
              noisy[0], noisy[1], noisy[2], noisy[3]);
  // LF: steady-state error of cos t through 1/(1+jw) at w=1 is |(1-j)/2| -> RMS 0.5.
  EXPECT_NEAR(clean[0], 0.5, 0.02);
  EXPECT_LT(clean[3], clean[2]);
  EXPECT_LT(clean[3], clean[1]);
  EXPECT_LT(clean[1], clean[0]);
  EXPECT_LT(clean[2], clean[0]);
  EXPECT_LT(noisy[2], noisy[0]);
  EXPECT_LT(noisy[3], noisy[0]);
  EXPECT_LT(noisy[0], noisy[1]);
  EXPECT_GT(noisy[1], 100 * clean[1]);
  // HF noise gain: sqrt(sum h_k^2) = sqrt((250/3)^2 + (250/9)^2 / (1 - 4/9)) = 91.3 -> 4.56.
  EXPECT_NEAR(noisy[1], 91.29 * 0.05, 0.4);
}

TEST(Levant, NonFiniteInputLeavesStateUntouched) {
  tc::LevantDifferentiator d({2, 10.0, 0.004, 2});
  d.reset(1.0);
  for (int i = 0; i < 10; ++i) d.step(1.0 + 0.004 * i);
  const double z0 = d.estimate(0), z1 = d.estimate(1), z2 = d.estimate(2);
  EXPECT_EQ(d.step(NAN), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(d.step(INFINITY), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(d.estimate(0), z0);
  EXPECT_EQ(d.estimate(1), z1);
  EXPECT_EQ(d.estimate(2), z2);
  EXPECT_EQ(d.step(1.04), tc::StepStatus::kOk);
  EXPECT_TRUE(std::isfinite(d.estimate(2)));
}

TEST(Levant, BatchHelperMatchesOnlineLoop) {
  const tc::LevantConfig c{3, 5.0, 0.004, 2};
  std::vector<double> f;
  for (int i = 0; i < 400; ++i) f.push_back(std::sin(0.004 * i) + 2.0);
  f[100] = NAN;
  const auto out = tc::differentiate_levant(f, c);
  ASSERT_EQ(out.size(), 4u);
  tc::LevantDifferentiator d(c);
  d.reset(f[0]);
  for (std::size_t i = 0; i < f.size(); ++i) {
    d.step(f[i]);
    for (int k = 0; k <= 3; ++k) ASSERT_EQ(out[static_cast<std::size_t>(k)][i], d.estimate(k));
  }
  EXPECT_EQ(out[1][100], out[1][99]);  // held over the NaN sample
  EXPECT_EQ(tc::differentiate_levant({}, c).size(), 4u);
  EXPECT_THROW(tc::differentiate_levant(f, {0, 1.0, 0.004, 1}), std::invalid_argument);
}

// First valid step primes z_0 = f when reset() was never called (no start-up jump from 0).
TEST(Levant, FirstStepPrimes) {
  tc::LevantDifferentiator d({2, 10.0, 0.004, 1});
  d.step(5.0);
  EXPECT_NEAR(d.estimate(0), 5.0, 1e-12);
  EXPECT_NEAR(d.estimate(1), 0.0, 1e-12);
}

// Explicit row coefficients (Table A.1's form): order 1 with Levant's values written out row by
// row (1.5 on the z_0 row, 1.1 on the sign row) is the default differentiator, sample for sample;
// Table A.1's printed order-1 set (1.1, 1.5) is a different one; bad entries are refused by name.
TEST(Levant, ExplicitRowLambdas) {
  const double dt = 0.004;
  tc::LevantConfig def;
  def.order = 1;
  def.lipschitz = 10.0;
  def.dt = dt;
  tc::LevantConfig expl = def;
  expl.row_lambda = {1.5, 1.1, 0, 0, 0, 0};
  tc::LevantConfig table = def;
  table.row_lambda = {1.1, 1.5, 0, 0, 0, 0};
  tc::LevantDifferentiator a(def), b(expl), c(table);
  double max_diff_ab = 0, max_diff_ac = 0;
  for (int k = 0; k < 2500; ++k) {
    const double t = k * dt, f = std::sin(t) + 0.01 * std::cos(10 * t);
    a.step(f);
    b.step(f);
    c.step(f);
    max_diff_ab = std::max(max_diff_ab, std::fabs(a.estimate(1) - b.estimate(1)));
    max_diff_ac = std::max(max_diff_ac, std::fabs(a.estimate(1) - c.estimate(1)));
  }
  EXPECT_EQ(max_diff_ab, 0.0);
  EXPECT_GT(max_diff_ac, 1e-6);
  // order 2: Levant's (2, 1.5, 1.1) from the z_0 row is the default too
  tc::LevantConfig d2 = def;
  d2.order = 2;
  tc::LevantConfig e2 = d2;
  e2.row_lambda = {2.0, 1.5, 1.1, 0, 0, 0};
  tc::LevantDifferentiator p(d2), q(e2);
  for (int k = 0; k < 500; ++k) {
    const double f = std::sin(k * dt);
    p.step(f);
    q.step(f);
  }
  EXPECT_EQ(p.estimate(1), q.estimate(1));
  tc::LevantConfig bad = def;
  bad.row_lambda = {1.5, 0, 0, 0, 0, 0};  // row 1 missing
  try {
    tc::LevantDifferentiator x(bad);
    FAIL() << "accepted a zero row coefficient";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("row_lambda[1]"), std::string::npos);
  }
}
