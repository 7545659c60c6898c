// The FIR's "taps explode" rejection (issue 15): its peak gain over [0, pi/T] against its
// largest gain over the band holding 99 % of the input's power (fir_gain_check, fir.hpp).
// Closed forms: the differencer and the two-tap average on a given band; a brute-force check of
// the band and of the maxima on random taps; a planted lightly damped resonant FIR (zeta = 0.05,
// sum |h| >> |DC|) accepted when the data excite it; an ill-conditioned FIR on an oversampled,
// slow excitation (a first-order lag, whose true gain is at most its DC gain) rejected.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "signals.hpp"
#include "teletune/core/error.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/fir.hpp"

using namespace teletune::ident;
constexpr double kPi = std::numbers::pi;

namespace {

/// The uniform Welch grid 0 .. pi/T with bins + 1 points.
std::vector<double> grid(std::size_t bins, double Ts) {
  std::vector<double> w(bins + 1);
  for (std::size_t k = 0; k <= bins; ++k) w[k] = kPi / Ts * static_cast<double>(k) / static_cast<double>(bins);
  return w;
}

FirModel taps(std::vector<double> h) {
  FirModel m;
  m.taps = std::move(h);
  return m;
}

double gain(const std::vector<double>& h, double wT) {  // direct sum, not Horner
  std::complex<double> a = 0;
  for (std::size_t i = 0; i < h.size(); ++i) a += h[i] * std::polar(1.0, -wT * static_cast<double>(i));
  return std::abs(a);
}

/// ZOH-sampled impulse response of w^2 / (s^2 + 2 zeta w s + w^2): h_k = s(kT) - s((k - 1)T) with
/// the step response s(t) = 1 - e^{-zeta w t} (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t).
std::vector<double> resonant_taps(double zeta, double wn, double Ts, std::size_t n) {
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  auto step = [&](double t) {
    return t <= 0 ? 0.0
                  : 1 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
  };
  std::vector<double> h(n);
  for (std::size_t k = 0; k < n; ++k) h[k] = step(static_cast<double>(k) * Ts) - step((static_cast<double>(k) - 1) * Ts);
  return h;
}

}  // namespace

TEST(FirGainCheck, DifferencerOnALowBandClosedForm) {
  // h = [1, -1]: |H| = 2 |sin(wT/2)|, peak 2 at pi/T. The input's power in bins 0..K only (flat):
  // with power_fraction 1 the band is [0, w_K + dw/2], where |H| is largest at its upper edge,
  // so ratio = 1 / sin((w_K + dw/2) T / 2). Both maxima fall on grid points: exact.
  const double Ts = 0.004;
  const std::size_t bins = 128, K = 5;
  const auto w = grid(bins, Ts);
  std::vector<double> S(bins + 1, 0.0);
  for (std::size_t k = 0; k <= K; ++k) S[k] = 3.0;
  const FirGainCheck c = fir_gain_check(taps({1, -1}), w, S, Ts, 1.0);
  const double dw = w[1], edge = w[K] + dw / 2;
  ASSERT_EQ(c.excited_band.size(), 1u);
  EXPECT_DOUBLE_EQ(c.excited_band[0].first, 0.0);
  EXPECT_NEAR(c.excited_band[0].second, edge, 1e-12 * edge);
  EXPECT_NEAR(c.peak_gain, 2.0, 1e-12);
  EXPECT_NEAR(c.peak_omega, kPi / Ts, 1e-9);
  EXPECT_NEAR(c.excited_gain, 2 * std::sin(edge * Ts / 2), 1e-12);
  EXPECT_NEAR(c.ratio, 1 / std::sin(edge * Ts / 2), 1e-9);
  EXPECT_DOUBLE_EQ(c.l1_norm, 2.0);
  EXPECT_DOUBLE_EQ(c.power_fraction, 1.0);
  // Flat power on K + 1 = 6 bins: 99 % needs all six (5/6 < 0.99), 80 % needs five (4/6 < 0.8 <= 5/6),
  // the lowest-frequency ones first (ties by frequency).
  const FirGainCheck c80 = fir_gain_check(taps({1, -1}), w, S, Ts, 0.8);
  EXPECT_NEAR(c80.excited_band[0].second, w[4] + dw / 2, 1e-9);
  EXPECT_NEAR(c80.power_fraction, 5.0 / 6.0, 1e-15);
  EXPECT_NEAR(fir_gain_check(taps({1, -1}), w, S, Ts, 0.99).ratio, c.ratio, 1e-12);
}

