// Z-width of a sampled virtual wall: closed forms (Colgate-Brown, one-sample delay, the dirty
// derivative at Nyquist, the ZOH quadratic's Jury bound), and the brute-force simulation grid
// (energy test for passivity, decay test for stability) on both sides of the predicted boundary.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "teletune/haptic/wall_simulation.hpp"
#include "teletune/haptic/zwidth.hpp"

using namespace teletune::haptic;
constexpr double kPi = std::numbers::pi;

namespace {
HapticDevice colgate() { return HapticDevice{}; }  // m = 0.1 kg, b = 1 N s/m, T = 1 ms

// Stability bound of m x'' + b x' = -K x_k under ZOH, derived independently: with tau = m/b,
// a = e^{-T/tau}, ZOH{1/(s(m s + b))} = (c1 z + c0)/(b (z - 1)(z - a)), c1 = T - tau(1 - a),
// c0 = tau(1 - a) - T a; the characteristic polynomial z^2 - (1 + a - K c1/b) z + a + K c0/b is
// Schur stable iff (Jury) K c0/b + a < 1 and 2(1 + a) > K (c1 - c0)/b (and K > 0).
double jury_k_max(double m, double b, double T) {
  const double tau = m / b, a = std::exp(-T / tau);
  const double c1 = T - tau * (1 - a), c0 = tau * (1 - a) - T * a;
  return std::min(b * (1 - a) / c0, 2 * b * (1 + a) / (c1 - c0));
}
}  // namespace

TEST(ZWidth, DefaultsAreValidAndBadInputIsNamed) {
  EXPECT_EQ(HapticDevice{}.validate(), "");
  HapticDevice d;
  d.mass = -1;
  EXPECT_NE(d.validate().find("mass must be > 0"), std::string::npos);
  d = {};
  d.velocity = VelocityEstimate::kDirtyDerivative;
  EXPECT_NE(d.validate().find("cut-off"), std::string::npos);
  d = {};
  d.actuator.numerator = {1};
  d.actuator.denominator = {1, -5};  // unstable filter
  EXPECT_NE(d.validate().find("not stable"), std::string::npos);
  d.actuator.denominator = {1};
  EXPECT_NE(d.validate().find("strictly proper"), std::string::npos);
  EXPECT_THROW(k_max(d, 0, Criterion::kPassivity), std::invalid_argument);
}

// Colgate and Brown (1994): b > K T / 2 + |B|; the test case of the issue, k_max_at_b0 = 2000 N/m.
TEST(ZWidth, ColgateBrownPassivityBoundary) {
  const HapticDevice d = colgate();
  const ZWidth z = z_width(d, {Criterion::kPassivity, 11, 0});
  EXPECT_NEAR(z.k_max_at_b0, 2000.0, 2000.0 * 1e-12);
  EXPECT_NEAR(z.b_max_at_k0, 1.0, 1e-12);
  ASSERT_EQ(z.boundary.size(), 11u);
  for (auto [B, K] : z.boundary) EXPECT_NEAR(K, 2 * (d.damping - B) / d.sample_time, 1e-9 * 2000) << "B = " << B;
  // Other devices: the closed form holds across scales.
  for (double m : {0.01, 1.0})
    for (double b : {0.1, 5.0})
      for (double T : {1e-4, 4e-3}) {
        HapticDevice e;
        e.mass = m;
        e.damping = b;
        e.sample_time = T;
        EXPECT_NEAR(k_max(e, 0.3 * b, Criterion::kPassivity), 2 * 0.7 * b / T, 1e-10 * 2 * b / T);
        EXPECT_NEAR(b_max(e, b / T, Criterion::kPassivity), 0.5 * b, 1e-10 * b);
      }
}

// One sample of computation delay: Re{z^-1 (1 - z^-1)} / (1 - cos theta) = 1 + 2 cos theta, at most
// 3 (theta -> 0): b > 3 K T / 2. A dead time of one sample in the actuator is the same loop.
TEST(ZWidth, OneSampleDelayClosedForm) {
  HapticDevice d = colgate();
  d.compute_delay = 1;
  EXPECT_NEAR(k_max(d, 0, Criterion::kPassivity), 2 * d.damping / (3 * d.sample_time), 1e-9 * 667);
  HapticDevice e = colgate();
  e.actuator.dead_samples = 1;
  EXPECT_NEAR(k_max(e, 0, Criterion::kPassivity), k_max(d, 0, Criterion::kPassivity), 1e-9 * 667);
  EXPECT_NEAR(k_max(e, 0, Criterion::kStability), k_max(d, 0, Criterion::kStability), 1e-9 * 667);
}

