// Position-driven dynamic friction (presliding.hpp, lugre.hpp): closed forms, brute-force
// cross-checks, recovery of planted parameters and no degeneration on noisy data.
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "teletune/ident/lugre.hpp"
#include "teletune/ident/presliding.hpp"
#include "teletune/ident/synth_friction.hpp"
#include "friction_motion.hpp"

using namespace teletune;
using namespace teletune::ident;

namespace {

using test::add_noise;
using test::rms_of;
using test::spline_motion;

// Midpoint and half gap of the static branches, as the models use them.
void mid_gap(const control::FrictionModel& m, double q, double qd, double& M, double& D) {
  const double bp = control::detail::friction_branch(m.positive, q, m.q_o, qd);
  const double bn = control::detail::friction_branch(m.negative, q, m.q_o, qd);
  M = 0.5 * (bp + bn);
  D = 0.5 * (bp - bn);
}

}  // namespace

TEST(Presliding, NnlsMatchesEnumerationOfActiveSets) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int k = 1 + trial % 5, m = 12;
    std::vector<double> A(static_cast<std::size_t>(m * k)), b(static_cast<std::size_t>(m));
    for (double& v : A) v = n(rng);
    for (double& v : b) v = n(rng);
    std::vector<double> AtA(static_cast<std::size_t>(k * k), 0.0), Atb(static_cast<std::size_t>(k), 0.0);
    for (int r = 0; r < m; ++r)
      for (int i = 0; i < k; ++i) {
        Atb[static_cast<std::size_t>(i)] += A[static_cast<std::size_t>(r * k + i)] * b[static_cast<std::size_t>(r)];
        for (int j = 0; j < k; ++j)
          AtA[static_cast<std::size_t>(i * k + j)] += A[static_cast<std::size_t>(r * k + i)] * A[static_cast<std::size_t>(r * k + j)];
      }
    auto cost = [&](const std::vector<double>& x) {
      double s = 0;
      for (int r = 0; r < m; ++r) {
        double e = -b[static_cast<std::size_t>(r)];
        for (int i = 0; i < k; ++i) e += A[static_cast<std::size_t>(r * k + i)] * x[static_cast<std::size_t>(i)];
        s += e * e;
      }
      return s;
    };
    const std::vector<double> x = nnls_normal(AtA, Atb, k);
    for (double v : x) EXPECT_GE(v, 0.0);
    // Brute force: every support set, unconstrained least squares on it, feasible ones only.
    double best = cost(std::vector<double>(static_cast<std::size_t>(k), 0.0));
    for (int mask = 1; mask < (1 << k); ++mask) {
      std::vector<int> S;
      for (int i = 0; i < k; ++i)
        if (mask & (1 << i)) S.push_back(i);
      const int s = static_cast<int>(S.size());
      Eigen::MatrixXd G(s, s);
      Eigen::VectorXd h(s);
      for (int i = 0; i < s; ++i) {
        h(i) = Atb[static_cast<std::size_t>(S[static_cast<std::size_t>(i)])];
        for (int j = 0; j < s; ++j)
          G(i, j) = AtA[static_cast<std::size_t>(S[static_cast<std::size_t>(i)] * k + S[static_cast<std::size_t>(j)])];
      }
      const Eigen::VectorXd y = G.ldlt().solve(h);
      if (y.minCoeff() < 0) continue;
      std::vector<double> xs(static_cast<std::size_t>(k), 0.0);
      for (int i = 0; i < s; ++i) xs[static_cast<std::size_t>(S[static_cast<std::size_t>(i)])] = y(i);
      best = std::min(best, cost(xs));
    }
    EXPECT_NEAR(cost(x), best, 1e-9 * (1 + best)) << trial;
  }
}

TEST(Presliding, MaxwellSlipSingleElementClosedForm) {
  // One element from rest at constant speed: u = min(x / delta, 1), tau_f = M + D u.
  const auto m = table_b1_model();
  const double delta = 1e-3, v = 0.05, dt = 0.001;
  FrictionData d;
  for (int k = 0; k < 200; ++k) {
    d.q.push_back(0.2 + v * dt * k);
    d.qd.push_back(v);
  }
  const MaxwellSlipModel g{{delta}, {1.0}};
  const auto f = maxwell_slip_friction(m, g, d);
  for (std::size_t k = 0; k < f.size(); ++k) {
    double M = 0, D = 0;
    mid_gap(m, d.q[k], v, M, D);
    const double u = std::min((d.q[k] - d.q[0]) / delta, 1.0);
    EXPECT_NEAR(f[k], M + D * u, 1e-12) << k;
  }
  // Steady sliding: the static model (B.4) of the direction.
  EXPECT_NEAR(f.back(), stribeck_spring_torque(m, d.q.back(), v), 1e-12);
}

