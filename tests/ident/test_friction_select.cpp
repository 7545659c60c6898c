// Friction model selection (friction_select.hpp) and sampling of jittered logs: AIC/BIC against
// their closed forms, the ranking, and the differentiator on jittered time stamps.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "teletune/ident/friction_select.hpp"
#include "teletune/ident/synth_friction.hpp"

using namespace teletune;
using namespace teletune::ident;

TEST(FrictionSelect, ScoreMatchesClosedForms) {
  FrictionData d;
  std::vector<double> pred;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.02);
  double rss = 0, rssm = 0;
  std::size_t nm = 0;
  for (int k = 0; k < 500; ++k) {
    const double v = 0.01 * (k - 250);
    d.q.push_back(0.001 * k);
    d.qd.push_back(v);
    d.tau_f.push_back(0.1 * v);
    pred.push_back(0.1 * v + n(rng));
    const double e = d.tau_f.back() - pred.back();
    rss += e * e;
    if (std::abs(v) >= 0.005) rssm += e * e, ++nm;
  }
  const auto s = score_friction_prediction("x", 7, pred, d, 0.005);
  const double N = 500;
  EXPECT_NEAR(s.rms, std::sqrt(rss / N), 1e-15);
  EXPECT_NEAR(s.rms_moving, std::sqrt(rssm / static_cast<double>(nm)), 1e-15);
  EXPECT_NEAR(s.aic, N * std::log(rss / N) + 14, 1e-9);
  EXPECT_NEAR(s.bic, N * std::log(rss / N) + 7 * std::log(N), 1e-9);
  std::size_t counted = 0;
  for (const auto& b : s.bins) counted += b.count;
  EXPECT_EQ(counted, 500u);
  EXPECT_THROW(score_friction_prediction("x", 1, std::vector<double>(3), d, 0.005), std::invalid_argument);
}

TEST(FrictionSelect, RanksModelsOnAHeldOutLog) {
  SynthFrictionOptions o;
  o.noise_tau = 0.005;
  const auto L = synth_friction_log(SynthJoint{}, o);
  FrictionData d;
  d.q = L.q, d.qd = L.qd, d.qdd = L.qdd, d.t = L.t;
  d.tau_f = friction_from_log(L.tau, L.qdd, 0.01);
  const FrictionFitResult fit = fit_friction(d, nullptr);
  o.experiment = SynthExperiment::kSpline;
  o.seed = 3;
  o.duration = 20;
  const auto V = synth_friction_log(SynthJoint{}, o);
  FrictionData v;
  v.q = V.q, v.qd = V.qd, v.t = V.t;
  v.tau_f = friction_from_log(V.tau, V.qdd, 0.01);
  const FrictionModelSelection sel = select_friction_model(fit, v);
  ASSERT_EQ(sel.models.size(), 2u);
  for (std::size_t i = 1; i < sel.models.size(); ++i) EXPECT_LE(sel.models[i - 1].rms, sel.models[i].rms);
  // The data are (B.4): the full model beats the simplified one on RMS and on both criteria.
  EXPECT_EQ(sel.best, "static_b4");
  EXPECT_EQ(sel.best_aic, "static_b4");
  EXPECT_EQ(sel.best_bic, "static_b4");
  const auto val = validate_friction(fit.model, fit.simple, v);
  EXPECT_NEAR(sel.models.front().rms, val.rms, 1e-12);  // the existing validation, same number
  // With a dynamic model it is scored too (k = static + M + 1).
  const MaxwellSlipModel g{{1e-3}, {1.0}};
  DynamicFrictionFits dyn;
  dyn.maxwell_slip = &g;
  const auto sel2 = select_friction_model(fit, v, dyn);
  ASSERT_EQ(sel2.models.size(), 3u);
  for (const auto& m : sel2.models) {
    if (m.name == "maxwell_slip") {
      EXPECT_EQ(m.parameters, sel.models.front().parameters + 2);
    }
  }
}

TEST(FrictionSampling, StampedDifferentiationUsesTheRealTimeStamps) {
  // q = sin(w t) on time stamps jittered by up to +-40 % of T: treating them as uniform is wrong by
  // the jitter; interpolating onto the median grid is not.
  const double w = 2.0, T = 0.004;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  std::vector<double> t, q;
  double tt = 0;
  for (int k = 0; k < 3000; ++k) {
    t.push_back(tt);
    q.push_back(std::sin(w * tt));
    tt += T * (1 + u(rng));
  }
  DifferentiationOptions o;
  o.method = DiffMethod::kLinear;
  o.dt = T;
  const Derivatives s = differentiate_position_stamped(q, t, o);
  const Derivatives n = differentiate_position(q, o);
  double es = 0, en = 0;
  for (std::size_t k = 500; k + 500 < q.size(); ++k) {
    es = std::max(es, std::abs(s.qd[k] - w * std::cos(w * t[k])));
    en = std::max(en, std::abs(n.qd[k] - w * std::cos(w * t[k])));
  }
  std::printf("max qd error: stamped %.3g, as if uniform %.3g (amplitude %g)\n", es, en, w);
  EXPECT_LT(es, 0.02 * w);
  EXPECT_GT(en, 5 * es);
  EXPECT_THROW(differentiate_position_stamped(q, std::vector<double>(3), o), std::invalid_argument);
}

TEST(FrictionSelect, ConsistencyFlagsAPositionTermThatAbsorbsAModelError) {
  auto fit_of = [](std::uint64_t seed, double gravity_error) {
    SynthFrictionOptions o;
    o.experiment = SynthExperiment::kSpline;
    o.duration = 30;
    o.seed = seed;
    o.noise_tau = 0.005;
    const auto L = synth_friction_log(SynthJoint{}, o);
    FrictionData d;
    d.q = L.q, d.qd = L.qd;
    d.tau_f = friction_from_log(L.tau, L.qdd, 0.01);
    // A rigid-body-model error: a gravity torque misestimated by gravity_error sin(q + 0.5).
    for (std::size_t i = 0; i < d.size(); ++i) d.tau_f[i] += gravity_error * std::sin(d.q[i] + 0.5);
    return fit_friction(d, nullptr);
  };
  const auto a = fit_of(3, 0.0), b = fit_of(4, 0.0), c = fit_of(4, 0.05);
  const auto ok = friction_consistency(a, b);
  ASSERT_EQ(ok.params.size(), 10u);
  EXPECT_FALSE(ok.position_term_suspect) << ok.reason;
  for (const auto& p : ok.params) {
    if (std::isfinite(p.z)) {
      EXPECT_LT(p.z, 4.0) << p.name;
    }
  }
  EXPECT_NEAR(ok.params[kEtaPos].difference, b.params[kEtaPos].value - a.params[kEtaPos].value, 1e-15);
  const auto bad = friction_consistency(a, c);
  EXPECT_TRUE(bad.position_term_suspect);
  EXPECT_NE(bad.reason.find("rigid-body"), std::string::npos);
}