// Dirty derivative (Tustin): Re{(1 - e^{-j theta}) V} T/(2(1 - cos theta)) = -T beta Re{1/(z - a)},
// largest at theta = pi where it is wc T / 2: passive iff b > (K + B wc) T / 2 (B >= 0).
TEST(ZWidth, DirtyDerivativeClosedForm) {
  HapticDevice d = colgate();
  d.velocity = VelocityEstimate::kDirtyDerivative;
  for (double wc : {30.0, 300.0, 3000.0}) {
    d.velocity_cutoff = wc;
    for (double K : {0.0, 500.0, 1500.0}) {
      const double expect = (2 * d.damping / d.sample_time - K) / wc;
      EXPECT_NEAR(b_max(d, K, Criterion::kPassivity), expect, 1e-9 * expect) << wc << " " << K;
    }
  }
}

// The stability limit against the Jury bound of the ZOH quadratic (about 2003 N/m for the case).
TEST(ZWidth, StabilityMatchesJuryClosedForm) {
  EXPECT_NEAR(k_max(colgate(), 0, Criterion::kStability), jury_k_max(0.1, 1, 1e-3), 1e-9 * 2003);
  EXPECT_NEAR(k_max(colgate(), 0, Criterion::kStability), 2003.34, 0.01);
  for (double m : {0.02, 0.5})
    for (double T : {2e-4, 2e-3}) {
      HapticDevice e;
      e.mass = m;
      e.sample_time = T;
      const double kj = jury_k_max(m, 1.0, T);
      EXPECT_NEAR(k_max(e, 0, Criterion::kStability), kj, 1e-8 * kj) << m << " " << T;
      // stability is necessary for passivity here: the passive bound lies below
      EXPECT_LT(k_max(e, 0, Criterion::kPassivity), kj);
    }
}

// The test function itself, ripple term included, against the brute-force energy of a long sampled
// sinusoid x_k = X sin(theta k): the energy absorbed per sample tends to P(theta)(1 - cos theta) X^2 / 2
// (to 1 %: the start, the tail and the sub-step quadrature).
TEST(ZWidth, PassivityFunctionMatchesSimulatedEnergyPerSample) {
  HapticDevice d = colgate();
  d.actuator.numerator = {3000};
  d.actuator.denominator = {1, 3000};
  d.actuator.dead_samples = 2;
  const double K = 300, B = 0.2;
  for (double theta : {0.3, 1.7, 3.0}) {
    const int N = 4000;
    std::vector<double> x(N + 400, 0.0);
    for (int k = 0; k < N; ++k) x[static_cast<std::size_t>(k)] = 1e-3 * std::sin(theta * k);
    const WallEnergy E = wall_energy(d, K, B, x, 32);
    const double s = 1 - std::cos(theta);
    const double predicted = 0.5 * N * passivity_function(d, K, B, theta) * s * 1e-6;
    EXPECT_NEAR(E.absorbed, predicted, 0.01 * std::fabs(predicted)) << theta;
  }
}

namespace {
struct Case {
  std::string name;
  HapticDevice dev;
};
std::vector<Case> grid_cases() {
  std::vector<Case> c;
  c.push_back({"backward difference", colgate()});
  HapticDevice d = colgate();
  d.compute_delay = 1;
  c.push_back({"one-sample delay", d});
  d = colgate();
  d.velocity = VelocityEstimate::kDirtyDerivative;
  d.velocity_cutoff = 300;
  c.push_back({"dirty derivative 300 rad/s", d});
  d = colgate();
  d.actuator.numerator = {2000};
  d.actuator.denominator = {1, 2000};
  d.actuator.dead_samples = 1;
  c.push_back({"first-order actuator + dead time", d});
  d = colgate();
  d.actuator.numerator = {-20, 2.5e5};
  d.actuator.denominator = {1, 700, 2.5e5};
  c.push_back({"second-order actuator", d});
  d = colgate();
  d.actuator.fir_taps = {0.5, 0.3, 0.2};
  c.push_back({"FIR actuator", d});
  return c;
}

// Windowed sampled sinusoids (rest to rest), a wall-contact ramp-and-hold with a Nyquist chatter,
// at a grid of frequencies and two phases: the least energy any of them lets the wall absorb,
// relative to the energy dissipated (negative: energy extracted).
double worst_relative_energy(const HapticDevice& d, double K, double B) {
  double worst = 1e300;
  const int N = 600, tail = 100;
  for (int j = 1; j <= 16; ++j)
    for (double phi : {0.0, kPi / 2}) {
      const double th = kPi * j / 16;
      std::vector<double> x(N + tail, 0.0);
      for (int k = 0; k < N; ++k) {
        const double w = std::pow(std::sin(kPi * k / N), 2);
        x[static_cast<std::size_t>(k)] = 1e-3 * w * std::sin(th * k + phi);
      }
      const WallEnergy E = wall_energy(d, K, B, x, d.actuator.denominator.empty() ? 1 : 16);
      worst = std::min(worst, E.absorbed / E.dissipated);
    }
  {  // contact: press in to 1 mm over 50 samples, hold with a small chatter, release
    std::vector<double> x(N + tail, 0.0);
    for (int k = 0; k < N; ++k) {
      const double ramp = std::min({1.0, k / 50.0, (N - k) / 50.0});
      x[static_cast<std::size_t>(k)] = 1e-3 * ramp + 2e-5 * ramp * ((k % 2) ? 1 : -1);
    }
    const WallEnergy E = wall_energy(d, K, B, x, d.actuator.denominator.empty() ? 1 : 16);
    worst = std::min(worst, E.absorbed / E.dissipated);
  }
  return worst;
}
}  // namespace