TEST(FirGainCheck, AverageClosedForm) {
  // h = [1/2, 1/2]: |H| = |cos(wT/2)|, peak 1 at DC. A band holding DC: ratio 1. A band of bins
  // 10..20 (with two disjoint pieces when bin 15 has no power): the largest gain in it is at its
  // lower edge w_10 - dw/2, ratio = 1 / cos((w_10 - dw/2) T / 2).
  const double Ts = 0.001;
  const std::size_t bins = 64;
  const auto w = grid(bins, Ts);
  const double dw = w[1];
  std::vector<double> S(bins + 1, 0.0);
  S[0] = 1;
  S[30] = 1;
  const FirGainCheck dc = fir_gain_check(taps({0.5, 0.5}), w, S, Ts, 1.0);
  EXPECT_NEAR(dc.ratio, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(dc.peak_omega, 0.0);
  EXPECT_EQ(dc.excited_band.size(), 2u);
  std::fill(S.begin(), S.end(), 0.0);
  for (std::size_t k = 10; k <= 20; ++k) S[k] = k == 15 ? 0.0 : 1.0 + 0.01 * static_cast<double>(k);
  const FirGainCheck mid = fir_gain_check(taps({0.5, 0.5}), w, S, Ts, 1.0);
  ASSERT_EQ(mid.excited_band.size(), 2u);
  EXPECT_NEAR(mid.excited_band[0].first, w[10] - dw / 2, 1e-9);
  EXPECT_NEAR(mid.excited_band[0].second, w[14] + dw / 2, 1e-9);
  EXPECT_NEAR(mid.excited_band[1].first, w[16] - dw / 2, 1e-9);
  EXPECT_NEAR(mid.excited_band[1].second, w[20] + dw / 2, 1e-9);
  EXPECT_NEAR(mid.ratio, 1 / std::cos((w[10] - dw / 2) * Ts / 2), 1e-12);
  // The input's mean as a density: the DC bin joins the band when it is at least the weakest
  // density the band holds (1.10 at bin 10), and the peak at DC is then in the band.
  const FirGainCheck mean_in = fir_gain_check(taps({0.5, 0.5}), w, S, Ts, 1.0, 1.10);
  EXPECT_NEAR(mean_in.ratio, 1.0, 1e-12);
  ASSERT_EQ(mean_in.excited_band.size(), 3u);
  EXPECT_DOUBLE_EQ(mean_in.excited_band[0].first, 0.0);
  EXPECT_NEAR(mean_in.excited_band[0].second, dw / 2, 1e-9);
  EXPECT_DOUBLE_EQ(mean_in.power_fraction, 1.0);  // the mean does not count towards the fraction
  EXPECT_NEAR(fir_gain_check(taps({0.5, 0.5}), w, S, Ts, 1.0, 1.09).ratio, mid.ratio, 1e-15);
  EXPECT_THROW(fir_gain_check(taps({1}), w, S, Ts, 0.99, -1.0), teletune::UsageError);
  // Bad arguments.
  EXPECT_THROW(fir_gain_check(taps({1}), w, std::vector<double>(3, 1.0), Ts, 0.99), teletune::UsageError);
  EXPECT_THROW(fir_gain_check(taps({1}), w, S, Ts, 0.0), teletune::UsageError);
  EXPECT_THROW(fir_gain_check(taps({1}), w, S, Ts, 1.5), teletune::UsageError);
  EXPECT_THROW(fir_gain_check(taps({1}), w, std::vector<double>(bins + 1, 0.0), Ts, 0.99), teletune::UsageError);
}

TEST(FirGainCheck, MatchesBruteForceOnRandomTaps) {
  // Seeded random taps (2..40) and densities: the band is the bins a brute-force sort and
  // cumulative sum select, and the maxima agree with a 20000-point direct evaluation within the
  // stated 2 % (the brute force is itself a grid: it may be below, never 2 % above).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1), P(0, 1);
  const double Ts = 0.01;
  const std::size_t bins = 50;
  const auto w = grid(bins, Ts);
  const double dw = w[1];
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> h(2 + static_cast<std::size_t>(P(rng) * 38));
    for (double& x : h) x = U(rng);
    std::vector<double> S(bins + 1);
    for (double& x : S) x = std::pow(P(rng), 6);  // a few bins dominate
    const double frac = 0.5 + 0.5 * P(rng);
    const FirGainCheck c = fir_gain_check(taps(h), w, S, Ts, frac);
    std::vector<std::size_t> idx(bins + 1);
    std::iota(idx.begin(), idx.end(), std::size_t{0});
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return S[a] > S[b]; });
    const double total = std::accumulate(S.begin(), S.end(), 0.0);
    std::vector<bool> band(bins + 1, false);
    double acc = 0;
    for (std::size_t k : idx) {
      if (acc >= frac * total * (1 - 1e-12)) break;
      band[k] = true;
      acc += S[k];
    }
    double peak = 0, in = 0;
    const int M = 20000;
    for (int j = 0; j <= M; ++j) {
      const double x = kPi / Ts * j / M, g = gain(h, x * Ts);
      peak = std::max(peak, g);
      const auto k = static_cast<std::size_t>(std::lround(x / dw));
      if (band[k] && std::abs(x - w[k]) < dw / 2 * (1 - 1e-9)) in = std::max(in, g);
    }
    EXPECT_GE(c.peak_gain, 0.98 * peak) << trial;
    EXPECT_LE(c.peak_gain, peak * (1 + 1e-9)) << trial;
    EXPECT_GE(c.excited_gain, 0.98 * in) << trial;
    EXPECT_NEAR(c.ratio, peak / in, 0.03 * peak / in) << trial;
    EXPECT_GE(c.l1_norm, c.peak_gain);
    // The band's intervals are the selected bins, merged.
    double covered = 0;
    for (auto [lo, hi] : c.excited_band) covered += hi - lo;
    double expect = 0;
    for (std::size_t k = 0; k <= bins; ++k)
      if (band[k]) expect += (k == 0 || k == bins) ? dw / 2 : dw;
    EXPECT_NEAR(covered, expect, 1e-9 * expect) << trial;
  }
}

