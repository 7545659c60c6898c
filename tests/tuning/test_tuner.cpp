// Stable-band tuning: the reference optima, an independent dense grid, the structure argument
// and reproducibility.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "teletune/core/json.hpp"
#include "teletune/tuning/profiles.hpp"
#include "teletune/tuning/tuner.hpp"

using namespace teletune;
using namespace teletune::tuning;

namespace {
TuneOptions from_ref(const Json& in) {
  TuneOptions o;
  o.bm_max = in["bm_max"];
  o.ms_min = in["ms_min"];
  o.bs_max = in["bs_max"];
  o.kp = in["kp"];
  o.kf = in["kf"];
  o.d = in["d"];
  o.objective = in["objective"] == "actual" ? Objective::kActual : Objective::kEnvelope;
  return o;
}

// Independent dense grid over all four variables (log spaced), feasibility checked directly.
double grid_best(const TuneOptions& o, int n) {
  double best = 0;
  const double kk = o.kp * o.kf;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (int l = 0; l < n; ++l) {
          network::PffParams p;
          p.kp = o.kp;
          p.kf = o.kf;
          p.d = o.d;
          p.bm = o.bm_max * std::pow(1e-2, double(i) / (n - 1));
          p.bs = o.bs_max * std::pow(1e-6, double(j) / (n - 1));
          const double bound = std::sqrt(p.bm * p.bs / (o.d * o.d * kk));
          p.ks = o.ks_margin * bound * std::pow(1e-3, double(k) / (n - 1));
          p.ms = o.ms_min * std::pow(1e2, double(l) / (n - 1));
          best = std::max(best, objective_value(p, o.objective));
        }
  return best;
}
}  // namespace

TEST(Tuner, ReferenceOptima) {
  Json ref = parse_json_file(std::string(TELETUNE_REFERENCE_DIR) + "/network_cases.json");
  for (const auto& c : ref["tuning"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    TuneOptions o = from_ref(c["input"]);
    TuneResult r = tune(o);
    const double want = c["expected"]["w2_at_optimum"];
    EXPECT_NEAR(r.w2, want, 1e-8 * want);
    EXPECT_GE(r.w2, want * (1 - 1e-9));  // never worse than the reference optimum
    const auto& am = c["expected"]["argmax"];
    EXPECT_NEAR(r.params.bm, am["bm"].get<double>(), 1e-3 * am["bm"].get<double>());
    EXPECT_NEAR(r.params.ms, am["ms"].get<double>(), 1e-3 * am["ms"].get<double>());
    EXPECT_NEAR(r.params.bs, am["bs"].get<double>(), 1e-2 * am["bs"].get<double>());
    EXPECT_NEAR(r.params.ks, am["ks"].get<double>(), 1e-2 * am["ks"].get<double>());
    EXPECT_GE(r.constraint_slack, -1e-9 * r.ks_bound);
    EXPECT_TRUE(r.stable_from_zero) << r.verdict;
    EXPECT_NEAR(r.check.w2, network::analyze_pff(r.params).w2, 0.0);
  }
}

TEST(Tuner, NoFeasibleGridPointBeatsTheOptimum) {
  for (Objective obj : {Objective::kEnvelope, Objective::kActual}) {
    for (auto [d, kf, bm_max, ms_min, A] : {std::tuple{0.1, 0.3, 4.0, 1.0, 1.0}, std::tuple{0.5, 1.0, 20.0, 0.2, 0.5},
                                            std::tuple{0.02, 0.5, 1.0, 2.0, 0.8}}) {
      TuneOptions o;
      o.objective = obj;
      o.d = d;
      o.kf = kf;
      o.bm_max = bm_max;
      o.ms_min = ms_min;
      o.ks_margin = A;
      o.bs_max = 1e3;
      TuneResult r = tune(o);
      SCOPED_TRACE(::testing::Message() << to_string(obj) << " d=" << d);
      const double g = grid_best(o, 14);
      EXPECT_LE(g, r.w2 * (1 + 1e-6)) << "grid found " << g << " > " << r.w2;
      EXPECT_GT(r.w2, 0.9 * g);  // and the grid is a meaningful check
      // every constraint holds
      EXPECT_LE(r.params.bm, o.bm_max * (1 + 1e-12));
      EXPECT_GE(r.params.ms, o.ms_min * (1 - 1e-12));
      EXPECT_LE(r.params.bs, o.bs_max * (1 + 1e-12));
      EXPECT_GT(r.params.ks, 0.0);
      EXPECT_LE(r.params.ks, A * network::pff_ks_bound(r.params) * (1 + 1e-9));
    }
  }
}

TEST(Tuner, EnvelopeStructureBoundsActiveAndOneDimensionalSearchAgrees) {
  TuneOptions o;  // thesis-like
  TuneResult r = tune(o);
  ASSERT_EQ(r.active.size(), 3u);
  // Independent 1-D golden-section search in bs with the three bounds active.
  auto f = [&](double lbs) {
    network::PffParams p;
    p.kp = o.kp;
    p.kf = o.kf;
    p.d = o.d;
    p.bm = o.bm_max;
    p.ms = o.ms_min;
    p.bs = std::exp(lbs);
    p.ks = std::sqrt(p.bm * p.bs / (o.d * o.d * o.kp * o.kf));
    const double w = network::pff_envelope_roots(p).high;  // inf: envelope never reaches 0
    return std::isfinite(w) ? w : 0.0;
  };
  double a = std::log(1e-3), b = std::log(1e4);
  // coarse scan then golden section
  double best = a;
  for (int i = 0; i <= 20000; ++i) {
    double x = a + (b - a) * i / 20000;
    if (f(x) > f(best)) best = x;
  }
  double lo = best - (b - a) / 20000, hi = best + (b - a) / 20000;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 200; ++i) {
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    (f(x1) > f(x2) ? hi : lo) = (f(x1) > f(x2) ? x2 : x1);
  }
  EXPECT_NEAR(r.w2, f(0.5 * (lo + hi)), 1e-9 * r.w2);
  // Monotonicity claims of the proof, checked numerically around the optimum.
  network::PffParams p = r.params;
  auto env = [](network::PffParams q) { return network::pff_envelope_roots(q).high; };
  network::PffParams q = p;
  q.bm *= 0.9;
  EXPECT_LT(env(q), env(p));
  q = p;
  q.ms *= 1.1;
  EXPECT_LT(env(q), env(p));
  q = p;
  q.ks *= 0.9;
  EXPECT_LT(env(q), env(p));
}