// Energy test on a grid: inside the predicted passive region (0.9 K_max) no excitation extracts
// energy; outside (1.1 K_max) one does.
TEST(ZWidth, PassivityBoundaryAgreesWithEnergySimulationGrid) {
  for (const Case& c : grid_cases()) {
    const double bm = b_max(c.dev, 0, Criterion::kPassivity);
    ASSERT_GT(bm, 0) << c.name;
    for (double fb : {0.0, 0.4, 0.8}) {
      const double B = fb * bm;
      const double km = k_max(c.dev, B, Criterion::kPassivity);
      ASSERT_GT(km, 0) << c.name << " B = " << B;
      EXPECT_GE(worst_relative_energy(c.dev, 0.9 * km, B), -1e-9) << c.name << " B = " << B << " K = " << 0.9 * km;
      EXPECT_LT(worst_relative_energy(c.dev, 1.1 * km, B), 0.0) << c.name << " B = " << B << " K = " << 1.1 * km;
    }
  }
}

// Decay test on a grid: from an initial displacement the loop decays at 0.9 K_max and grows at
// 1.1 K_max of the stability bound.
TEST(ZWidth, StabilityBoundaryAgreesWithDecaySimulationGrid) {
  for (const Case& c : grid_cases()) {
    const double bm = b_max(c.dev, 0, Criterion::kStability);
    ASSERT_GT(bm, 0) << c.name;
    for (double fb : {0.0, 0.3}) {
      const double B = fb * bm;
      const double km = k_max(c.dev, B, Criterion::kStability);
      ASSERT_GT(km, 0) << c.name;
      EXPECT_TRUE(wall_decay(c.dev, 0.9 * km, B, 1e-3, 8000).decays()) << c.name << " B = " << B << " K = " << 0.9 * km;
      EXPECT_FALSE(wall_decay(c.dev, 1.1 * km, B, 1e-3, 8000).decays()) << c.name << " B = " << B << " K = " << 1.1 * km;
    }
  }
}

// The spectral radius crosses 1 at the bound found by bisection, and the passive set is inside
// the stable set for the plain Colgate-Brown device.
TEST(ZWidth, BoundsAreWhereTheCriterionChanges) {
  const HapticDevice d = colgate();
  for (double B : {0.0, 0.5, 50.0}) {
    const double ks = k_max(d, B, Criterion::kStability);
    EXPECT_LT(closed_loop_spectral_radius(d, ks * (1 - 1e-9), B), 1.0);
    EXPECT_GT(closed_loop_spectral_radius(d, ks * (1 + 1e-9), B), 1.0);
  }
  const double kp = k_max(d, 0.5, Criterion::kPassivity);
  EXPECT_GE(passivity_margin(d, kp * (1 - 1e-9), 0.5), 0.0);
  EXPECT_LT(passivity_margin(d, kp * (1 + 1e-9), 0.5), 0.0);
  EXPECT_TRUE(renders(d, 0.99 * kp, 0.5, Criterion::kStability));
}

