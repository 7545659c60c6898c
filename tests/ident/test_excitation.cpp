// Persistence of excitation (closed-form orders of sums of sinusoids, the recursive Gram matrix
// against a brute-force one) and the rejection of models the data cannot support.
#include <cmath>
#include <numbers>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "signals.hpp"
#include "teletune/core/error.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/excitation.hpp"
#include "teletune/ident/synth_actuator.hpp"

using namespace teletune::ident;
constexpr double kPi = std::numbers::pi;

namespace {
std::vector<double> sines(std::size_t n, std::vector<double> w, double offset = 0) {
  std::vector<double> u(n, offset);
  for (std::size_t k = 0; k < n; ++k)
    for (double f : w) u[k] += std::sin(f * static_cast<double>(k) + 0.3 * f);
  return u;
}
}  // namespace

TEST(Excitation, OrdersOfSinusoidsAndNoise) {
  // A sum of s sinusoids (0 < w < pi) is persistently exciting of order 2s, one more with a mean.
  EXPECT_EQ(persistence_of_excitation(sines(3000, {0.3})).pe_order, 2);
  EXPECT_EQ(persistence_of_excitation(sines(3000, {0.3}, 0.5)).pe_order, 3);
  EXPECT_EQ(persistence_of_excitation(sines(3000, {0.3, 1.1})).pe_order, 4);
  EXPECT_EQ(persistence_of_excitation(sines(3000, {0.3, 1.1, 2.0})).pe_order, 6);
  EXPECT_EQ(persistence_of_excitation(std::vector<double>(100, 2.0)).pe_order, 1);
  const Excitation w = persistence_of_excitation(test::white(3000, 2), {.order = 12, .rank_tolerance = 1e-8});
  EXPECT_EQ(w.pe_order, 12);
  EXPECT_EQ(w.tested, 12);
  EXPECT_DOUBLE_EQ(w.eigenvalue_ratios.front(), 1.0);
  EXPECT_GT(w.eigenvalue_ratios.back(), 0.5);  // white: G close to N I
  EXPECT_THROW(persistence_of_excitation(std::vector<double>(11, 1.0)), teletune::InputError);
  EXPECT_THROW(persistence_of_excitation(w.eigenvalue_ratios, {.order = 0, .rank_tolerance = 1e-8}),
               teletune::UsageError);
}

TEST(Excitation, RecursiveGramMatchesBruteForce) {
  // The eigenvalues of the O(N n + n^2) Gram matrix against those of Phi^T Phi built row by row.
  const auto u = test::white(400, 9);
  const int n = 7;
  Eigen::MatrixXd Phi(400 - n + 1, n);
  for (int k = n - 1; k < 400; ++k)
    for (int i = 0; i < n; ++i) Phi(k - n + 1, i) = u[static_cast<std::size_t>(k - i)];
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Phi.transpose() * Phi, Eigen::EigenvaluesOnly);
  const Excitation e = persistence_of_excitation(u, {.order = n, .rank_tolerance = 1e-8});
  for (int i = 0; i < n; ++i)
    EXPECT_NEAR(e.eigenvalue_ratios[static_cast<std::size_t>(i)], es.eigenvalues()(n - 1 - i) / es.eigenvalues()(n - 1),
                1e-12);
}

TEST(Excitation, SineOnlyExcitationRejectsFirAndSecondOrder) {
  // One sine through F2 with 30 dB of output noise: two parameters (a gain and a phase at one
  // frequency) are identifiable, the 4-tap FIR and the 4-parameter second-order model are not.
  const double Ts = 0.004;
  const std::vector<double> u = sines(5000, {2 * kPi * 3 * Ts});
  std::vector<double> y = thesis_filter(ThesisFilter::kF2).simulate_zoh(u, Ts, 1);
  const auto noise = test::white(y.size(), 4);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] += 0.02 * noise[k];
  ActuatorIdentOptions o;
  o.fixed_delay = 1;  // the search would only repeat the fits (and the second order takes long here)
  const ActuatorIdentResult r = identify_actuator(u, y, Ts, o);
  EXPECT_EQ(r.excitation.pe_order, 2);
  EXPECT_FALSE(r.fir.accepted);
  EXPECT_NE(r.fir.reason.find("persistently exciting of order 2"), std::string::npos) << r.fir.reason;
  EXPECT_FALSE(r.second.accepted);
  EXPECT_TRUE(r.first.accepted) << r.first.reason;
  EXPECT_TRUE(r.any_accepted());
  EXPECT_EQ(r.status, IdentStatus::kWarning);
}

TEST(Excitation, OutputUnrelatedToTheInputRejectsEveryModel) {
  // y = 5 + noise, independent of a white u: no model fits better than the mean.
  const auto u = test::white(3000, 21), n = test::white(3000, 22);
  std::vector<double> y(n.size());
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = 5 + n[k];
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  const ActuatorIdentResult r = identify_actuator(u, y, 0.004, o);
  EXPECT_EQ(r.excitation.pe_order, 6);
  for (const auto* why : {&r.fir.reason, &r.first.reason, &r.second.reason})
    EXPECT_NE(why->find("worse than the mean"), std::string::npos) << *why;
  EXPECT_FALSE(r.any_accepted());
}

TEST(Excitation, ExplodingTapsAreRejected) {
  // A sine plus a trace (1e-7) of white noise, the excitation check switched off (tolerance
  // 1e-15): the FIR regression is full rank but so ill-conditioned that 30 dB of output noise
  // drives the taps to a gain far beyond the sine's band (fir_gain_check: the ratio of the peak
  // gain to the gain over the band holding 99 % of the input power is above 10). The same with
  // the check on is rejected for the excitation too; with a white input everything is accepted.
  const double Ts = 0.004;
  std::vector<double> u = sines(5000, {2 * kPi * 3 * Ts});
  const auto w = test::white(u.size(), 5);
  for (std::size_t k = 0; k < u.size(); ++k) u[k] += 1e-7 * w[k];
  std::vector<double> y = thesis_filter(ThesisFilter::kF2).simulate_zoh(u, Ts, 1);
  const auto noise = test::white(y.size(), 6);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] += 0.02 * noise[k];
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  o.pe_rank_tolerance = 1e-15;
  const ActuatorIdentResult r = identify_actuator(u, y, Ts, o);
  double l1 = 0;
  for (double h : r.fir.model.taps) l1 += std::abs(h);
  std::printf("sum |h| = %.3g, fit %.4g %%, gain ratio %.3g\n", l1, r.fir.fit_percent, r.fir.gain_check.ratio);
  EXPECT_FALSE(r.fir.accepted);
  EXPECT_GT(r.fir.gain_check.ratio, 10.0);
  EXPECT_NE(r.fir.reason.find("taps explode"), std::string::npos) << r.fir.reason;
  o.pe_rank_tolerance = 1e-8;
  const ActuatorIdentResult r1 = identify_actuator(u, y, Ts, o);
  EXPECT_FALSE(r1.fir.accepted);
  EXPECT_NE(r1.fir.reason.find("persistently exciting"), std::string::npos) << r1.fir.reason;

  SynthActuatorOptions s;
  s.duration = 10;
  const SynthActuatorLog log = synth_actuator(s);
  const ActuatorIdentResult r2 = identify_actuator(log.input[0], log.output[0], s.sample_time, o);
  EXPECT_TRUE(r2.fir.accepted) << r2.fir.reason;
  EXPECT_TRUE(r2.first.accepted) << r2.first.reason;
  EXPECT_TRUE(r2.second.accepted) << r2.second.reason;
}
