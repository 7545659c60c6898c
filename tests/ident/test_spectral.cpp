// Welch cross spectra: windows, a brute-force DFT cross-check of one segment, Parseval for
// white noise, and the H1 estimate of a known FIR where the coherence is high.
#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/fir.hpp"
#include "teletune/ident/spectral.hpp"
#include "signals.hpp"

using namespace teletune::ident;
using cd = std::complex<double>;

using teletune::ident::test::white;

TEST(Spectral, Defaults) {
  WelchOptions o;
  EXPECT_EQ(o.window, Window::kHann);
  EXPECT_EQ(o.segment_length, 256u);
  EXPECT_DOUBLE_EQ(o.overlap, 0.5);
  EXPECT_EQ(o.overlap_samples(), 128u);
  EXPECT_NO_THROW(o.validate());
  o.overlap = 1.0;
  EXPECT_THROW(o.validate(), teletune::UsageError);
  o.overlap = 0.5;
  o.segment_length = 4;
  EXPECT_THROW(o.validate(), teletune::UsageError);
}

TEST(Spectral, PeriodicWindows) {
  const auto h = make_window(Window::kHann, 8);
  EXPECT_DOUBLE_EQ(h[0], 0.0);
  EXPECT_NEAR(h[4], 1.0, 1e-15);
  double s = 0;
  for (double v : h) s += v;
  EXPECT_NEAR(s, 4.0, 1e-12);  // periodic Hann sums to n/2
  const auto m = make_window(Window::kHamming, 8);
  EXPECT_NEAR(m[0], 0.08, 1e-15);
  for (double v : make_window(Window::kRectangular, 5)) EXPECT_EQ(v, 1.0);
}

TEST(Spectral, MatchesBruteForceDftOfEachSegment) {
  const double T = 0.004;
  const auto x = white(300, 1), y = white(300, 2);
  WelchOptions o;
  o.segment_length = 100;
  o.overlap = 0.25;  // step 75: segments at 0, 75, 150 (and 200 would overrun: 3 segments)
  const CrossSpectrum S = welch_cross_spectrum(x, y, T, o);
  ASSERT_EQ(S.segments, 3u);
  ASSERT_EQ(S.omega.size(), 51u);
  const auto w = make_window(o.window, 100);
  double ss = 0;
  for (double v : w) ss += v * v;
  for (std::size_t k = 0; k < 51; ++k) {
    cd sxy = 0;
    double sxx = 0;
    for (std::size_t s = 0; s < 3; ++s) {
      double mx = 0, my = 0;
      for (std::size_t i = 0; i < 100; ++i) {
        mx += x[s * 75 + i] / 100;
        my += y[s * 75 + i] / 100;
      }
      cd X = 0, Y = 0;
      for (std::size_t i = 0; i < 100; ++i) {
        const cd e = std::polar(1.0, -2 * std::numbers::pi * double(k) * double(i) / 100.0);
        X += (x[s * 75 + i] - mx) * w[i] * e;
        Y += (y[s * 75 + i] - my) * w[i] * e;
      }
      sxy += std::conj(X) * Y;
      sxx += std::norm(X);
    }
    const double c = (k == 0 || k == 50 ? 1.0 : 2.0) * T / ss / 3.0;
    EXPECT_NEAR(std::abs(S.Sxy[k] - c * sxy), 0.0, 1e-12 * (1 + std::abs(c * sxy))) << k;
    EXPECT_NEAR(S.Sxx[k], c * sxx, 1e-12 * (1 + c * sxx)) << k;
    EXPECT_NEAR(S.omega[k], 2 * std::numbers::pi * double(k) / (100 * T), 1e-9);
  }
}

TEST(Spectral, ParsevalForWhiteNoise) {
  const double T = 0.004;
  const auto x = white(200000, 5);
  const CrossSpectrum S = welch_cross_spectrum(x, x, T);
  // Integral of the one-sided density over [0, fs/2] is the variance (1).
  const double df = 1.0 / (T * 256);
  double var = 0;
  for (double v : S.Sxx) var += v * df;
  EXPECT_NEAR(var, 1.0, 0.02);
  for (double c : S.coherence) EXPECT_NEAR(c, 1.0, 1e-12);
}

TEST(Spectral, EstimatesAKnownFirWhereCoherenceIsHigh) {
  const double T = 0.004;
  const auto u = white(60000, 9);
  FirModel f;
  f.delay = 1;
  f.taps = {0.1, 0.4, 0.3, 0.2};
  auto y = f.simulate(u);
  const auto e = white(u.size(), 10);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] += 0.05 * e[k];
  const CrossSpectrum S = welch_cross_spectrum(u, y, T);
  const auto H = f.response(S.omega, T);
  int checked = 0;
  for (std::size_t k = 1; k < S.omega.size(); ++k) {
    if (S.coherence[k] < 0.9) continue;
    ++checked;
    EXPECT_LT(std::abs(S.F[k] - H[k]) / std::abs(H[k]), 0.05) << S.omega[k];
  }
  EXPECT_GT(checked, 100);
}

TEST(Spectral, RejectsShortOrMismatchedData) {
  std::vector<double> a(100, 0.0), b(100, 0.0), c(300, 0.0);
  EXPECT_THROW(welch_cross_spectrum(a, b, 0.004), teletune::InputError);
  EXPECT_THROW(welch_cross_spectrum(c, a, 0.004), teletune::InputError);
  EXPECT_THROW(welch_cross_spectrum(c, c, -1.0), teletune::UsageError);
}

TEST(Spectral, ThreadsGiveBitIdenticalResultsAndMatchASerialSum) {
  // 3.2e5 samples, segment 64, step 32: 9999 segments = 3 blocks of up to 4096 (a partial last).
  const auto x = white(320000, 5), y = white(320000, 6);
  WelchOptions o;
  o.segment_length = 64;
  o.threads = 1;
  const CrossSpectrum one = welch_cross_spectrum(x, y, 0.001, o);
  ASSERT_EQ(one.segments, 9999u);
  for (unsigned n : {2u, 3u, 7u}) {
    o.threads = n;
    const CrossSpectrum t = welch_cross_spectrum(x, y, 0.001, o);
    EXPECT_EQ(t.Sxx, one.Sxx) << n;
    EXPECT_EQ(t.Syy, one.Syy) << n;
    EXPECT_EQ(t.Sxy, one.Sxy) << n;
  }
  // Independent check of the blocked sum: the average of the per-segment spectra of three
  // separate calls on the blocks' samples (each one block), weighted by their segment counts.
  const std::size_t per[] = {4096, 4096, 1807};
  std::vector<double> sxx(one.Sxx.size(), 0.0);
  std::size_t first = 0;
  for (std::size_t b = 0; b < 3; ++b) {
    const std::size_t n = (per[b] - 1) * 32 + 64;
    const std::vector<double> xb(x.begin() + static_cast<long>(first * 32),
                                 x.begin() + static_cast<long>(first * 32 + n));
    const std::vector<double> yb(y.begin() + static_cast<long>(first * 32),
                                 y.begin() + static_cast<long>(first * 32 + n));
    const CrossSpectrum s = welch_cross_spectrum(xb, yb, 0.001, o);
    ASSERT_EQ(s.segments, per[b]);
    for (std::size_t k = 0; k < sxx.size(); ++k) sxx[k] += s.Sxx[k] * static_cast<double>(per[b]) / 9999.0;
    first += per[b];
  }
  for (std::size_t k = 0; k < sxx.size(); ++k) EXPECT_NEAR(one.Sxx[k], sxx[k], 1e-12 * sxx[k]) << k;
}