TEST(Presliding, LugrePositionDriveSteadyStateAndBruteForce) {
  const auto m = table_b1_model();
  const LugreParams p{300.0, 0.0};
  // Steady sliding in both directions: the static model.
  for (double v : {-0.7, 0.3}) {
    FrictionData d;
    for (int k = 0; k < 3000; ++k) d.q.push_back(0.1 + v * 0.002 * k), d.qd.push_back(v);
    const auto f = lugre_friction_position(m, p, d, 0.002);
    EXPECT_NEAR(f.back(), stribeck_spring_torque(m, d.q.back(), v), 1e-9) << v;
  }
  // Exact exponential update against a fine Euler integration of ds/dx = (sgn dx - s) / delta.
  FrictionData d = spline_motion(6.0, 0.004, 3);
  const auto f = lugre_friction_position(m, p, d, 0.004);
  double s = 0, worst = 0;
  for (std::size_t k = 0; k + 1 < d.q.size(); ++k) {
    double M = 0, D = 0;
    mid_gap(m, d.q[k], d.qd[k], M, D);
    worst = std::max(worst, std::abs(f[k] - (M + D * s)));
    double M1 = 0, D1 = 0;
    mid_gap(m, d.q[k + 1], d.qd[k + 1], M1, D1);
    const double delta = 0.5 * (std::abs(D) + std::abs(D1)) / p.sigma0;
    const double dq = d.q[k + 1] - d.q[k];
    const int sub = 2000;
    for (int j = 0; j < sub; ++j) s += (std::abs(dq) / sub) * ((dq > 0 ? 1.0 : -1.0) - s) / delta;
  }
  EXPECT_LT(worst, 1e-4);  // Euler error O(step), step = dq / 2000 / delta
}

TEST(Presliding, MaxwellSlipRecoversPlantedElements) {
  const auto m = table_b1_model();
  FrictionData d = spline_motion(30.0, 0.004, 5);
  const MaxwellSlipModel truth{{2e-3, 6e-3, 18e-3, 54e-3}, {0.5, 0.3, 0.0, 0.2}};
  d.tau_f = maxwell_slip_friction(m, truth, d);
  add_noise(d.tau_f, 0.005, 11);
  const MaxwellSlipFitResult r = fit_maxwell_slip(m, d);
  std::printf("delta_1 %.4g (truth 2e-3), w = %.3f %.3f %.3f %.3f, RMS %.4g (noise 0.005), static %.4g\n",
              r.model.delta[0], r.model.weight[0], r.model.weight[1], r.model.weight[2], r.model.weight[3], r.rms,
              r.rms_static);
  EXPECT_NEAR(r.model.delta[0], 2e-3, 0.05 * 2e-3);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(r.model.weight[i], truth.weight[i], 0.03) << i;
  EXPECT_NEAR(r.rms, 0.005, 0.0005);
  EXPECT_FALSE(r.at_bound);
  EXPECT_LT(r.rms, r.rms_static);
}

TEST(Presliding, LugreRecoversPlantedParametersOnPositionDrive) {
  const auto m = table_b1_model();
  FrictionData d = spline_motion(30.0, 0.004, 6);
  const LugreParams truth{150.0, 0.5};
  d.tau_f = lugre_friction_position(m, truth, d, 0.004);
  add_noise(d.tau_f, 0.005, 12);
  const LugreFitResult r = fit_lugre_sigmas(m, d, 0.004);
  std::printf("sigma0 %.4g (150) +- %.2g, sigma1 %.4g (0.5) +- %.2g, RMS %.4g, static %.4g, start %.4g\n",
              r.params.sigma0, r.std_sigma0, r.params.sigma1, r.std_sigma1, r.rms, r.rms_static, r.sigma0_initial);
  EXPECT_NEAR(r.params.sigma0, 150.0, 0.03 * 150.0);
  EXPECT_NEAR(r.params.sigma1, 0.5, 0.15);
  EXPECT_FALSE(r.at_bound);
  EXPECT_NEAR(r.rms, 0.005, 0.0005);
}

