// Residual analysis (MATLAB resid): the quantile against its closed-form value, the correlations
// against a brute-force computation, the 99 % band's false-alarm rate on white noise, an underfit
// model failing whiteness while the right order passes, and feedback showing at negative lags.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "signals.hpp"
#include "teletune/core/error.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/residuals.hpp"
#include "teletune/ident/synth_actuator.hpp"

using namespace teletune::ident;

TEST(Residuals, NormalQuantile) {
  // Phi^-1(0.995) = 2.5758293035489004 (tabulated), Phi^-1(0.5) = 0, symmetry.
  EXPECT_NEAR(normal_quantile(0.995), 2.5758293035489004, 1e-12);
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-14);
  EXPECT_NEAR(normal_quantile(0.01), -normal_quantile(0.99), 1e-12);
  EXPECT_THROW(normal_quantile(1.0), teletune::UsageError);
}

TEST(Residuals, CorrelationsMatchBruteForce) {
  const auto u = test::white(500, 3), e = test::white(500, 4);
  const ResidualAnalysis a = analyse_residuals(u, e, {.lags = 5, .confidence = 0.99});
  double mu = 0, me = 0;
  for (std::size_t k = 0; k < 500; ++k) mu += u[k] / 500, me += e[k] / 500;
  double ee = 0, uu = 0;
  for (std::size_t k = 0; k < 500; ++k) ee += (e[k] - me) * (e[k] - me), uu += (u[k] - mu) * (u[k] - mu);
  for (int t = -5; t <= 5; ++t) {
    double c = 0, r = 0;
    for (int k = 0; k < 500; ++k) {
      const int j = k - t;
      if (j < 0 || j >= 500) continue;
      c += (e[k] - me) * (u[j] - mu);
      r += (e[k] - me) * (e[j] - me);
    }
    EXPECT_NEAR(a.cross_correlation[static_cast<std::size_t>(t + 5)], c / std::sqrt(ee * uu), 1e-12) << t;
    if (t >= 0) {
      EXPECT_NEAR(a.autocorrelation[static_cast<std::size_t>(t)], r / ee, 1e-12) << t;
    }
  }
  EXPECT_DOUBLE_EQ(a.autocorrelation[0], 1.0);
  EXPECT_NEAR(a.bound_99, 2.5758293035489004 / std::sqrt(500.0), 1e-12);
  EXPECT_GT(a.simultaneous_bound_99, a.bound_99);
}

TEST(Residuals, WhiteNoisePassesAtTheStatedRate) {
  // 200 independent white residual/input pairs: the simultaneous 99 % test should fail about
  // 1 % of them (binomial(200, 0.01): P(> 8 failures) < 1e-3); the per-lag band alone would
  // flag about 1 - 0.99^25 = 22 %.
  int white_fail = 0, indep_fail = 0, any_outside = 0;
  for (int s = 0; s < 200; ++s) {
    const auto u = test::white(2000, 1000 + 2 * s), e = test::white(2000, 1001 + 2 * s);
    const ResidualAnalysis a = analyse_residuals(u, e);
    white_fail += !a.whiteness_pass;
    indep_fail += !a.independence_pass;
    any_outside += a.autocorrelation_outside > 0;
  }
  EXPECT_LE(white_fail, 8);
  EXPECT_LE(indep_fail, 8);
  EXPECT_GT(any_outside, 20);  // the per-lag band is not a 99 % test of all lags together
}

TEST(Residuals, FeedbackShowsAtNegativeLags) {
  // u[k] = w[k] + 0.5 e[k - 3]: the input follows the residual 3 samples later (feedback), so
  // r_eu(-3) = sum e[k] u[k + 3] is large while the positive lags stay in the band.
  const auto w = test::white(4000, 7), e = test::white(4000, 8);
  std::vector<double> u(4000);
  for (std::size_t k = 0; k < u.size(); ++k) u[k] = w[k] + (k >= 3 ? 0.5 * e[k - 3] : 0.0);
  const ResidualAnalysis a = analyse_residuals(u, e);
  EXPECT_TRUE(a.whiteness_pass);
  EXPECT_FALSE(a.independence_pass);
  const double r_m3 = a.cross_correlation[static_cast<std::size_t>(-3 + a.lags)];
  EXPECT_GT(r_m3, 0.3);  // 0.5 / sqrt(1.25) = 0.447 in expectation
  for (int t = 0; t <= a.lags; ++t)
    EXPECT_LT(std::abs(a.cross_correlation[static_cast<std::size_t>(t + a.lags)]), a.cross_simultaneous_bound_99) << t;
}

TEST(Residuals, UnderfitFirstOrderFailsWhitenessSecondOrderPasses) {
  SynthActuatorOptions s;  // F2 (second order), 30 dB, white excitation
  s.duration = 20;
  s.seed = 11;
  const SynthActuatorLog log = synth_actuator(s);
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  const ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], s.sample_time, o);
  std::printf("first: max r_e %.3g, second: max r_e %.3g, band %.3g\n", r.first.residuals.max_autocorrelation,
              r.second.residuals.max_autocorrelation, r.second.residuals.simultaneous_bound_99);
  EXPECT_FALSE(r.first.residuals.whiteness_pass);
  EXPECT_TRUE(r.second.residuals.whiteness_pass);
  EXPECT_TRUE(r.second.residuals.independence_pass);
  EXPECT_EQ(r.second.residuals.lags, 25);
  EXPECT_EQ(r.second.residuals.samples, log.input[0].size());
}

TEST(Residuals, RejectsBadArguments) {
  const auto u = test::white(40, 1);
  EXPECT_THROW(analyse_residuals(u, u, {.lags = 25, .confidence = 0.99}), teletune::InputError);
  EXPECT_THROW(analyse_residuals(u, std::vector<double>(39, 0.0)), teletune::InputError);
  EXPECT_THROW(analyse_residuals(u, u, {.lags = 0, .confidence = 0.99}), teletune::UsageError);
}