TEST(FirGainCheck, PlantedResonantFirIsAccepted) {
  // A second-order resonance, zeta = 0.05 at wn = 125 rad/s, ZOH-sampled at 4 ms (wn T = 0.5),
  // planted as its first 150 taps (envelope e^{-zeta wn T k} = 0.024 at the end): sum |h| is
  // about 12 times its DC gain (4/pi of the peak gain 1/(2 zeta) = 10), and the data excite the
  // resonance (white input), so the FIR's peak lies in the excited band: ratio ~1, accepted,
  // however large sum |h| / |DC| is.
  const double Ts = 0.004, zeta = 0.05, wn = 125;
  const std::size_t n = 150;
  const FirModel truth = taps(resonant_taps(zeta, wn, Ts, n));
  double l1 = 0;
  for (double h : truth.taps) l1 += std::abs(h);
  const double dc = truth.dc_gain();
  std::printf("planted resonant FIR: sum |h| = %.4g, DC gain %.4g, sum |h| / |DC| = %.4g\n", l1, dc, l1 / std::abs(dc));
  ASSERT_GT(l1 / std::abs(dc), 10.0);  // the premise: sum |h| >> |DC|
  const auto u = test::white(8000, 11);
  std::vector<double> y = truth.simulate(u);
  double py = 0;
  for (double v : y) py += v * v;
  const auto e = test::white(y.size(), 12);
  const double sd = std::sqrt(py / static_cast<double>(y.size()) / 1000);  // 30 dB SNR
  for (std::size_t k = 0; k < y.size(); ++k) y[k] += sd * e[k];
  ActuatorIdentOptions o;
  o.fixed_delay = 0;
  o.fir_taps = static_cast<int>(n);
  o.fir_max_taps = 4;  // the AIC table is not under test here
  const ActuatorIdentResult r = identify_actuator(u, y, Ts, o);
  const FirGainCheck& g = r.fir.gain_check;
  std::printf("  fitted: sum |h| / |DC| = %.4g, peak %.4g at %.4g rad/s, excited %.4g, ratio %.4g, fit %.2f %%\n",
              g.l1_norm / std::abs(r.fir.dc_gain), g.peak_gain, g.peak_omega, g.excited_gain, g.ratio, r.fir.fit_percent);
  EXPECT_TRUE(r.fir.accepted) << r.fir.reason;
  EXPECT_GT(g.l1_norm / std::abs(r.fir.dc_gain), 10.0);
  EXPECT_LT(g.ratio, 1.05);
  // The peak is the resonance's: near wn, about 1/(2 zeta) = 10 times the DC gain.
  EXPECT_NEAR(g.peak_omega, wn, 5.0);
  EXPECT_NEAR(g.peak_gain / std::abs(r.fir.dc_gain), 1 / (2 * zeta), 1.0);
}

