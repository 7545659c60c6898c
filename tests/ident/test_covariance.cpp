// Parameter covariance of the output-error fit against the spread of the estimates over seeded
// noise realisations (Monte Carlo), and the delta method against a closed-form derivative.
#include <cmath>

#include <gtest/gtest.h>

#include "signals.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/tf_fit.hpp"

using namespace teletune::ident;

TEST(Covariance, FirstOrderPoleAndGainMatchMonteCarlo) {
  // K/(s+p), K = 50, p = 40, T = 4 ms, 1500 samples, output noise sd 0.05 (about 25 dB).
  const double Ts = 0.004;
  const auto u = test::white(1500, 61);
  const ContinuousTf G = first_order(50, 40);
  const auto y0 = G.simulate_zoh(u, Ts, 1);
  OeFitOptions o;
  o.multi_start = false;
  const int runs = 150;
  double mK = 0, sK = 0, mp = 0, sp = 0, fK = 0, fp = 0, fdc = 0, mdc = 0, sdc = 0;
  for (int s = 0; s < runs; ++s) {
    const auto e = test::white(u.size(), 100 + s);
    std::vector<double> y(u.size());
    for (std::size_t k = 0; k < y.size(); ++k) y[k] = y0[k] + 0.05 * e[k];
    const OeFitResult f = fit_output_error(u, y, Ts, 1, 1, o);
    const auto C = oe_covariance(u, y, Ts, 1, f.tf);
    ASSERT_EQ(C.size(), 4u);
    const double K = f.tf.num[0], p = f.tf.den[1];
    mK += K / runs, sK += K * K / runs, mp += p / runs, sp += p * p / runs;
    mdc += f.tf.dc_gain() / runs, sdc += f.tf.dc_gain() * f.tf.dc_gain() / runs;
    fK += std::sqrt(C[0]) / runs, fp += std::sqrt(C[3]) / runs;
    fdc += delta_method_std(f.tf, C, [](const ContinuousTf& g) { return g.dc_gain(); }) / runs;
    if (s == 0) {
      // Delta method against the closed form: dc = K/p, grad = (1/p, -K/p^2).
      const double g0 = 1 / p, g1 = -K / (p * p);
      const double closed = std::sqrt(g0 * g0 * C[0] + 2 * g0 * g1 * C[1] + g1 * g1 * C[3]);
      EXPECT_NEAR(delta_method_std(f.tf, C, [](const ContinuousTf& g) { return g.dc_gain(); }), closed, 1e-6 * closed);
    }
  }
  const double sdK = std::sqrt(sK - mK * mK), sdp = std::sqrt(sp - mp * mp), sddc = std::sqrt(sdc - mdc * mdc);
  std::printf("sd K: formula %.4g, Monte Carlo %.4g; sd p: %.4g, %.4g; sd dc: %.4g, %.4g\n", fK, sdK, fp, sdp, fdc,
              sddc);
  // 150 runs: the sample sd is within about +-12 % (2 sigma) of the true one, plus the
  // asymptotic formula's own error at N = 1500.
  EXPECT_NEAR(fK, sdK, 0.2 * sdK);
  EXPECT_NEAR(fp, sdp, 0.2 * sdp);
  EXPECT_NEAR(fdc, sddc, 0.2 * sddc);
}

TEST(Covariance, SummaryAndBodeBand) {
  const double Ts = 0.004;
  const auto u = test::white(3000, 71), e = test::white(3000, 72);
  const ContinuousTf G = second_order(0, 2.486e4, 304.3, 2.486e4);
  auto y = G.simulate_zoh(u, Ts, 1);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] += 0.02 * e[k];
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  const ActuatorIdentResult r = identify_actuator(u, y, Ts, o);
  ASSERT_EQ(r.second.covariance.size(), 16u);
  ASSERT_EQ(r.second.pole_std.size(), 2u);
  EXPECT_GT(r.second.pole_std[0].real(), 0);
  EXPECT_GT(r.second.dc_gain_std, 0);
  EXPECT_LT(r.second.dc_gain_std, 0.01);  // 3000 samples at ~35 dB
  // The true poles lie within 4 sd of the estimates.
  const auto p0 = G.poles();
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_LT(std::abs(r.second.poles[i].real() - p0[i].real()), 4 * r.second.pole_std[i].real());
    EXPECT_LT(std::abs(r.second.poles[i].imag() - p0[i].imag()), 4 * r.second.pole_std[i].imag());
  }
  const BodeBand b = bode_band(r.second, r.spectrum.omega, Ts, 1);
  ASSERT_EQ(b.magnitude.size(), r.spectrum.omega.size());
  EXPECT_NEAR(b.z, 2.5758293035489004, 1e-12);
  // The true magnitude lies in the 99 % band at (nearly) every frequency.
  const auto H = G.response_zoh(r.spectrum.omega, Ts, 1);
  int inside = 0;
  for (std::size_t k = 0; k < H.size(); ++k)
    inside += std::abs(std::abs(H[k]) - b.magnitude[k]) <= b.z * b.magnitude_std[k] + 1e-15;
  EXPECT_GE(inside, static_cast<int>(0.9 * static_cast<double>(H.size())));
}
