// The opt-in position term (friction_position.hpp, a rigid-body-model error): the closed-form least
// squares against the 2 x 2 normal equations solved by hand, recovery of a planted a sin q + b cos q
// together with planted static friction from a synthetic log, and "off" changing nothing.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "teletune/control/friction_ff.hpp"
#include "teletune/ident/friction_position.hpp"
#include "teletune/ident/friction_select.hpp"
#include "teletune/ident/synth_friction.hpp"
#include "friction_motion.hpp"

using namespace teletune;
using namespace teletune::ident;
using teletune::ident::test::add_noise;
using teletune::ident::test::planted_static;
using teletune::ident::test::spline_motion;

TEST(FrictionPosition, ParsesTheSpecAndRejectsTheRest) {
  EXPECT_FALSE(parse_position_model("off").enabled());
  EXPECT_FALSE(parse_position_model("none").enabled());
  EXPECT_FALSE(PositionModelSpec{}.enabled());  // the default is off
  const auto g = parse_position_model("gravity");
  EXPECT_EQ(g.kind, PositionModelKind::kGravity);
  EXPECT_EQ(g.size(), 2u);
  EXPECT_EQ(g.name(), "gravity");
  const auto f = parse_position_model("fourier:3");
  EXPECT_EQ(f.kind, PositionModelKind::kFourier);
  EXPECT_EQ(f.size(), 6u);
  EXPECT_EQ(f.name(), "fourier3");
  const auto l = parse_position_model("poly:4");
  EXPECT_EQ(l.kind, PositionModelKind::kLegendre);
  EXPECT_EQ(l.size(), 3u);  // P_2, P_3, P_4
  EXPECT_EQ(l.name(), "poly4");
  EXPECT_EQ(parse_position_model("poly:2").size(), 1u);
  EXPECT_EQ(parse_position_model("poly:8").size(), 7u);
  for (const char* bad : {"fourier", "fourier:0", "fourier:9", "fourier:12", "gravity2", "sin", "poly", "poly:1",
                          "poly:0", "poly:9", "poly:10"})
    EXPECT_THROW(parse_position_model(bad), std::invalid_argument) << bad;
}

TEST(FrictionPosition, LegendreBasisIsTheClosedFormOverTheLogsRange) {
  // poly:N: P_2..P_N of x = (2 q - q_hi - q_lo) / (q_hi - q_lo), against the closed forms, held at
  // the end values outside the range; the range comes from the data when not set.
  auto spec = parse_position_model("poly:5");
  double row[8];
  EXPECT_THROW(position_basis(spec, 0.1, row), std::invalid_argument);  // no range yet
  spec = with_q_range(spec, {-0.9, -0.4, -0.65, -0.5});
  EXPECT_DOUBLE_EQ(spec.q_lo, -0.9);
  EXPECT_DOUBLE_EQ(spec.q_hi, -0.4);
  EXPECT_THROW(with_q_range(parse_position_model("poly:3"), {}), std::invalid_argument);
  EXPECT_THROW(with_q_range(parse_position_model("poly:3"), {0.1, std::nan("")}), std::invalid_argument);
  EXPECT_EQ(with_q_range(parse_position_model("gravity"), {}).q_lo, 0.0);  // other kinds untouched
  const auto one = with_q_range(parse_position_model("poly:3"), {0.2, 0.2});  // one position: widened
  EXPECT_LT(one.q_lo, 0.2);
  EXPECT_GT(one.q_hi, 0.2);
  for (double q : {-0.9, -0.8, -0.65, -0.52, -0.4}) {
    const double x = (2 * q + 1.3) / 0.5;
    position_basis(spec, q, row);
    EXPECT_NEAR(row[0], (3 * x * x - 1) / 2, 1e-14) << q;
    EXPECT_NEAR(row[1], (5 * x * x * x - 3 * x) / 2, 1e-14) << q;
    EXPECT_NEAR(row[2], (35 * std::pow(x, 4) - 30 * x * x + 3) / 8, 1e-14) << q;
    EXPECT_NEAR(row[3], (63 * std::pow(x, 5) - 70 * x * x * x + 15 * x) / 8, 1e-14) << q;
  }
  // Outside the range: the end values (P_k(+-1) = (+-1)^k).
  position_basis(spec, 3.0, row);
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(row[k], 1.0) << k;
  position_basis(spec, -3.0, row);
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(row[k], k % 2 == 0 ? 1.0 : -1.0) << k;
  // Orthogonality on the range (midpoint rule, 2e4 points): int P_j P_k dx = 2 / (2k + 1) delta_jk.
  double g[4][4] = {};
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    position_basis(spec, -0.9 + 0.5 * (i + 0.5) / n, row);
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) g[j][k] += row[j] * row[k] * 2.0 / n;
  }
  for (int j = 0; j < 4; ++j)
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(g[j][k], j == k ? 2.0 / (2 * (j + 2) + 1) : 0.0, 1e-6) << j << k;
}