TEST(FirGainCheck, AnInputOffsetDoesNotShrinkTheBand) {
  // The planted resonant FIR of the test above (shorter) driven by 10 + white noise: the offset
  // holds 99 % of the input's mean square, but the band is that of the variation (all of
  // 0..pi/T) with the DC bin added, so the resonance the noise excites is in it: accepted.
  const double Ts = 0.004;
  const FirModel truth = taps(resonant_taps(0.05, 125, Ts, 60));
  std::vector<double> u = test::white(6000, 21);
  for (double& v : u) v += 10;
  std::vector<double> y = truth.simulate(u);
  const auto e = test::white(y.size(), 22);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] += 0.05 * e[k];
  ActuatorIdentOptions o;
  o.fixed_delay = 0;
  o.fir_taps = 60;
  o.fir_max_taps = 4;
  const ActuatorIdentResult r = identify_actuator(u, y, Ts, o);
  const FirGainCheck& g = r.fir.gain_check;
  double covered = 0;
  for (auto [lo, hi] : g.excited_band) covered += hi - lo;
  std::printf("offset 10 + white: band covers %.3g of 0..pi/T from %.3g rad/s, ratio %.4g\n", covered / (kPi / Ts),
              g.excited_band.front().first, g.ratio);
  EXPECT_TRUE(r.fir.accepted) << r.fir.reason;
  EXPECT_DOUBLE_EQ(g.excited_band.front().first, 0.0);
  EXPECT_GT(covered, 0.9 * kPi / Ts);
  EXPECT_LT(g.ratio, 1.05);
}

TEST(FirGainCheck, OptionsAreValidated) {
  ActuatorIdentOptions o;
  EXPECT_NO_THROW(o.validate());  // the defaults
  EXPECT_DOUBLE_EQ(o.fir_band_power, 0.99);
  EXPECT_DOUBLE_EQ(o.fir_gain_ratio_limit, 10.0);
  for (double f : {0.0, -0.5, 1.01}) {
    ActuatorIdentOptions b;
    b.fir_band_power = f;
    EXPECT_THROW(b.validate(), teletune::UsageError) << f;
  }
  for (double l : {0.5, std::numeric_limits<double>::infinity(), std::nan("")}) {
    ActuatorIdentOptions b;
    b.fir_gain_ratio_limit = l;
    EXPECT_THROW(b.validate(), teletune::UsageError) << l;
  }
}

