// FIR least squares: exact taps without noise, fit percentage definition, response.
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/fir.hpp"
#include "signals.hpp"

using namespace teletune::ident;

using teletune::ident::test::white;

TEST(Fir, RecoversKnownTapsWithoutNoise) {
  // (6.10) with the last tap read as 0.2327 (INDEX: 2.327 is a typo), behind a one-sample delay.
  FirModel truth;
  truth.delay = 1;
  truth.taps = {6.993e-3, 8.846e-2, 2.048e-1, 2.327e-1};
  const auto u = white(15000, 42);
  const auto y = truth.simulate(u);
  const FirModel m = fit_fir(u, y, 1, 4);
  ASSERT_EQ(m.taps.size(), 4u);
  double worst = 0;
  for (std::size_t i = 0; i < 4; ++i) worst = std::max(worst, std::abs(m.taps[i] - truth.taps[i]));
  std::printf("max FIR tap error without noise: %.3g\n", worst);
  EXPECT_LT(worst, 1e-6);
  EXPECT_NEAR(m.dc_gain(), 0.532953, 1e-9);
  EXPECT_NEAR(fit_percent(y, m.simulate(u)), 100.0, 1e-6);
  // A longer FIR finds zeros beyond the true length.
  const FirModel m6 = fit_fir(u, y, 1, 6);
  EXPECT_NEAR(m6.taps[4], 0.0, 1e-9);
  EXPECT_NEAR(m6.taps[5], 0.0, 1e-9);
}

TEST(Fir, FitPercentDefinition) {
  const std::vector<double> y = {1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(fit_percent(y, y), 100.0);
  EXPECT_DOUBLE_EQ(fit_percent(y, {2.5, 2.5, 2.5, 2.5}), 0.0);
  // ||e|| = 1, ||y - mean|| = sqrt(5): 100 (1 - 1/sqrt 5).
  EXPECT_NEAR(fit_percent(y, {1, 2, 3, 5}), 100.0 * (1 - 1 / std::sqrt(5.0)), 1e-12);
  EXPECT_TRUE(std::isnan(fit_percent({1, 1}, {1, 1})));
}

TEST(Fir, ResponseIsTheDtftOfTheTaps) {
  FirModel f;
  f.delay = 2;
  f.taps = {0.5, 0.25};
  const double T = 0.004, w = 100.0;
  const auto H = f.response({0.0, w}, T);
  EXPECT_NEAR(H[0].real(), 0.75, 1e-15);
  const std::complex<double> expect =
      0.5 * std::polar(1.0, -2 * w * T) + 0.25 * std::polar(1.0, -3 * w * T);
  EXPECT_NEAR(std::abs(H[1] - expect), 0.0, 1e-15);
}

TEST(Fir, RejectsBadProblems) {
  std::vector<double> c(100, 1.0), y(100, 2.0);
  EXPECT_THROW(fit_fir(c, y, 0, 4), teletune::ComputationError);  // constant input: rank 1
  EXPECT_THROW(fit_fir(c, y, 0, 0), teletune::UsageError);
  EXPECT_THROW(fit_fir(std::vector<double>(5, 1.0), std::vector<double>(5, 1.0), 0, 4),
               teletune::InputError);
}

#include "teletune/ident/actuator.hpp"
#include "teletune/ident/residuals.hpp"

TEST(Fir, SmallLeadingTapBeforeTheDeadTimeIsKept) {
  // y[k] = 0.05 u[k-1] + a second-order response delayed by 3 samples: the continuous models'
  // dead time lands after the small tap at lag 1. The FIR covers lags from 0, so it recovers the
  // 0.05 tap (within 4 standard deviations), calls lag 0 insignificant and lag 1 its dead time.
  const std::size_t n = 6000;
  const auto u = teletune::ident::test::white(n, 31);
  const auto noise = teletune::ident::test::white(n, 32);
  const double Ts = 0.004;
  const auto g = teletune::ident::second_order(0.0, 2.486e4, 304.3, 2.486e4).simulate_zoh(u, Ts, 3);
  std::vector<double> y(n);
  for (std::size_t k = 0; k < n; ++k) y[k] = (k >= 1 ? 0.05 * u[k - 1] : 0.0) + g[k] + 0.005 * noise[k];
  teletune::ident::ActuatorIdentOptions o;
  o.fir_taps = 12;
  const auto r = teletune::ident::identify_actuator(u, y, Ts, o);
  std::printf("continuous dead time %d; FIR taps %zu, h0 %.4g +- %.2g, h1 %.4g +- %.2g, first lag %d\n",
              r.delay_samples, r.fir.model.taps.size(), r.fir.model.taps[0], r.fir.model.tap_std[0],
              r.fir.model.taps[1], r.fir.model.tap_std[1], r.fir.delay_samples);
  EXPECT_GE(r.delay_samples, 2);  // the continuous models' dead time is past the small tap
  EXPECT_EQ(r.fir.model.delay, 0);
  EXPECT_EQ(r.fir.model.taps.size(), static_cast<std::size_t>(r.delay_samples + 12));
  ASSERT_EQ(r.fir.model.tap_std.size(), r.fir.model.taps.size());
  EXPECT_NEAR(r.fir.model.taps[1], 0.05, 4 * r.fir.model.tap_std[1]);
  EXPECT_LT(r.fir.model.tap_std[1], 0.005);
  EXPECT_LT(std::abs(r.fir.model.taps[0]), teletune::ident::normal_quantile(0.995) * r.fir.model.tap_std[0]);
  EXPECT_EQ(r.fir.delay_samples, 1);
}

TEST(Fir, TapStandardDeviationsMatchMonteCarlo) {
  // sd of the least-squares taps from the formula against the spread over 200 noise seeds.
  const std::size_t n = 400;
  const auto u = teletune::ident::test::white(n, 41);
  const std::vector<double> h = {0.5, -0.2, 0.1};
  std::vector<double> mean(3, 0), sq(3, 0), formula(3, 0);
  const int runs = 200;
  for (int s = 0; s < runs; ++s) {
    const auto e = teletune::ident::test::white(n, 1000 + s);
    std::vector<double> y(n, 0.0);
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t i = 0; i < 3; ++i)
        if (k >= i) y[k] += h[i] * u[k - i];
    for (std::size_t k = 0; k < n; ++k) y[k] += 0.1 * e[k];
    const auto m = teletune::ident::fit_fir(u, y, 0, 3);
    for (std::size_t i = 0; i < 3; ++i) {
      mean[i] += m.taps[i] / runs;
      sq[i] += m.taps[i] * m.taps[i] / runs;
      formula[i] += m.tap_std[i] / runs;
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const double sd = std::sqrt(sq[i] - mean[i] * mean[i]);
    // The sample sd of 200 runs is within ~10 % (2 sigma) of the true one; 0.1 / sqrt(n) = 0.005.
    EXPECT_NEAR(formula[i], sd, 0.15 * sd) << i;
    EXPECT_NEAR(formula[i], 0.1 / std::sqrt(static_cast<double>(n)), 0.001) << i;
  }
}
