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