// Cut-off optimum: for passivity b_max = (2b/T - K)/wc decreases with wc, so the best cut-off is
// the range's lower end; the optimiser must find it and match a dense scan under either criterion.
TEST(ZWidth, BestVelocityCutoff) {
  const HapticDevice d = colgate();
  const double K = 1000, lo = 2 * kPi, hi = kPi / d.sample_time;
  const CutoffOptimum p = best_velocity_cutoff(d, K, Criterion::kPassivity, lo, hi);
  EXPECT_TRUE(p.at_bound);
  EXPECT_NEAR(p.cutoff, lo, 1e-9 * lo);
  EXPECT_NEAR(p.b_max, (2 * d.damping / d.sample_time - K) / lo, 1e-8 * p.b_max);
  EXPECT_NEAR(p.b_max_backward, d.damping - K * d.sample_time / 2, 1e-12);
  for (Criterion c : {Criterion::kPassivity, Criterion::kStability}) {
    const CutoffOptimum o = best_velocity_cutoff(d, K, c, lo, hi, 24);
    HapticDevice e = d;
    e.velocity = VelocityEstimate::kDirtyDerivative;
    for (int i = 0; i <= 200; ++i) {
      e.velocity_cutoff = lo * std::pow(hi / lo, i / 200.0);
      EXPECT_LE(b_max(e, K, c), o.b_max * (1 + 1e-9)) << to_string(c) << " wc = " << e.velocity_cutoff;
    }
  }
}

// ---- encoder quantisation (Abbott and Okamura 2005) --------------------------------------------
namespace {
// x0 = Delta - eps (encoder 0, the wall at rest there), then alternately Delta +- eps: the encoder
// reads 0 and Delta in turn, a motion across one count at the Nyquist rate (`above_first`: phase).
std::vector<double> nyquist_cycle(double delta, double eps, int samples, bool above_first) {
  std::vector<double> x{delta - eps};
  for (int k = 0; k < samples; ++k) x.push_back(delta + (((k % 2 == 0) == above_first) ? eps : -eps));
  return x;
}
// The Coulomb friction at which the Nyquist cycle stops extracting energy, measured by brute force:
// without a filter the absorbed energy is exactly A eps + C eps^2 (force terms and friction linear
// in eps, viscous quadratic), so two amplitudes give A; with fc = 0, -A / (2 * moves) is the
// friction per unit travel that would pay for the wall's work. The larger of the two phases.
double measured_threshold(HapticDevice d, double K, double B, int samples) {
  d.coulomb_friction = 0;
  double best = -1;
  for (bool phase : {true, false}) {
    const double e1 = 1e-4 * d.quantum, e2 = 2e-4 * d.quantum;
    const double E1 = wall_energy(d, K, B, nyquist_cycle(d.quantum, e1, samples, phase), 1).absorbed;
    const double E2 = wall_energy(d, K, B, nyquist_cycle(d.quantum, e2, samples, phase), 1).absorbed;
    const double C = (E1 / e1 - E2 / e2) / (e1 - e2), A = E1 / e1 - C * e1;
    const int moves = phase ? samples : samples - 1;
    best = std::max(best, -A / (2.0 * moves));
  }
  return best;
}
double least_absorbed_cycle(const HapticDevice& d, double K, double B, double eps, int samples) {
  return std::min(wall_energy(d, K, B, nyquist_cycle(d.quantum, eps, samples, true), 1).absorbed,
                  wall_energy(d, K, B, nyquist_cycle(d.quantum, eps, samples, false), 1).absorbed);
}
}  // namespace

TEST(ZWidthQuantisation, AbbottOkamuraClosedForm) {
  // Backward difference, no delay: K_max(B) = min(2 (b - |B|) / T, 2 fc / Delta - 2 B / T) (B >= 0).
  HapticDevice d = colgate();
  d.quantum = 1e-5;
  d.coulomb_friction = 0.008;
  for (double B : {0.0, 0.05, 0.1, 0.3}) {
    const double lin = 2 * (d.damping - B) / d.sample_time;
    const double q = 2 * d.coulomb_friction / d.quantum - 2 * B / d.sample_time;
    const double want = std::max(0.0, std::min(lin, q));
    EXPECT_NEAR(k_max(d, B, Criterion::kPassivity), want, 1e-9 * want) << B;
  }
  // No Coulomb friction: no stiffness is passive with quantisation (Abbott and Okamura).
  d.coulomb_friction = 0;
  EXPECT_EQ(k_max(d, 0.0, Criterion::kPassivity), 0.0);
  // The quantisation margin in newtons at a point.
  d.coulomb_friction = 0.01;
  EXPECT_NEAR(quantisation_margin(d, 1000, 0.2), 0.01 - 0.5e-5 * (1000 + 2 * 0.2 / 1e-3), 1e-15);
  // Stability is the linear pole test: unchanged by quantisation.
  HapticDevice e = colgate();
  EXPECT_EQ(k_max(d, 0.0, Criterion::kStability), k_max(e, 0.0, Criterion::kStability));
  d.quantum = -1;
  EXPECT_NE(d.validate().find("quantum"), std::string::npos);
}

