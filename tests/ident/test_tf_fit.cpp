// Continuous models: ZOH discretisation against closed-form step responses, discrete frequency
// response against the DTFT of the simulated impulse response, poles and -3 dB bandwidths of the
// thesis's filters, and output-error fits (noise-free exact, noisy within 1 %).
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/fir.hpp"
#include "teletune/ident/synth_actuator.hpp"
#include "teletune/ident/tf_fit.hpp"

using namespace teletune::ident;
using cd = std::complex<double>;

namespace {
const double kT = 0.004;

// Continuous step response at t by partial fractions: G(0) + sum_i N(p_i)/(p_i D'(p_i)) e^{p_i t}.
double step_response(const ContinuousTf& g, double t) {
  double y = g.dc_gain();
  for (cd p : g.poles()) {
    cd n = 0, dd = 0;
    for (double c : g.num) n = n * p + c;
    // D'(p) for a monic polynomial of order 1 or 2.
    dd = g.order() == 1 ? cd(1.0) : 2.0 * p + g.den[1];
    y += std::real(n / (p * dd) * std::exp(p * t));
  }
  return y;
}
}  // namespace

TEST(TfFit, ThesisPolesAndBandwidths) {
  const ContinuousTf F2 = thesis_filter(ThesisFilter::kF2);
  const auto p = F2.poles();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NEAR(p[0].real(), -152.15, 1e-9);
  EXPECT_NEAR(p[0].imag(), 41.357, 1e-3);  // sqrt(4 a0 - a1^2)/2; the text prints 41.28j (typo)
  EXPECT_NEAR(p[1].imag(), -p[0].imag(), 1e-12);
  EXPECT_NEAR(F2.dc_gain(), 1.0, 1e-12);
  const double wb2 = F2.bandwidth_3db();
  EXPECT_NEAR(wb2, 107.7, 0.05);
  EXPECT_NEAR(std::abs(F2(cd(0, wb2))), F2.dc_gain() / std::sqrt(2.0), 1e-12);
  const ContinuousTf F1 = thesis_filter(ThesisFilter::kF1);
  EXPECT_NEAR(F1.bandwidth_3db(), 72.9, 1e-12);  // relative to the DC gain 74.93/72.9
  EXPECT_NEAR(std::abs(F1(cd(0, 72.9))), F1.dc_gain() / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(F1.poles()[0].real(), -72.9, 1e-12);
  // Real-pole second-order model: (s+10)(s+100).
  const auto pr = second_order(0, 1000, 110, 1000).poles();
  EXPECT_NEAR(pr[0].real(), -10, 1e-12);
  EXPECT_NEAR(pr[1].real(), -100, 1e-12);
}

TEST(TfFit, ZohStepResponseMatchesContinuousAtSamples) {
  for (const ContinuousTf& g : {thesis_filter(ThesisFilter::kF1), thesis_filter(ThesisFilter::kF2),
                                second_order(3.0, 1000, 110, 1000)}) {
    const std::vector<double> u(200, 1.0);
    const auto y = g.simulate_zoh(u, kT, 0);
    for (std::size_t k = 0; k < u.size(); ++k)
      EXPECT_NEAR(y[k], step_response(g, static_cast<double>(k) * kT), 1e-11) << k;
    // A delay shifts the output by whole samples.
    const auto y3 = g.simulate_zoh(u, kT, 3);
    for (std::size_t k = 3; k < u.size(); ++k) EXPECT_NEAR(y3[k], y[k - 3], 1e-14);
  }
}

TEST(TfFit, DiscreteResponseMatchesDtftOfImpulseResponse) {
  const ContinuousTf g = thesis_filter(ThesisFilter::kF2);
  std::vector<double> imp(4000, 0.0);
  imp[0] = 1.0;
  const auto h = g.simulate_zoh(imp, kT, 2);
  const std::vector<double> w = {0.0, 10.0, 107.7, 400.0, 780.0};
  const auto H = g.response_zoh(w, kT, 2);
  for (std::size_t i = 0; i < w.size(); ++i) {
    cd acc = 0;
    for (std::size_t k = 0; k < h.size(); ++k)
      acc += h[k] * std::polar(1.0, -w[i] * kT * static_cast<double>(k));
    EXPECT_NEAR(std::abs(acc - H[i]), 0.0, 1e-10) << w[i];
  }
  EXPECT_NEAR(std::abs(H[0]), 1.0, 1e-12);  // ZOH preserves the DC gain
}

TEST(TfFit, NoiseFreeOutputErrorRecoversTheModel) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  std::vector<double> u(5000);
  for (double& v : u) v = n01(rng);
  for (int order : {1, 2}) {
    const ContinuousTf g = thesis_filter(order == 1 ? ThesisFilter::kF1 : ThesisFilter::kF2);
    const auto y = g.simulate_zoh(u, kT, 1);
    const OeFitResult r = fit_output_error(u, y, kT, 1, order);
    ASSERT_EQ(r.tf.order(), order);
    for (std::size_t i = 0; i < g.num.size(); ++i)
      EXPECT_NEAR(r.tf.num[i], g.num[i], 1e-6 * std::abs(g.num.back())) << order;
    for (std::size_t i = 0; i < g.den.size(); ++i)
      EXPECT_NEAR(r.tf.den[i], g.den[i], 1e-6 * g.den.back()) << order;
    EXPECT_GT(fit_percent(y, r.tf.simulate_zoh(u, kT, 1)), 99.999);
  }
}

