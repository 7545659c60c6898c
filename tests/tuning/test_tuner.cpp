// Stable-band tuning: the reference optima, an independent dense grid, the structure argument
// and reproducibility.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "teletune/core/error.hpp"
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
  o.objective = Objective::kEnvelope;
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
  o.objective = Objective::kEnvelope;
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

TEST(Tuner, DefaultsAreValidAndRobust) {
  TuneOptions o;
  EXPECT_EQ(o.validate(), "");
  EXPECT_EQ(o.objective, Objective::kRobust);
  o.margin = 0;
  EXPECT_NE(o.validate().find("--margin"), std::string::npos);
}

// Extreme inputs are refused, naming the option, instead of running an analysis out of range.
TEST(Tuner, ExtremeInputsRefused) {
  for (auto set : {+[](TuneOptions& o) { o.d = 1e-300; }, +[](TuneOptions& o) { o.bm_max = 1e300; },
                   +[](TuneOptions& o) { o.kf = 1e-300; }, +[](TuneOptions& o) { o.ms_min = 1e300; },
                   +[](TuneOptions& o) { o.bs_max = 1e-300; }, +[](TuneOptions& o) { o.mm = 1e300; }}) {
    TuneOptions o;
    set(o);
    const std::string e = o.validate();
    EXPECT_NE(e.find("--"), std::string::npos) << e;
    EXPECT_THROW(tune(o), UsageError);
  }
}

// Envelope optimum by an independent 1-D golden search (bm = bm_max, ms = ms_min, ks on the bound).
double envelope_optimum(const TuneOptions& o) {
  auto f = [&](double lbs) {
    network::PffParams p;
    p.kp = o.kp;
    p.kf = o.kf;
    p.d = o.d;
    p.bm = o.bm_max;
    p.ms = o.ms_min;
    p.bs = std::exp(lbs);
    p.ks = std::sqrt(p.bm * p.bs / (o.d * o.d * o.kp * o.kf));
    const double w = network::pff_envelope_roots(p).high;
    return std::isfinite(w) ? w : 0.0;
  };
  double best = -7, fb = 0;
  for (int i = 0; i <= 4000; ++i) {
    const double x = -7 + 17.0 * i / 4000;
    if (f(x) > fb) fb = f(x), best = x;
  }
  double lo = best - 17.0 / 4000, hi = best + 17.0 / 4000;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 100; ++i) {
    const double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    if (f(x1) > f(x2)) hi = x2;
    else lo = x1;
  }
  return f(0.5 * (lo + hi));
}

// Dense scan of the actual curve: first w > 0 where Lambda < 0 (independent of analyze_pff).
double first_negative(const network::PffParams& p, double wmax) {
  const int n = 400000;
  for (int i = 1; i <= n; ++i) {
    const double w = wmax * i / n;
    if (network::pff_lambda(p, w) < 0) return w;
  }
  return std::numeric_limits<double>::infinity();
}

// Long delays: the default (robust) tune is absolutely stable from w = 0, also after rounding to 6
// significant digits, with a band within 2 % of the envelope optimum, and its margin holds.
TEST(Tuner, RobustDefaultAtLongDelaysIsStableAfterRoundingAndNearTheEnvelopeOptimum) {
  for (double d : {0.1, 1.0, 2.0, 5.0}) {
    SCOPED_TRACE(::testing::Message() << "d = " << d);
    TuneOptions o;
    o.d = d;
    TuneResult r = tune(o);
    EXPECT_TRUE(r.stable_from_zero) << r.verdict;
    EXPECT_TRUE(r.stable_after_rounding);
    const network::PffParams q = rounded(r.params, 6);
    const network::StabilityBand b = network::analyze_pff(q);
    EXPECT_FALSE(b.early_crossing);
    EXPECT_EQ(b.w1, 0.0);
    // brute force on the rounded design: no negative Lambda below the certified band
    EXPECT_GE(first_negative(q, r.margin_w2), r.margin_w2);
    // the margin: with kp kf raised by it, still positive up to margin_w2 (brute force)
    network::PffParams m = r.params;
    m.kf *= 1 + o.margin;
    EXPECT_GE(first_negative(m, r.margin_w2), r.margin_w2);
    EXPECT_LT(r.params.ks, network::pff_ks_bound(r.params));  // strictly inside (4.19)
    const double env = envelope_optimum(o);
    EXPECT_GE(r.margin_w2, 0.98 * env) << "robust band " << r.margin_w2 << " vs envelope optimum " << env;
    EXPECT_LE(r.margin_w2, env * (1 + 1e-9));
    EXPECT_EQ(r.curve_constraint_active, d >= 1.0);
  }
}