TEST(FrictionPosition, LegendreTermIsWellConditionedWhereFourierCancels) {
  // A smooth error over a 0.5 rad range (span 0.2 N m), fitted with poly:4 and with fourier:2: both
  // remove most of it, but the Fourier coefficients are many times the term (they cancel:
  // flagged), the Legendre ones are its size, recovered with a small std.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.1, -0.6);
  std::normal_distribution<double> n(0.0, 0.01);
  const double c2 = 0.12, c3 = -0.05, c4 = 0.03;
  auto spec = with_q_range(parse_position_model("poly:4"), {-1.1, -0.6});
  std::vector<double> q, r, truth;
  double row[8];
  for (int i = 0; i < 5000; ++i) {
    q.push_back(u(rng));
    position_basis(spec, q.back(), row);
    truth.push_back(c2 * row[0] + c3 * row[1] + c4 * row[2]);
    r.push_back(truth.back() + n(rng));
  }
  const auto t = fit_position_term(parse_position_model("poly:4"), q, r);  // range from q
  ASSERT_EQ(t.coef.size(), 3u);
  EXPECT_EQ(t.names[0], "c2");
  EXPECT_EQ(t.names[2], "c4");
  EXPECT_NEAR(t.spec.q_lo, -1.1, 1e-3);
  EXPECT_NEAR(t.spec.q_hi, -0.6, 1e-3);
  EXPECT_NEAR(t.coef[0], c2, 0.002);
  EXPECT_NEAR(t.coef[1], c3, 0.002);
  EXPECT_NEAR(t.coef[2], c4, 0.002);
  for (double s : t.std) EXPECT_LT(s, 0.001);
  EXPECT_NEAR(t.rms_after, 0.01, 0.0005);
  EXPECT_LT(t.cancellation(), 2.0);
  // p_min/p_max: the fitted term's range over the samples, against the planted one.
  EXPECT_NEAR(t.p_max, *std::max_element(truth.begin(), truth.end()), 0.003);
  EXPECT_NEAR(t.p_min, *std::min_element(truth.begin(), truth.end()), 0.003);
  EXPECT_DOUBLE_EQ(t.q_min, *std::min_element(q.begin(), q.end()));
  const auto f = fit_position_term(parse_position_model("fourier:2"), q, r);
  std::printf("fourier2: RMS %.5f, cancellation %.1f; poly4: RMS %.5f, cancellation %.2f\n", f.rms_after,
              f.cancellation(), t.rms_after, t.cancellation());
  EXPECT_LT(f.rms_after, 1.5 * 0.01);  // fourier:2 removes most of the error too ...
  EXPECT_GT(f.cancellation(), kCancellingRatio);  // ... with coefficients that cancel
  // Predicted on another log, the term keeps its range (not the new log's).
  EXPECT_DOUBLE_EQ(position_torque(t, -0.6), t.coef[0] + t.coef[1] + t.coef[2]);
  EXPECT_DOUBLE_EQ(position_torque(t, 0.5), position_torque(t, t.spec.q_hi));
}

