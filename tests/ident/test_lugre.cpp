// LuGre dynamic friction (B.3): steady state equals the static model, integrator convergence,
// the explicit-Euler sample-time bound, and the fit of sigma0, sigma1 with the static part fixed.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "teletune/ident/lugre.hpp"

using namespace teletune;
using namespace teletune::ident;

TEST(Lugre, SteadySlidingEqualsStaticModel) {
  const auto m = table_b1_model();
  const LugreParams p{500.0, 2.0};
  for (double v : {-3.0, -0.2, 0.05, 0.7, 5.0}) {
    std::vector<double> q(4000, 0.3), qd(4000, v);
    const auto f = lugre_friction(m, p, q, qd, 0.004, 10);
    EXPECT_NEAR(f.back(), stribeck_spring_torque(m, 0.3, v), 1e-9) << v;
  }
}

TEST(Lugre, SubstepsConverge) {
  const auto m = table_b1_model();
  const LugreParams p{300.0, 1.0};
  std::vector<double> q, qd;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 0.004;
    qd.push_back(0.5 * std::sin(2 * M_PI * 0.5 * t));
    q.push_back(-0.5 / (M_PI) * std::cos(2 * M_PI * 0.5 * t));
  }
  const auto a = lugre_friction(m, p, q, qd, 0.004, 20), b = lugre_friction(m, p, q, qd, 0.004, 200);
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  EXPECT_LT(e, 2e-3);
}

TEST(Lugre, EulerStabilityBound) {
  const auto m = table_b1_model();
  const LugreParams p{200.0, 0.0};
  const double v = 8.0;
  std::vector<double> qd = {v};
  const LugreStability s = lugre_stability(m, p, qd, 0.004);
  const double g = m.positive.tau_c + (m.positive.tau_s - m.positive.tau_c) * std::exp(-m.positive.alpha * v);
  EXPECT_NEAR(s.dt_max_euler, 2 * g / (p.sigma0 * v), 1e-12);
  EXPECT_FALSE(s.euler_stable);  // 4 ms is too long for sigma0 = 200 at 8 rad/s
  // Explicit Euler on z at constant speed: bounded just below the bound, divergent just above.
  auto run = [&](double dt) {
    double z = 0;
    for (int k = 0; k < 2000; ++k) z += dt * (v - p.sigma0 * v * z / g);
    return std::abs(z);
  };
  EXPECT_LT(run(0.98 * s.dt_max_euler), 1.0);
  EXPECT_GT(run(1.02 * s.dt_max_euler), 1e3);
}

TEST(Lugre, FitSigmasWithStaticPartFixed) {
  SynthJoint j;
  SynthFrictionOptions o;
  o.duration = 20;
  o.dt = 0.001;
  const LugreParams truth{200.0, 1.0};
  const auto L = synth_lugre_log(j, truth, o);
  FrictionData d;
  d.q = L.q;
  d.qd = L.qd;
  for (std::size_t i = 0; i < L.q.size(); ++i) d.tau_f.push_back(L.tau[i] - j.inertia * L.qdd[i]);
  LugreFitOptions fo;
  fo.start = {50.0, 0.3};
  const LugreFitResult r = fit_lugre_sigmas(j.model, d, o.dt, fo);
  std::printf("sigma0 %.4g (truth 200) sigma1 %.4g (truth 1), RMS %.3g vs static %.3g, Euler dt_max %.3g s\n",
              r.params.sigma0, r.params.sigma1, r.rms, r.rms_static, r.stability.dt_max_euler);
  EXPECT_NEAR(r.params.sigma0, 200.0, 20.0);
  EXPECT_NEAR(r.params.sigma1, 1.0, 0.2);
  EXPECT_LT(r.rms, r.rms_static);
}

TEST(Lugre, RejectsBadArguments) {
  const auto m = table_b1_model();
  std::vector<double> q(3, 0.0), qd(3, 0.1);
  EXPECT_THROW(lugre_friction(m, {0.0, 1.0}, q, qd, 0.004), std::invalid_argument);
  EXPECT_THROW(lugre_friction(m, {1.0, 1.0}, q, qd, 0.0), std::invalid_argument);
  SynthFrictionOptions o;
  o.experiment = SynthExperiment::kSweep;
  EXPECT_THROW(synth_lugre_log(SynthJoint{}, LugreParams{}, o), std::invalid_argument);
}