// The envelope and actual objectives still solve (4.23) exactly: at d = 1 s the envelope optimum
// has the early crossing the issue describes.
TEST(Tuner, EnvelopeObjectiveAtOneSecondKeepsTheThesisOptimum) {
  TuneOptions o;
  o.d = 1.0;
  o.objective = Objective::kEnvelope;
  TuneResult r = tune(o);
  EXPECT_NEAR(r.w2, envelope_optimum(o), 1e-8 * r.w2);
  EXPECT_FALSE(r.stable_from_zero);
  EXPECT_TRUE(r.check.early_crossing);
}

// The adaptive cross-check spends its first round only when it finds nothing better, and keeps
// the optimum of the full budget.
TEST(Tuner, AdaptiveGlobalCrossCheckKeepsTheOptimum) {
  TuneOptions o;
  o.objective = Objective::kEnvelope;
  TuneResult a = tune(o);
  o.global_min_evaluations = o.global_evaluations;  // the old fixed 20000
  TuneResult f = tune(o);
  EXPECT_NEAR(a.w2, f.w2, 1e-9 * f.w2);
  EXPECT_LT(a.evaluations, f.evaluations);
}

// Force fidelity (4.31): the closed form of profiles.hpp against lib/network's force_fidelity on
// the hybrid matrix (with and without the delay).
TEST(Profiles, ForceFidelityClosedFormMatchesHybridMatrix) {
  network::PffParams L;  // thesis sensitivity setting
  L.km = 3;
  ProfileOptions po;
  for (FidelityModel fm : {FidelityModel::kDelayed, FidelityModel::kDelayFree}) {
    po.fidelity = fm;
    network::PffParams h = L;
    h.ms *= 7;
    h.bs *= 7;
    h.ks *= 7;
    network::PffParams hd = h;
    if (fm == FidelityModel::kDelayFree) hd.d = 0;
    const network::HybridMatrix H = network::HybridMatrix::from_pff(hd);
    for (double w : {0.1, 0.7, 3.0, 10.0, 55.0}) {
      const double ref = std::abs(network::force_fidelity(H, po.env, w)) / L.kf;
      EXPECT_NEAR(kt_over_kf(L, 7.0, po, w), ref, 1e-12 * ref);
    }
  }
}

// Brute force: deviation of L scaled by S over a dense band grid, through the hybrid matrix.
double brute_dev(const network::PffParams& L, double S, const ProfileOptions& po) {
  network::PffParams h = L;
  h.ms *= S;
  h.bs *= S;
  h.ks *= S;
  if (po.fidelity == FidelityModel::kDelayFree) h.d = 0;
  const network::HybridMatrix H = network::HybridMatrix::from_pff(h);
  double m = 0;
  for (int i = 0; i <= 20000; ++i) {
    const double w = po.wlo * std::pow(po.whi / po.wlo, i / 20000.0);
    m = std::max(m, std::fabs(20 * std::log10(std::abs(network::force_fidelity(H, po.env, w)) / L.kf)));
  }
  return m;
}

TEST(Profiles, HighProfileIsTheSmallestScaleMeetingTheFidelityTarget) {
  TuneOptions o;
  TuneResult r = tune(o);
  for (FidelityModel fm : {FidelityModel::kDelayed, FidelityModel::kDelayFree}) {
    SCOPED_TRACE(to_string(fm));
    ProfileOptions po;
    po.fidelity = fm;
    ProfilesResult pr = make_profiles(r.params, po);
    ASSERT_TRUE(pr.target_met);
    EXPECT_GT(pr.scale, 1.0);
    EXPECT_NEAR(pr.scale, pr.scale_required, 0);
    EXPECT_LE(pr.metrics_H.kt_deviation_db, po.tolerance_db * (1 + 1e-9));
    EXPECT_LE(brute_dev(r.params, pr.scale, po), po.tolerance_db * (1 + 1e-9));
    // the smallest: 0.5 % less fails (brute force), and every larger factor on a scan meets it
    EXPECT_GT(brute_dev(r.params, 0.995 * pr.scale, po), po.tolerance_db);
    for (double f : {1.01, 1.5, 3.0, 10.0, 1e3}) EXPECT_LE(brute_dev(r.params, f * pr.scale, po), po.tolerance_db);
    // same poles
    EXPECT_NEAR(pr.H.bs / pr.H.ms, r.params.bs / r.params.ms, 1e-12);
    EXPECT_NEAR(pr.H.ks / pr.H.ms, r.params.ks / r.params.ms, 1e-9);
    EXPECT_GT(pr.metrics_H.z_width, pr.metrics_L.z_width);
    EXPECT_GT(pr.metrics_L.kt_deviation_db, pr.metrics_H.kt_deviation_db);
    // a sane factor (the 92 525 came from the Zt target)
    EXPECT_LT(pr.scale, 100.0);
  }
}