TEST(FrictionPosition, LeastSquaresMatchesTheNormalEquationsByHand) {
  // r = a sin q + b cos q + noise over a short range of q (nearly collinear columns, as on a real
  // arm joint): the fit equals Cramer's rule on the 2 x 2 normal equations.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.2, -0.6);
  std::normal_distribution<double> n(0.0, 0.05);
  std::vector<double> q, r;
  double ss = 0, sc = 0, cc = 0, sr = 0, cr = 0;
  for (int i = 0; i < 2000; ++i) {
    q.push_back(u(rng));
    r.push_back(0.3 * std::sin(q.back()) - 0.2 * std::cos(q.back()) + n(rng));
    const double s = std::sin(q.back()), c = std::cos(q.back());
    ss += s * s, sc += s * c, cc += c * c, sr += s * r.back(), cr += c * r.back();
  }
  const double det = ss * cc - sc * sc;
  const double a = (sr * cc - cr * sc) / det, b = (ss * cr - sc * sr) / det;
  const auto t = fit_position_term(parse_position_model("gravity"), q, r);
  ASSERT_EQ(t.coef.size(), 2u);
  EXPECT_NEAR(t.coef[0], a, 1e-9 * std::abs(a));
  EXPECT_NEAR(t.coef[1], b, 1e-9 * std::abs(b));
  EXPECT_EQ(t.names[0], "a1");
  EXPECT_EQ(t.names[1], "b1");
  // std: sigma^2 (A^T A)^-1 by hand.
  double rss = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double e = r[i] - a * std::sin(q[i]) - b * std::cos(q[i]);
    rss += e * e;
  }
  const double s2 = rss / (2000.0 - 2.0);
  EXPECT_NEAR(t.std[0], std::sqrt(s2 * cc / det), 1e-6 * std::sqrt(s2 * cc / det));
  EXPECT_NEAR(t.std[1], std::sqrt(s2 * ss / det), 1e-6 * std::sqrt(s2 * ss / det));
  EXPECT_NEAR(t.rms_after, std::sqrt(rss / 2000.0), 1e-12);
  EXPECT_NEAR(position_torque(t, 0.4), a * std::sin(0.4) + b * std::cos(0.4), 1e-12);
  // Fourier: an exactly planted series is recovered.
  const auto f2 = parse_position_model("fourier:2");
  std::vector<double> r2(q.size());
  std::vector<double> q2(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    q2[i] = 3.0 * q[i];  // a wider range: the 4 columns are then well conditioned
    r2[i] = 0.1 * std::sin(q2[i]) + 0.2 * std::cos(q2[i]) - 0.05 * std::sin(2 * q2[i]) + 0.03 * std::cos(2 * q2[i]);
  }
  const auto t2 = fit_position_term(f2, q2, r2);
  const double want[] = {0.1, 0.2, -0.05, 0.03};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(t2.coef[static_cast<std::size_t>(k)], want[k], 1e-9) << k;
  EXPECT_THROW(fit_position_term(PositionModelSpec{}, q, r), std::invalid_argument);
  EXPECT_THROW(fit_position_term(parse_position_model("gravity"), q, std::vector<double>(3)), std::invalid_argument);
}

TEST(FrictionPosition, RecoversPlantedGravityErrorAndFrictionTogether) {
  // tau_f = static friction (B.7) + a sin q + b cos q + noise: the joint fit recovers a, b and the
  // friction parameters; the fit without the term is biased and has a larger RMS.
  const auto truth = planted_static();
  FrictionData d = spline_motion(40.0, 0.004, 4);
  const double a = 0.15, b = -0.1;
  d.tau_f.resize(d.size());
  for (std::size_t i = 0; i < d.size(); ++i)
    d.tau_f[i] = control::friction_torque(truth, d.q[i], d.qd[i]) + a * std::sin(d.q[i]) + b * std::cos(d.q[i]);
  add_noise(d.tau_f, 0.005, 9);
  PositionFitOptions o;
  o.spec = parse_position_model("gravity");
  const auto fits = fit_friction_with_position(d, o);
  ASSERT_EQ(fits.size(), 1u);  // the static model only (no dynamic model asked for)
  const auto& f = fits.front();
  EXPECT_EQ(f.name(), "static_b4+gravity");
  std::printf("a %.5f (std %.2g) b %.5f (std %.2g), %d rounds, RMS %.5f, without the term %.5f\n", f.term.coef[0],
              f.term.std[0], f.term.coef[1], f.term.std[1], f.iterations, f.rms, f.rms_without);
  EXPECT_NEAR(f.term.coef[0], a, 0.01);
  EXPECT_NEAR(f.term.coef[1], b, 0.01);
  EXPECT_NEAR(f.rms, 0.005, 0.001);
  EXPECT_GT(f.rms_without, 2 * f.rms);
  const auto p = to_params(f.fit.model), w = to_params(truth);
  // Reference: the static fit on the same log with the planted term removed exactly.
  FrictionData known = d;
  for (std::size_t i = 0; i < d.size(); ++i) known.tau_f[i] -= a * std::sin(d.q[i]) + b * std::cos(d.q[i]);
  const auto ref = to_params(fit_friction(known, nullptr).model);
  // Fitted with the term, the friction parameters are as close to the truth as when the term is
  // known and removed before the static fit (to 3 % of each value): break-away and spring to 2 %.
  for (int k = 0; k < 10; ++k) {
    const auto u = static_cast<std::size_t>(k);
    std::printf("%s %.5f truth %.5f known term %.5f\n", param_name(k), p[u], w[u], ref[u]);
    EXPECT_LE(std::abs(p[u] - w[u]), std::abs(ref[u] - w[u]) + 0.03 * std::abs(w[u])) << param_name(k);
  }
  for (int k : {kTauSPos, kEtaPos, kTauSNeg, kEtaNeg})
    EXPECT_NEAR(p[static_cast<std::size_t>(k)], w[static_cast<std::size_t>(k)], 0.02 * std::abs(w[static_cast<std::size_t>(k)]))
        << param_name(k);
  EXPECT_EQ(f.parameters, 2u + [&] {
    std::size_t k = 0;
    for (const auto& s : f.fit.params)
      k += s.status != Identifiability::kFixed && s.status != Identifiability::kNoData &&
           s.status != Identifiability::kRankDeficient;
    return k;
  }());
  // Scored beside the model without the term, the term wins on this log.
  const FrictionFitResult base = fit_friction(d, nullptr);
  FrictionModelSelection sel = select_friction_model(base, d);
  add_position_scores(sel, fits, d, 0.004, base.model.qd_threshold);
  EXPECT_EQ(sel.best, "static_b4+gravity");
}