TEST(TfFit, ArxGuessIsCloseWithoutNoise) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  std::vector<double> u(3000);
  for (double& v : u) v = n01(rng);
  const ContinuousTf g = thesis_filter(ThesisFilter::kF2);
  const auto y = g.simulate_zoh(u, kT, 1);
  ContinuousTf guess;
  ASSERT_TRUE(arx_initial_guess(u, y, kT, 1, 2, guess));
  // Poles are exact (ARX = OE without noise); the zero is not part of the guess.
  EXPECT_NEAR(guess.den[1], g.den[1], 1e-6 * g.den[1]);
  EXPECT_NEAR(guess.den[2], g.den[2], 1e-6 * g.den[2]);
}

TEST(TfFit, NoisyOutputErrorWithinOnePercent) {
  // Seeded random cases: F2 with 30 dB white output noise, 60 s at 4 ms.
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    SynthActuatorOptions o;
    o.seed = seed;
    const SynthActuatorLog log = synth_actuator(o);
    const OeFitResult r = fit_output_error(log.input[0], log.output[0], kT, 1, 2);
    const auto p = r.tf.poles();
    const auto p0 = thesis_filter(ThesisFilter::kF2).poles();
    const double err = std::abs(p[0] - p0[0]) / std::abs(p0[0]);
    std::printf("seed %u: relative pole error %.3g\n", static_cast<unsigned>(seed), err);
    EXPECT_LT(err, 0.01) << seed;
    EXPECT_NEAR(r.tf.dc_gain(), 1.0, 0.01);
  }
}

TEST(TfFit, DefaultsAndValidation) {
  OeFitOptions o;
  EXPECT_EQ(o.max_iterations, 200);
  EXPECT_TRUE(o.multi_start);
  EXPECT_EQ(o.start_selection_samples, 131072u);  // the documented default
  EXPECT_NO_THROW(o.validate());
  o.max_iterations = 0;
  EXPECT_THROW(o.validate(), teletune::UsageError);
  std::vector<double> u(10, 1.0), y(9, 1.0);
  EXPECT_THROW(fit_output_error(u, y, kT, 0, 4), teletune::UsageError);
}

TEST(TfFit, StartSelectionOnAPrefixGivesTheWholeLogOptimum) {
  // A log more than twice start_selection_samples long: the four starts compete on the prefix and
  // only the winner is refined on the whole log. The result must be the optimum of running every
  // start on the whole log (same basin, same minimum), for both orders. The prefix is 16384
  // samples (65 s at 4 ms) instead of the default 131072, the log 300 s instead of 2400 s: the
  // same code path and the same ratio of log to prefix at an eighth of the cost (the reference,
  // four starts on the whole log, took 147 s under ASan+UBSan at 2400 s), and less data to pick
  // the basin from than the default gives.
  SynthActuatorOptions o;
  o.seed = 21;
  o.duration = 300;
  const SynthActuatorLog log = synth_actuator(o);
  OeFitOptions prefix;
  prefix.start_selection_samples = 16384;
  ASSERT_GT(log.input[0].size(), 2 * prefix.start_selection_samples);
  for (int order : {1, 2}) {
    OeFitOptions all;
    all.start_selection_samples = 0;
    const OeFitResult fast = fit_output_error(log.input[0], log.output[0], kT, 1, order, prefix);
    const OeFitResult full = fit_output_error(log.input[0], log.output[0], kT, 1, order, all);
    EXPECT_TRUE(fast.converged) << order;
    EXPECT_NEAR(fast.sse, full.sse, 1e-9 * full.sse) << order;
    // The cost is flat near the optimum (a relative sse change of 1e-12 moves the first-order
    // pole by ~1e-6 relative): two solves of the same minimum stop within 1e-5 of each other.
    const auto pf = fast.tf.poles(), pa = full.tf.poles();
    for (std::size_t i = 0; i < pf.size(); ++i)
      EXPECT_LT(std::abs(pf[i] - pa[i]), 1e-5 * std::abs(pa[i])) << order;
    EXPECT_NEAR(fast.tf.dc_gain(), full.tf.dc_gain(), 1e-6) << order;
  }
}