TEST(Profiles, PhysicalLimitsCapTheScaleAndTheBestWithinIsReported) {
  TuneOptions o;
  TuneResult r = tune(o);
  ProfileOptions po;
  const ProfilesResult free = make_profiles(r.params, po);
  // ks limit below what the target needs: H is at the limit, target not met, fidelity reported
  po.ks_max = 0.5 * free.H.ks;
  ProfilesResult c = make_profiles(r.params, po);
  EXPECT_FALSE(c.target_met);
  EXPECT_EQ(c.limited_by, "--ks-max");
  EXPECT_LE(c.H.ks, po.ks_max * (1 + 1e-12));
  EXPECT_GT(c.metrics_H.kt_deviation_db, po.tolerance_db);
  EXPECT_NEAR(c.metrics_H.kt_deviation_db, brute_dev(r.params, c.scale, po), 1e-3);
  // best within the limits: no factor in [1, cap] on a scan does better (brute force)
  for (int i = 0; i <= 20; ++i) {
    const double s = std::pow(c.scale_cap, i / 20.0);
    EXPECT_GE(brute_dev(r.params, s, po), c.metrics_H.kt_deviation_db - 1e-3);
  }
  // force limit and penetration: ks <= F / x
  po = {};
  po.force_max = 10;
  po.penetration_max = 0.005;
  c = make_profiles(r.params, po);
  EXPECT_LE(c.H.ks, 2000 * (1 + 1e-12));
  EXPECT_EQ(c.target_met, free.H.ks <= 2000);
  po = {};
  po.ms_max = 2 * free.H.ms;  // not binding
  c = make_profiles(r.params, po);
  EXPECT_TRUE(c.target_met);
  EXPECT_NEAR(c.scale, free.scale, 1e-12 * free.scale);
  // a limit below L itself is a usage error naming it
  po = {};
  po.ks_max = 0.5 * r.params.ks;
  try {
    make_profiles(r.params, po);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--ks-max"), std::string::npos);
  }
  po = {};
  po.force_max = 10;  // without --penetration-max
  EXPECT_THROW(make_profiles(r.params, po), UsageError);
}

TEST(Profiles, UserScaleGivesExactlyThatProfile) {
  TuneOptions o;
  TuneResult r = tune(o);
  ProfileOptions po;
  po.scale = 7.5;
  ProfilesResult pr = make_profiles(r.params, po);
  EXPECT_EQ(pr.scale, 7.5);
  EXPECT_EQ(pr.H.ms, r.params.ms * 7.5);
  EXPECT_EQ(pr.H.bs, r.params.bs * 7.5);
  EXPECT_EQ(pr.H.ks, r.params.ks * 7.5);
  EXPECT_TRUE(pr.user_scale);
  EXPECT_EQ(pr.target_met, brute_dev(r.params, 7.5, po) <= po.tolerance_db);
}

// The crossing search's second-order certificate (lib/network pff.cpp) only speeds up the
// near-tangent analyses of the robust ks search: the default tune gives the same optimum with the
// first-order search alone, at short and long delays.
TEST(Tuner, RobustOptimumIsTheSameWithTheFirstOrderCrossingSearch) {
  for (double d : {0.01, 0.1, 1.0, 2.0, 5.0}) {
    SCOPED_TRACE(::testing::Message() << "d = " << d);
    TuneOptions o;
    o.d = d;
    const TuneResult a = tune(o);
    network::pff_set_second_order(false);
    const TuneResult b = tune(o);
    network::pff_set_second_order(true);
    EXPECT_NEAR(a.w2, b.w2, 1e-9 * b.w2);
    EXPECT_NEAR(a.margin_w2, b.margin_w2, 1e-9 * b.margin_w2);
    EXPECT_NEAR(a.params.ks, b.params.ks, 1e-9 * b.params.ks);
    EXPECT_NEAR(a.params.bs, b.params.bs, 1e-9 * b.params.bs);
    EXPECT_EQ(a.stable_from_zero, b.stable_from_zero);
  }
}