TEST(FrictionPosition, RecoversPlantedLegendreErrorWithTheStaticModel) {
  // tau_f = static friction (B.7) + c2 P_2(x) + c3 P_3(x) over the log's range of q + noise: the
  // joint static + poly:3 fit recovers c2 and c3 and reaches the noise; the term's range is the log's.
  const auto truth = planted_static();
  FrictionData d = spline_motion(40.0, 0.004, 4);
  const auto spec = with_q_range(parse_position_model("poly:3"), d.q);
  const double c2 = 0.08, c3 = -0.05;
  d.tau_f.resize(d.size());
  double row[8];
  for (std::size_t i = 0; i < d.size(); ++i) {
    position_basis(spec, d.q[i], row);
    d.tau_f[i] = control::friction_torque(truth, d.q[i], d.qd[i]) + c2 * row[0] + c3 * row[1];
  }
  add_noise(d.tau_f, 0.005, 13);
  PositionFitOptions o;
  o.spec = parse_position_model("poly:3");  // no range: taken from d.q
  const auto f = fit_friction_with_position(d, o).front();
  EXPECT_EQ(f.name(), "static_b4+poly3");
  std::printf("c2 %.5f c3 %.5f, RMS %.5f, without %.5f\n", f.term.coef[0], f.term.coef[1], f.rms, f.rms_without);
  EXPECT_DOUBLE_EQ(f.term.spec.q_lo, spec.q_lo);
  EXPECT_DOUBLE_EQ(f.term.spec.q_hi, spec.q_hi);
  EXPECT_NEAR(f.term.coef[0], c2, 0.005);
  EXPECT_NEAR(f.term.coef[1], c3, 0.005);
  EXPECT_NEAR(f.rms, 0.005, 0.001);
  EXPECT_GT(f.rms_without, 2 * f.rms);
}