TEST(ZWidthQuantisation, CoulombThresholdInTheEnergySimulation) {
  // Backward difference, no delay, B >= 0: fc >= (Delta/2)(K + 2B/T) is necessary and sufficient.
  // The brute-force simulation's threshold matches it to 2/N (the first sample's edge: the
  // velocity history starts at rest); below it the motion across one count extracts energy
  // without bound; above it seeded random motions (steps from 1e-3 to 1e3 counts) absorb energy
  // but for at most the storage K Delta^2 / 8 of the quantised spring at rest at x = 0.
  HapticDevice d = colgate();
  d.quantum = 1e-5;
  const double K = 1500, B = 0.1;  // inside the linear limit 2 (b - B)/T = 1800
  const double fstar = 0.5 * d.quantum * (K + 2 * B / d.sample_time);
  const int N = 4000;
  EXPECT_NEAR(measured_threshold(d, K, B, N), fstar, 2.0 / N * fstar);
  d.coulomb_friction = 0.5 * fstar;
  EXPECT_LT(least_absorbed_cycle(d, K, B, 1e-3 * d.quantum, 2 * N), -10 * K * d.quantum * d.quantum / 8);
  EXPECT_FALSE(renders(d, K, B, Criterion::kPassivity));
  d.coulomb_friction = 1.02 * fstar;
  EXPECT_TRUE(renders(d, K, B, Criterion::kPassivity));
  std::uint64_t s = 12345;
  auto uniform = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  for (int run = 0; run < 40; ++run) {
    std::vector<double> x{0.0};
    const double scale = d.quantum * std::pow(10.0, -3 + 6 * uniform());
    for (int k = 0; k < 3000; ++k) x.push_back(x.back() + scale * (2 * uniform() - 1));
    EXPECT_GE(wall_energy(d, K, B, x, 1).absorbed, -K * d.quantum * d.quantum / 8 * (1 + 1e-9)) << run;
  }
}

TEST(ZWidthQuantisation, GeneralLoopBetweenNecessaryAndSufficient) {
  // Dirty derivative and two samples of computation delay: the prediction uses the sufficient
  // fc >= (Delta/2) ||h||_1; the motion across one count needs fc >= (Delta/2) Gbar(-1) C(-1)
  // (Gbar(-1) = (-1)^n = 1 for n = 2 samples of delay, V(-1) = 2 beta / (1 + a); for odd n it is
  // negative and that motion absorbs energy). The simulation's threshold is the necessary one (to
  // 1e-3: the dirty derivative's start-up transient), below the prediction.
  HapticDevice d = colgate();
  d.quantum = 1e-5;
  d.velocity = VelocityEstimate::kDirtyDerivative;
  d.velocity_cutoff = 300;
  d.compute_delay = 2;
  const double K = 250, B = 0.02;
  const auto c = dirty_derivative_coefficients(d.velocity_cutoff, d.sample_time);
  const double necessary = 0.5 * d.quantum * (K + B * 2 * c.beta / (1 + c.a));
  EXPECT_NEAR(measured_threshold(d, K, B, 4000), necessary, 1e-3 * necessary);
  d.coulomb_friction = 0;
  const double sufficient = -quantisation_margin(d, K, B);
  EXPECT_GE(sufficient, necessary * (1 - 1e-12));
  d.coulomb_friction = sufficient * (1 + 1e-9);
  ASSERT_GE(passivity_margin(d, K, B), 0.0);  // the linear part holds at this (K, B)
  EXPECT_TRUE(renders(d, K, B, Criterion::kPassivity));
  d.coulomb_friction = sufficient * (1 - 1e-6);
  EXPECT_FALSE(renders(d, K, B, Criterion::kPassivity));
}

TEST(ZWidthQuantisation, BoundaryGridIsDecimal) {
  // B_i = i * step without float noise: B = 0.3 is the double nearest 0.3, not 0.30000000000000004.
  HapticDevice d = colgate();
  const ZWidth z = z_width(d, {Criterion::kPassivity, 41, 1.0});
  ASSERT_EQ(z.boundary.size(), 41u);
  for (int i = 0; i < 41; ++i) {
    char want[40];
    std::snprintf(want, sizeof want, "%.12g", i / 40.0);
    EXPECT_EQ(z.boundary[static_cast<std::size_t>(i)].first, std::strtod(want, nullptr)) << i;
  }
  EXPECT_EQ(z.boundary[12].first, 0.3);
  EXPECT_EQ(z.boundary.back().first, 1.0);
}