TEST(Tuner, SubstitutionIsNoBetterThanTheConstrainedProblem) {
  TuneOptions o;
  TuneResult c = tune(o);
  o.method = Method::kSubstitute;
  o.alpha = 0.5;
  TuneResult s = tune(o);
  EXPECT_LE(s.w2, c.w2 * (1 + 1e-9));
  EXPECT_NEAR(s.params.ks, 0.5 * network::pff_ks_bound(s.params), 1e-9 * s.params.ks);
  EXPECT_GT(s.w2, 0.5 * c.w2);
}

TEST(Tuner, ReproducibleAcrossThreads) {
  TuneOptions o;
  o.objective = Objective::kActual;
  TuneResult a = tune(o), b, c;
  std::thread t1([&] { b = tune(o); }), t2([&] { c = tune(o); });
  t1.join();
  t2.join();
  EXPECT_EQ(a.w2, b.w2);
  EXPECT_EQ(a.w2, c.w2);
  EXPECT_EQ(a.params.bs, c.params.bs);
}

TEST(Tuner, RejectsBadOptions) {
  TuneOptions o;
  o.d = 0;
  EXPECT_NE(o.validate().find("--delay"), std::string::npos);
  o = {};
  o.ks_margin = 1.5;
  EXPECT_NE(o.validate().find("--ks-margin"), std::string::npos);
  o = {};
  o.kf = 0;
  EXPECT_NE(o.validate().find("--kf"), std::string::npos);
}

TEST(Profiles, HighProfileMeetsTransparencyTargetAndKeepsPoles) {
  TuneOptions o;
  TuneResult r = tune(o);
  ProfileOptions po;
  ProfilesResult pr = make_profiles(r.params, po);
  ASSERT_TRUE(pr.target_met);
  EXPECT_GT(pr.scale, 1.0);
  EXPECT_LE(pr.metrics_H.zt_deviation_db, po.tolerance_db + 1e-9);
  // the smallest such factor: 0.5 % less fails
  network::PffParams h = r.params;
  h.ms *= pr.scale * 0.995;
  h.bs *= pr.scale * 0.995;
  h.ks *= pr.scale * 0.995;
  EXPECT_GT(profile_metrics(h, po).zt_deviation_db, po.tolerance_db);
  // same poles: ms s^2 + bs s + ks scaled
  EXPECT_NEAR(pr.H.bs / pr.H.ms, r.params.bs / r.params.ms, 1e-12);
  EXPECT_NEAR(pr.H.ks / pr.H.ms, r.params.ks / r.params.ms, 1e-9);
  // H is more transparent (Z-width) and less stable (band) than L
  EXPECT_GT(pr.metrics_H.z_width, pr.metrics_L.z_width);
  EXPECT_GT(pr.metrics_L.zt_deviation_db, pr.metrics_H.zt_deviation_db);
  // A target out of reach is reported
  po.scale_max = 1.5;
  EXPECT_FALSE(make_profiles(r.params, po).target_met);
}