TEST(FirGainCheck, IllConditionedFirOnSlowOversampledExcitationIsRejected) {
  // K/(s + p), p = 20 rad/s, ZOH at 5 ms (pi/T = 628 rad/s), driven by the chirp sin(t^2) over
  // 6 s (to 12 rad/s, as the XL330 logs) plus a trace of white noise (1e-3, as on a resampled or
  // quantised goal: without it the chirp alone is persistently exciting of order 3 only and the
  // excitation check rejects the FIR first), output noise 1e-3 (an encoder's step). The true gain
  // is at most its DC gain K/p = 1 everywhere; the 5-tap least-squares FIR matches the low band
  // with large alternating taps and claims a gain far above 1 where the input has no power: the
  // ratio exceeds 10 and the FIR is rejected, the continuous models are not. The same plant
  // driven by white noise gives an accepted FIR (the rule is about the data, not the plant).
  const double Ts = 0.005, p = 20;
  const std::size_t N = 1200;
  std::vector<double> u(N);
  const auto dither = test::white(N, 2);
  for (std::size_t k = 0; k < N; ++k) u[k] = std::sin(std::pow(static_cast<double>(k) * Ts, 2)) + 1e-3 * dither[k];
  auto plant = [&](const std::vector<double>& in, std::uint64_t seed) {
    const double a = std::exp(-p * Ts);  // exact ZOH of p/(s + p), one sample of lag
    std::vector<double> y(in.size(), 0.0);
    for (std::size_t k = 1; k < in.size(); ++k) y[k] = a * y[k - 1] + (1 - a) * in[k - 1];
    const auto e = test::white(y.size(), seed);
    for (std::size_t k = 0; k < y.size(); ++k) y[k] += 1e-3 * e[k];
    return y;
  };
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  const ActuatorIdentResult r = identify_actuator(u, plant(u, 3), Ts, o);
  const FirGainCheck& g = r.fir.gain_check;
  std::printf("slow chirp: taps");
  for (double h : r.fir.model.taps) std::printf(" %.4g", h);
  std::printf("; sum |h| = %.4g, DC %.4g, peak %.4g at %.4g rad/s, excited %.4g (band to %.4g rad/s), ratio %.4g\n",
              g.l1_norm, r.fir.dc_gain, g.peak_gain, g.peak_omega, g.excited_gain, g.excited_band.back().second,
              g.ratio);
  EXPECT_EQ(r.excitation.pe_order, r.excitation.tested);  // not a lack of excitation in the PE sense
  EXPECT_FALSE(r.fir.accepted);
  EXPECT_NE(r.fir.reason.find("the taps explode"), std::string::npos) << r.fir.reason;
  EXPECT_NE(r.fir.reason.find("expected at most 10"), std::string::npos) << r.fir.reason;
  EXPECT_GT(g.ratio, 10.0);
  EXPECT_GT(g.peak_gain, 10.0);  // against the true bound K/p = 1
  EXPECT_NEAR(r.fir.dc_gain, 1.0, 0.05);  // the low band, where the data are, is right
  // The band is the chirp's, and there the FIR's gain is the plant's |1/(1 + j w/p)|.
  EXPECT_LT(g.excited_band.back().second, 30.0);
  for (double w : {2.0, 5.0, 10.0})
    EXPECT_NEAR(gain(r.fir.model.taps, w * Ts), 1 / std::hypot(1.0, w / p), 0.05) << w;
  // The reported ratio is the one a direct evaluation of the returned taps gives.
  double peak = 0;
  for (int j = 0; j <= 4000; ++j) peak = std::max(peak, gain(r.fir.model.taps, kPi * j / 4000));
  EXPECT_NEAR(g.peak_gain, peak, 0.02 * peak);
  EXPECT_TRUE(r.first.accepted) << r.first.reason;

  const auto uw = test::white(N, 4);
  const ActuatorIdentResult rw = identify_actuator(uw, plant(uw, 5), Ts, o);
  std::printf("white input: ratio %.4g\n", rw.fir.gain_check.ratio);
  EXPECT_TRUE(rw.fir.accepted) << rw.fir.reason;
  EXPECT_LT(rw.fir.gain_check.ratio, 1.05);
}