TEST(Presliding, DynamicModelsDoNotDegenerateOnNoisyForwardSimulation) {
  // LuGre physics (forward simulation of J qdd = tau - tau_f, B.3), then noise on the torque and on
  // the logged velocity (what makes sgn(qd) useless at rest), and a static fit first (B.4).
  const auto n = test::noisy_lugre_log();
  const FrictionData& d = n.data;
  const auto& L = n.log;
  const LugreParams truth = n.truth;
  const FrictionFitResult st = fit_friction(d, nullptr);
  const LugreFitResult r = fit_lugre_sigmas(st.model, d, n.dt);
  const MaxwellSlipFitResult g = fit_maxwell_slip(st.model, d);
  std::printf("static RMS %.4g; LuGre(position) sigma0 %.4g sigma1 %.4g RMS %.4g; Maxwell-slip RMS %.4g "
              "stiffness %.4g\n",
              r.rms_static, r.params.sigma0, r.params.sigma1, r.rms, g.rms, g.stiffness);
  std::vector<double> fs(d.q.size());
  for (std::size_t i = 0; i < d.q.size(); ++i) fs[i] = control::friction_torque(st.model, d.q[i], d.qd[i]);
  const double true_static = rms_of(fs, L.tau_f);
  const double true_lugre = rms_of(lugre_friction_position(st.model, r.params, d, n.dt), L.tau_f);
  const double true_gms = rms_of(maxwell_slip_friction(st.model, g.model, d), L.tau_f);
  std::printf("error against the true friction: static %.4g, LuGre %.4g, Maxwell-slip %.4g\n", true_static,
              true_lugre, true_gms);
  // Not degenerate: inside its bounds with a finite std, the truth's order of magnitude (the
  // normalised model is not the simulated one, so sigma0 is biased: see the print), better fits.
  EXPECT_FALSE(r.at_bound);
  EXPECT_TRUE(std::isfinite(r.std_sigma0));
  EXPECT_GT(r.params.sigma0, 0.5 * truth.sigma0);
  EXPECT_LT(r.params.sigma0, 2.0 * truth.sigma0);
  EXPECT_LE(r.rms, r.rms_static);
  EXPECT_LE(g.rms, g.rms_static);
  EXPECT_FALSE(g.at_bound);
  EXPECT_NEAR(g.weight_sum, 1.0, 0.1);
  EXPECT_LT(true_lugre, true_static);
  EXPECT_LT(true_gms, true_static);
}

TEST(Presliding, TransitionEstimateOfTheBristleStiffness) {
  const auto m = table_b1_model();
  FrictionData d = spline_motion(30.0, 0.002, 8);
  const LugreParams truth{400.0, 0.0};
  d.tau_f = lugre_friction_position(m, truth, d, 0.002);
  const PreslidingEstimate e = estimate_presliding(m, d);
  std::printf("transitions %zu, x0 %.4g rad, sigma0 %.4g (truth 400)\n", e.transitions, e.displacement, e.sigma0);
  EXPECT_GE(e.transitions, 5u);
  EXPECT_NEAR(e.sigma0, truth.sigma0, 0.25 * truth.sigma0);
}

TEST(Presliding, RejectsBadArguments) {
  const auto m = table_b1_model();
  FrictionData d;
  d.q = {0, 1e-3, 2e-3};
  d.qd = {0.1, 0.1, 0.1};
  EXPECT_THROW(maxwell_slip_friction(m, {{0.0}, {1.0}}, d), std::invalid_argument);
  EXPECT_THROW(maxwell_slip_friction(m, {{1e-3}, {}}, d), std::invalid_argument);
  MaxwellSlipFitOptions o;
  o.elements = 0;
  EXPECT_FALSE(o.validate().empty());
  EXPECT_TRUE(MaxwellSlipFitOptions{}.validate().empty());
  EXPECT_THROW(fit_maxwell_slip(m, d, o), std::invalid_argument);
  EXPECT_THROW(lugre_friction_position(m, {0.0, 0.0}, d, 0.004), std::invalid_argument);
}
