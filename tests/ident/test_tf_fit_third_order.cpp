// Third-order continuous model (b2 s^2 + b1 s + b0)/(s^3 + a2 s^2 + a1 s + a0): its closed forms
// against brute force (poles, -3 dB bandwidth, ZOH simulation, ZOH response), and a planted
// third-order actuator recovered by identify_actuator within the noise-derived uncertainty, with
// the second-order model failing whiteness on it while the third passes, and the order selection
// (AIC) choosing the planted order on first-, second- and third-order logs.
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include <gtest/gtest.h>

#include "signals.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/synth_actuator.hpp"
#include "teletune/ident/tf_fit.hpp"

using namespace teletune::ident;
using cd = std::complex<double>;

namespace {

// G3 = K p wn^2 / ((s + p)(s^2 + 2 zeta wn s + wn^2)): a real pole at -p, a pair at wn, zeta.
constexpr double kP = 60, kWn = 150, kZeta = 0.5, kK = 1.0, kT = 0.004;
ContinuousTf planted() {
  const double a = 2 * kZeta * kWn, b = kWn * kWn;
  return third_order(0.0, 0.0, kK * kP * b, kP + a, kP * a + b, kP * b);
}

/// Noisy log of `g` behind a one-sample read delay: white unit input, white output noise at
/// `snr_db` (variance ratio).
void make_log(const ContinuousTf& g, std::size_t n, double snr_db, std::vector<double>& u, std::vector<double>& y,
              std::uint64_t seed) {
  u = test::white(n, seed);
  y = g.simulate_zoh(u, kT, 1);
  double var = 0;
  for (double v : y) var += v * v;
  var /= static_cast<double>(n);
  const double sd = std::sqrt(var / std::pow(10.0, snr_db / 10));
  const auto e = test::white(n, seed + 1000);
  for (std::size_t k = 0; k < n; ++k) y[k] += sd * e[k];
}

/// Brute-force -3 dB bandwidth: the first w (from 0.01 rad/s, steps of 0.1 %, below w_max) where
/// |G(jw)| falls below |G(0)|/sqrt(2), refined by 100 bisections; 0 if there is none.
double bandwidth_by_scan(const ContinuousTf& g, double w_max) {
  const double target = std::abs(g.dc_gain()) / std::sqrt(2.0);
  double lo = 0, hi = 0;
  for (double w = 0.01; w < w_max; w *= 1.001)
    if (std::abs(g(cd(0, w))) < target) {
      hi = w;
      lo = w / 1.001;
      break;
    }
  if (hi == 0) return 0;
  for (int i = 0; i < 100; ++i) {
    const double m = 0.5 * (lo + hi);
    (std::abs(g(cd(0, m))) < target ? hi : lo) = m;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST(ThirdOrder, PolesAndBandwidthAgainstBruteForce) {
  const ContinuousTf g = planted();
  const auto p = g.poles();  // sorted by imaginary part descending
  ASSERT_EQ(p.size(), 3u);
  const double wd = kWn * std::sqrt(1 - kZeta * kZeta);
  EXPECT_NEAR(p[0].real(), -kZeta * kWn, 1e-9 * kWn);
  EXPECT_NEAR(p[0].imag(), wd, 1e-9 * kWn);
  EXPECT_EQ(p[1].imag(), 0.0);
  EXPECT_NEAR(p[1].real(), -kP, 1e-9 * kP);
  EXPECT_NEAR(p[2].imag(), -wd, 1e-9 * kWn);
  EXPECT_NEAR(g.dc_gain(), kK, 1e-12);
  // -3 dB: the first w where |G(jw)| falls below |G(0)|/sqrt(2), by a dense scan and bisection.
  const double bw = bandwidth_by_scan(g, 1e4);
  ASSERT_GT(bw, 0);
  EXPECT_NEAR(g.bandwidth_3db(), bw, 1e-9 * bw);
  // A zero in the numerator: the closed-form bandwidth matches the scan too.
  const ContinuousTf gz = third_order(2.0, -30.0, 5e5, 300, 4e4, 1.5e6);
  const double bwz = bandwidth_by_scan(gz, 1e5);
  ASSERT_GT(bwz, 0);
  EXPECT_NEAR(gz.bandwidth_3db(), bwz, 1e-9 * bwz);
}

TEST(ThirdOrder, ZohSimulationAndResponseAgainstBruteForce) {
  const ContinuousTf g = third_order(1.5, -40.0, kK * kP * kWn * kWn, kP + 2 * kZeta * kWn,
                                     kP * 2 * kZeta * kWn + kWn * kWn, kP * kWn * kWn);
  const auto u = test::white(200, 7);
  const int delay = 2;
  const auto y = g.simulate_zoh(u, kT, delay);
  // RK4 on x' = A x + B u (controllable canonical form), input held over each sample, 400 substeps.
  const double a2 = g.den[1], a1 = g.den[2], a0 = g.den[3];
  double x[3] = {0, 0, 0};
  const int sub = 400;
  const double h = kT / sub;
  auto f = [&](const double* s, double in, double* d) {
    d[0] = s[1];
    d[1] = s[2];
    d[2] = -a0 * s[0] - a1 * s[1] - a2 * s[2] + in;
  };
  double ymax = 0;
  for (double v : y) ymax = std::max(ymax, std::abs(v));
  for (std::size_t k = 0; k < u.size(); ++k) {
    const double yk = g.num[2] * x[0] + g.num[1] * x[1] + g.num[0] * x[2];
    EXPECT_NEAR(y[k], yk, 1e-9 * ymax) << "sample " << k;
    const double in = k >= static_cast<std::size_t>(delay) ? u[k - static_cast<std::size_t>(delay)] : 0.0;
    for (int i = 0; i < sub; ++i) {
      double k1[3], k2[3], k3[3], k4[3], t[3];
      f(x, in, k1);
      for (int j = 0; j < 3; ++j) t[j] = x[j] + 0.5 * h * k1[j];
      f(t, in, k2);
      for (int j = 0; j < 3; ++j) t[j] = x[j] + 0.5 * h * k2[j];
      f(t, in, k3);
      for (int j = 0; j < 3; ++j) t[j] = x[j] + h * k3[j];
      f(t, in, k4);
      for (int j = 0; j < 3; ++j) x[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
    }
  }
  // The ZOH response is the DTFT of the simulated impulse response (decayed to 1e-30 by 2000 samples).
  std::vector<double> imp(2000, 0.0);
  imp[0] = 1.0;
  const auto hk = g.simulate_zoh(imp, kT, delay);
  const std::vector<double> omega = {1.0, 50.0, 150.0, 400.0, 700.0};
  const auto H = g.response_zoh(omega, kT, delay);
  for (std::size_t i = 0; i < omega.size(); ++i) {
    cd s = 0;
    for (std::size_t k = 0; k < hk.size(); ++k) s += hk[k] * std::polar(1.0, -omega[i] * kT * static_cast<double>(k));
    EXPECT_NEAR(std::abs(H[i] - s), 0.0, 1e-10 * std::abs(s)) << "w = " << omega[i];
  }
}

TEST(ThirdOrder, PlantedRecoveredAndSecondOrderFailsWhiteness) {
  std::vector<double> u, y;
  make_log(planted(), 8000, 30, u, y, 11);  // 32 s at 4 ms
  ActuatorIdentOptions o;
  o.max_delay = 3;
  const ActuatorIdentResult r = identify_actuator(u, y, kT, o);
  // AIC selects the planted order and dead time.
  EXPECT_EQ(r.selected_order(), 3);
  EXPECT_EQ(r.delay_samples, 1);
  const ContinuousSummary& m = r.third;
  EXPECT_EQ(m.delay, 1);
  ASSERT_TRUE(m.accepted) << m.reason;
  ASSERT_EQ(m.poles.size(), 3u);
  ASSERT_EQ(m.pole_std.size(), 3u);
  // Recovery within the noise: each pole part and the DC gain within 4 standard deviations of
  // the output-error covariance (Ljung 9.17; at 30 dB SNR over 8000 samples the sd are ~1 % of
  // the values, so the bound is tight enough to fail a wrong model), and the sd themselves small.
  const auto truth = planted().poles();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(m.poles[i].real(), truth[i].real(), 4 * m.pole_std[i].real() + 1e-9) << "pole " << i;
    EXPECT_NEAR(m.poles[i].imag(), truth[i].imag(), 4 * m.pole_std[i].imag() + 1e-9) << "pole " << i;
    EXPECT_LT(m.pole_std[i].real(), 0.05 * std::abs(truth[i])) << "pole " << i;
  }
  EXPECT_NEAR(m.dc_gain, kK, 4 * m.dc_gain_std);
  EXPECT_LT(m.dc_gain_std, 0.02);
  EXPECT_GT(m.fit_percent, 90.0);
  // Residual analysis: the second-order model leaves structure (not white), the third does not.
  EXPECT_FALSE(r.second.residuals.whiteness_pass) << "max |r_e| " << r.second.residuals.max_autocorrelation;
  EXPECT_TRUE(m.residuals.whiteness_pass) << "max |r_e| " << m.residuals.max_autocorrelation;
  EXPECT_TRUE(m.residuals.independence_pass);
  // The AIC of the selection is the least of every continuous candidate's, and it is order 3's.
  ASSERT_GE(r.best_continuous, 0);
  for (const auto& c : r.candidates)
    if (c.family == "continuous") {
      EXPECT_LE(r.candidates[static_cast<std::size_t>(r.best_continuous)].aic, c.aic);
    }
  // Held-out validation of the third-order model on a fresh log of the same system.
  std::vector<double> uv, yv;
  make_log(planted(), 3000, 30, uv, yv, 12);
  const ValidationFits v = validate_actuator(r, uv, yv);
  EXPECT_GT(v.third, v.second);
  EXPECT_GT(v.third, 90.0);
  // A Bode band exists for the third order (covariance available).
  ASSERT_EQ(m.covariance.size(), 36u);
  const BodeBand b = bode_band(m, {10.0, 100.0}, kT, m.delay);
  EXPECT_GT(b.magnitude_std[0], 0.0);
}

// Seeds 26 (F1) and 21 (F2) are logs where the plain AIC minimum is order 3 (a lightly damped
// pole pair with zeros 0.01 % away, a real pole with a zero 2 % away): the cancellation check
// must bring the selection back to the planted order.
TEST(ThirdOrder, AicSelectsThePlantedOrder) {
  for (auto [f, seed] : {std::pair{ThesisFilter::kF1, 5}, std::pair{ThesisFilter::kF1, 26},
                         std::pair{ThesisFilter::kF2, 5}, std::pair{ThesisFilter::kF2, 21}}) {
    SCOPED_TRACE(seed);
    SynthActuatorOptions s;
    s.filter = f;
    s.duration = 20;
    s.seed = static_cast<std::uint64_t>(seed);
    const SynthActuatorLog log = synth_actuator(s);
    ActuatorIdentOptions o;
    o.max_delay = 3;
    const ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], s.sample_time, o);
    const int planted_order = f == ThesisFilter::kF1 ? 1 : 2;
    EXPECT_EQ(r.selected_order(), planted_order);
    EXPECT_EQ(r.delay_samples, 1);
    EXPECT_EQ(select_common_order({&r}), planted_order);
    EXPECT_TRUE(r.continuous(planted_order).pole_zero_cancellation.empty());
    if (seed == 26 || seed == 21) {
      EXPECT_FALSE(r.third.pole_zero_cancellation.empty());
    }
  }
}

// A pole faster than the Nyquist frequency pi/T cannot be resolved from samples at T: a planted
// second-order filter (wn = 30 rad/s, zeta = 0.4) in series with a real pole at 5000 rad/s
// (Nyquist at T = 4 ms: 785 rad/s). Whatever the third-order fit returns, the flag is set exactly
// when one of its poles is beyond pi/T, a flagged order is never selected, and the selection is
// the planted second order.
TEST(ThirdOrder, PoleBeyondNyquistIsFlaggedAndNotSelected) {
  const double wn = 30, zeta = 0.4, pf = 5000;
  const double a = 2 * zeta * wn, b = wn * wn;
  const ContinuousTf g = third_order(0.0, 0.0, pf * b, pf + a, pf * a + b, pf * b);
  for (std::uint64_t seed : {7u, 8u, 9u}) {
    SCOPED_TRACE(seed);
    std::vector<double> u, y;
    make_log(g, 6000, 30, u, y, seed);
    ActuatorIdentOptions o;
    o.max_delay = 3;
    const ActuatorIdentResult r = identify_actuator(u, y, kT, o);
    for (int m = 1; m <= 3; ++m) {
      bool beyond = false;
      for (auto p : r.continuous(m).poles) beyond = beyond || std::abs(p) > std::numbers::pi / kT;
      EXPECT_EQ(!r.continuous(m).pole_beyond_nyquist.empty(), beyond) << "order " << m;
      if (beyond) {
        EXPECT_NE(r.selected_order(), m);
      }
    }
    EXPECT_EQ(r.selected_order(), 2);
    EXPECT_EQ(select_common_order({&r}), 2);
  }
}
