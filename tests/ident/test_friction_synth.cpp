// Synthetic friction logs: Table B.1 / Table 6.1 parameters, seeded reproducibility, consistency of
// the logged torque with the model (tau - J qdd = tau_f exactly when noise-free), stick phases,
// constant-speed sweep, spline derivatives against finite differences, noise level.
#include <cmath>

#include <gtest/gtest.h>

#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/synth_friction.hpp"

using namespace teletune;
using namespace teletune::ident;

TEST(FrictionSynth, TableValues) {
  const auto m = table_b1_model();
  EXPECT_DOUBLE_EQ(m.positive.kappa, 0.0214);
  EXPECT_DOUBLE_EQ(m.negative.kappa, 0.0253);
  EXPECT_DOUBLE_EQ(m.positive.tau_c, 0.1386);
  EXPECT_DOUBLE_EQ(m.negative.tau_c, -0.1008);
  EXPECT_DOUBLE_EQ(m.positive.tau_s, 0.1714);
  EXPECT_DOUBLE_EQ(m.negative.tau_s, -0.1870);
  EXPECT_DOUBLE_EQ(m.positive.alpha, 4.0);
  EXPECT_DOUBLE_EQ(m.negative.alpha, 4.0);
  EXPECT_DOUBLE_EQ(m.positive.eta, 0.0183);
  EXPECT_DOUBLE_EQ(m.negative.eta, 0.0147);
  EXPECT_DOUBLE_EQ(m.qd_threshold, 0.005);
  const auto arm = synthetic_arm();
  ASSERT_EQ(arm.size(), 7u);
  EXPECT_DOUBLE_EQ(arm[1].model.positive.kappa, 1.4214);  // Table 6.1 joint 2
  EXPECT_DOUBLE_EQ(arm[2].model.negative.tau_c, -0.35);   // joint 3
  EXPECT_DOUBLE_EQ(arm[6].model.negative.kappa, 0.0436);  // joint 7
  for (const auto& j : arm) EXPECT_EQ(control::friction_model_error(j.model), nullptr);
}

TEST(FrictionSynth, SeededAndReproducible) {
  SynthFrictionOptions o;
  o.noise_tau = 0.005;
  o.duration = 5;
  const auto a = synth_friction_log(SynthJoint{}, o), b = synth_friction_log(SynthJoint{}, o);
  EXPECT_EQ(a.tau, b.tau);
  o.seed = 2;
  const auto c = synth_friction_log(SynthJoint{}, o);
  EXPECT_NE(a.tau, c.tau);
  EXPECT_EQ(a.q, c.q);  // noise on the torque only
}

TEST(FrictionSynth, TorqueExperimentConsistentWithModel) {
  SynthJoint j;
  SynthFrictionOptions o;
  const auto L = synth_friction_log(j, o);
  std::size_t stuck = 0, moving = 0;
  for (std::size_t i = 0; i < L.t.size(); ++i) {
    EXPECT_NEAR(L.tau[i] - j.inertia * L.qdd[i], L.tau_f[i], 1e-12);
    if (L.qd[i] == 0) {
      ++stuck;
      // Stuck: the torque stays inside the break-away band (spring included).
      const double Q = L.q[i];
      EXPECT_LE(L.tau[i], j.model.positive.tau_s + j.model.positive.eta * Q + 1e-2);
      EXPECT_GE(L.tau[i], j.model.negative.tau_s + j.model.negative.eta * Q - 1e-2);
    } else {
      ++moving;
      EXPECT_NEAR(L.tau_f[i], stribeck_spring_torque(j.model, L.q[i], L.qd[i]), 1e-12);
    }
  }
  EXPECT_GT(stuck, 100u);
  EXPECT_GT(moving, 5000u);
  // The thesis's experiment reaches about 8 rad/s (B.1).
  double vmax = 0;
  for (double v : L.qd) vmax = std::max(vmax, std::abs(v));
  EXPECT_GT(vmax, 6.0);
  EXPECT_LT(vmax, 10.0);
}

TEST(FrictionSynth, SweepHasConstantSpeedSegments) {
  SynthFrictionOptions o;
  o.experiment = SynthExperiment::kSweep;
  const auto L = synth_friction_log(SynthJoint{}, o);
  std::size_t cruise = 0;
  for (std::size_t i = 0; i < L.t.size(); ++i)
    if (L.qdd[i] == 0.0 && L.qd[i] != 0.0) {
      ++cruise;
      EXPECT_NEAR(std::abs(L.qd[i]), o.sweep_speed, 1e-12);
    }
  EXPECT_GT(cruise, L.t.size() / 2);
  double qmin = 0, qmax = 0;
  for (double q : L.q) qmin = std::min(qmin, q), qmax = std::max(qmax, q);
  EXPECT_NEAR(qmin, -o.sweep_range, 1e-9);
  EXPECT_NEAR(qmax, o.sweep_range, 1e-9);
}

TEST(FrictionSynth, SplineDerivativesMatchFiniteDifferences) {
  SynthFrictionOptions o;
  o.experiment = SynthExperiment::kSpline;
  o.dt = 0.001;
  o.duration = 10;
  const auto L = synth_friction_log(SynthJoint{}, o);
  for (std::size_t i = 1; i + 1 < L.t.size(); ++i) {
    // Skip the knots (qdd of a Catmull-Rom spline jumps there).
    if (std::abs(std::remainder(L.t[i], o.spline_knot_interval)) < 2 * o.dt) continue;
    EXPECT_NEAR((L.q[i + 1] - L.q[i - 1]) / (2 * o.dt), L.qd[i], 1e-4);
    EXPECT_NEAR((L.qd[i + 1] - L.qd[i - 1]) / (2 * o.dt), L.qdd[i], 1e-4);
  }
}

TEST(FrictionSynth, NoiseLevel) {
  SynthFrictionOptions o;
  o.experiment = SynthExperiment::kSpline;
  o.noise_tau = 0.005;
  const auto clean = [&] {
    SynthFrictionOptions c = o;
    c.noise_tau = 0;
    return synth_friction_log(SynthJoint{}, c);
  }();
  const auto L = synth_friction_log(SynthJoint{}, o);
  double s = 0;
  for (std::size_t i = 0; i < L.t.size(); ++i) s += std::pow(L.tau[i] - clean.tau[i], 2);
  EXPECT_NEAR(std::sqrt(s / static_cast<double>(L.t.size())), 0.005, 0.0003);
}

TEST(FrictionSynth, OptionsValidated) {
  EXPECT_EQ(SynthFrictionOptions{}.validate(), "");
  SynthFrictionOptions o;
  o.dt = 0;
  EXPECT_THROW(synth_friction_log(SynthJoint{}, o), std::invalid_argument);
  EXPECT_EQ(synth_experiment_from_string("sweep"), SynthExperiment::kSweep);
  EXPECT_THROW(synth_experiment_from_string("x"), std::invalid_argument);
}