TEST(FrictionPosition, MemoryBaseRecoversPlantedLagAndGravityError) {
  // tau_f = the static friction driven by a lagged velocity (frictional memory, T_L = 0.05 s,
  // the runtime compensator itself) + a sin q + b cos q + noise. With memory asked for, the
  // frictional_memory+gravity fit recovers T_L, a and b, its RMS is the noise's, and it ranks
  // above the memory model without the term and the static model with it.
  const auto truth = planted_static();
  FrictionData d = spline_motion(40.0, 0.004, 4);
  const double a = 0.15, b = -0.1, T = 0.05, dt = 0.004;
  d.tau_f = memory_friction(truth, T, d, dt);
  for (std::size_t i = 0; i < d.size(); ++i) d.tau_f[i] += a * std::sin(d.q[i]) + b * std::cos(d.q[i]);
  add_noise(d.tau_f, 0.005, 11);
  const FrictionFitResult base = fit_friction(d, nullptr);
  const JointFrictionFit memory = refit_memory_joint(base, d, dt, FrictionFitOptions{});
  PositionFitOptions o;
  o.spec = parse_position_model("gravity");
  o.dt = dt;
  o.static_fit = &base;
  o.memory_joint = &memory;
  const auto fits = fit_friction_with_position(d, o);
  ASSERT_EQ(fits.size(), 2u);  // static_b4+gravity, frictional_memory+gravity
  const auto& f = fits.back();
  ASSERT_EQ(f.name(), "frictional_memory+gravity");
  ASSERT_TRUE(f.joint.has_value());
  std::printf("T_L %.5f a %.5f b %.5f, RMS %.5f, without the term %.5f, static+gravity %.5f\n", f.joint->memory_time,
              f.term.coef[0], f.term.coef[1], f.rms, f.rms_without, fits.front().rms);
  EXPECT_NEAR(f.joint->memory_time, T, 0.1 * T);
  EXPECT_NEAR(f.term.coef[0], a, 0.01);
  EXPECT_NEAR(f.term.coef[1], b, 0.01);
  EXPECT_NEAR(f.rms, 0.005, 0.0005);
  EXPECT_GT(f.rms_without, 2 * f.rms);
  EXPECT_EQ(f.parameters, static_cast<std::size_t>(memory.parameters) + 2u);
  // Its prediction is the memory model's with the term added: the same code path as without it.
  const auto pred = predict_with_position(f, d, dt);
  const auto bare = memory_friction(f.joint->model, f.joint->memory_time, d, dt);
  for (std::size_t i = 0; i < d.size(); i += 97) EXPECT_DOUBLE_EQ(pred[i], bare[i] + position_torque(f.term, d.q[i]));
  DynamicFrictionFits dyn;
  dyn.dt = dt;
  dyn.memory_joint = &memory;
  FrictionModelSelection sel = select_friction_model(base, d, dyn);
  add_position_scores(sel, fits, d, dt, base.model.qd_threshold);
  EXPECT_EQ(sel.best, "frictional_memory+gravity");
}

TEST(FrictionPosition, OffChangesNothing) {
  const auto truth = planted_static();
  FrictionData d = spline_motion(20.0, 0.004, 3);
  d.tau_f.resize(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) d.tau_f[i] = control::friction_torque(truth, d.q[i], d.qd[i]);
  add_noise(d.tau_f, 0.01, 5);
  PositionFitOptions o;  // default: off
  EXPECT_FALSE(o.spec.enabled());
  EXPECT_THROW(fit_friction_with_position(d, o), std::invalid_argument);
  const FrictionFitResult fit = fit_friction(d, nullptr);
  const FrictionModelSelection before = select_friction_model(fit, d);
  FrictionModelSelection after = before;
  add_position_scores(after, {}, d, 0.004, fit.model.qd_threshold);
  ASSERT_EQ(after.models.size(), before.models.size());
  for (std::size_t i = 0; i < before.models.size(); ++i) {
    EXPECT_EQ(after.models[i].name, before.models[i].name);
    EXPECT_EQ(after.models[i].rms, before.models[i].rms);
  }
  EXPECT_EQ(after.best, before.best);
  EXPECT_EQ(after.best_aic, before.best_aic);
  // Without the term in the data, the fitted term stays small (below 5 % of the Coulomb level, the
  // noise 0.01 N m; its std, from white errors, ignores the (B.7) misfit, so it is no bound) and
  // buys almost nothing.
  o.spec = parse_position_model("gravity");
  const auto f = fit_friction_with_position(d, o).front();
  std::printf("a %.3g +- %.2g, b %.3g +- %.2g, RMS %.5f, without %.5f\n", f.term.coef[0], f.term.std[0],
              f.term.coef[1], f.term.std[1], f.rms, f.rms_without);
  EXPECT_LT(std::abs(f.term.coef[0]), 0.05 * std::abs(truth.positive.tau_c));
  EXPECT_LT(std::abs(f.term.coef[1]), 0.05 * std::abs(truth.positive.tau_c));
  EXPECT_GT(f.rms, 0.97 * f.rms_without);
}
