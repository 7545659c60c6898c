// PF-F Llewellyn analysis: the reference cases, closed forms, and an independent brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "teletune/core/json.hpp"
#include "teletune/network/hybrid.hpp"
#include "teletune/network/pff.hpp"

using namespace teletune;
using namespace teletune::network;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

PffParams from_json(const Json& in) {
  PffParams p;
  p.bm = in["bm"];
  p.ms = in["ms"];
  p.bs = in["bs"];
  p.ks = in["ks"];
  p.kp = in["kp"];
  p.kf = in["kf"];
  p.d = in["d"];
  return p;
}

double jnum(const Json& j) { return j.is_null() ? kInf : j.get<double>(); }

// Independent brute force: literal (4.15) sampled densely, first sign changes by bisection.
struct Brute {
  double w1 = 0, w2 = kInf;
};
Brute brute_force(const PffParams& p, double wmax, double step) {
  auto lam = [&](double w) {
    const double r = 2 * w * w * p.bs * p.bm / (w * w * p.bs * p.bs + std::pow(w * w * p.ms - p.ks, 2));
    const double s = std::sin(w * p.d);
    return r - 2 * p.kp * p.kf * s * s;
  };
  auto bisect = [&](double a, double b) {
    const bool sa = lam(a) < 0;
    for (int i = 0; i < 200 && b - a > 1e-14 * b; ++i) {
      const double m = 0.5 * (a + b);
      ((lam(m) < 0) == sa ? a : b) = m;
    }
    return 0.5 * (a + b);
  };
  Brute out;
  double w = step;
  bool neg = lam(w) < 0;
  bool have_w1 = !neg;
  for (double x = w + step; x <= wmax; x += step) {
    const bool n = lam(x) < 0;
    if (!have_w1 && !n) {
      out.w1 = bisect(x - step, x);
      have_w1 = true;
    } else if (have_w1 && n) {
      out.w2 = bisect(x - step, x);
      return out;
    }
  }
  return out;
}
}  // namespace

TEST(Pff, ReferenceCases) {
  Json ref = parse_json_file(std::string(TELETUNE_REFERENCE_DIR) + "/network_cases.json");
  for (const auto& c : ref["stability"]) {
    SCOPED_TRACE(c["name"].get<std::string>());
    PffParams p = from_json(c["input"]);
    ASSERT_EQ(p.validate(), "");
    StabilityBand b = analyze_pff(p);
    const auto& e = c["expected"];
    auto near = [](double got, double want) {
      if (std::isinf(want)) {
        EXPECT_TRUE(std::isinf(got)) << got;
      } else {
        EXPECT_NEAR(got, want, 1e-9 * std::max(1.0, std::fabs(want)));
      }
    };
    near(b.w1, jnum(e["w1"]));
    near(b.w2, jnum(e["w2"]));
    near(b.w2_envelope, jnum(e["w2_envelope"]));
    near(b.ks_bound, jnum(e["ks_bound"]));
    EXPECT_EQ(b.early_crossing, e["early_crossing"].get<bool>());
  }
}

TEST(Pff, LambdaVanishesAtCrossingAndIsPositiveBelow) {
  PffParams p;  // thesis sensitivity setting
  StabilityBand b = analyze_pff(p);
  ASSERT_EQ(b.band, Band::kBounded);
  EXPECT_NEAR(pff_lambda(p, b.w2), 0.0, 1e-9);
  for (int i = 1; i < 1000; ++i) {
    const double w = b.w2 * i / 1000.0;
    EXPECT_GT(pff_lambda(p, w), 0.0) << w;
  }
  EXPECT_LT(pff_lambda(p, b.w2 * (1 + 1e-6)), 0.0);
}

TEST(Pff, LambdaAboveEnvelopeAndPositiveBetweenEnvelopeRoots) {
  PffParams p;
  EnvelopeRoots r = pff_envelope_roots(p);
  ASSERT_TRUE(std::isfinite(r.high));
  EXPECT_NEAR(pff_lambda_min(p, r.high), 0.0, 1e-12);
  EXPECT_NEAR(pff_lambda_min(p, r.low), 0.0, 1e-12);
  for (int i = 0; i <= 4000; ++i) {
    const double w = 1e-3 * std::pow(10.0, i / 800.0);
    EXPECT_GE(pff_lambda(p, w), pff_lambda_min(p, w) - 1e-15);
    if (w > r.low * (1 + 1e-9) && w < r.high * (1 - 1e-9)) {
      EXPECT_GT(pff_lambda(p, w), 0.0);
    }
  }
  // (4.22) literal form agrees with the stable root formula.
  const double kk = p.kp * p.kf;
  const double a = kk * p.ms * p.ms, bq = kk * p.bs * p.bs - 2 * kk * p.ks * p.ms - p.bs * p.bm,
               c = kk * p.ks * p.ks;
  EXPECT_NEAR(r.high, std::sqrt((-bq + std::sqrt(bq * bq - 4 * a * c)) / (2 * a)), 1e-10 * r.high);
}

TEST(Pff, NoCrossingWithoutDelayOrForceFeedback) {
  PffParams p;
  p.d = 0;
  StabilityBand b = analyze_pff(p);
  EXPECT_EQ(b.band, Band::kUnbounded);
  EXPECT_TRUE(std::isinf(b.w2));
  EXPECT_TRUE(std::isinf(b.ks_bound));
  p.d = 0.5;
  p.kf = 0;
  b = analyze_pff(p);
  EXPECT_EQ(b.band, Band::kUnbounded);
  EXPECT_TRUE(std::isinf(b.w2));
  EXPECT_TRUE(std::isinf(b.w2_envelope));
  for (double w : {1e-3, 1.0, 1e3}) EXPECT_GT(pff_lambda(p, w), 0.0);
}

TEST(Pff, EarlyCrossingEqualityDecidedByQuarticTerm) {
  PffParams p;
  p.ks = pff_ks_bound(p);  // w^2 coefficient exactly 0
  // w^4 coefficient sign: 2 kk d^2 [d^2/3 - (bs^2 - 2 ks ms)/ks^2]
  const double c4 = p.d * p.d / 3 - (p.bs * p.bs - 2 * p.ks * p.ms) / (p.ks * p.ks);
  EXPECT_EQ(pff_early_crossing(p), c4 < 0);
  // Check against the curve itself near 0.
  const double w = 1e-2;
  EXPECT_EQ(pff_lambda(p, w) < 0, c4 < 0);
  p.ks *= 1.01;
  EXPECT_TRUE(pff_early_crossing(p));
  p.ks /= 1.02;
  EXPECT_FALSE(pff_early_crossing(p));
}

TEST(Pff, EnvelopeNotAlwaysConservative) {
  // Sets whose first band ends below the envelope's lower root exist (a sin^2 hump arrives
  // before the rational part has risen above 2 kp kf); each must report envelope_conservative
  // false, and every report must match w2 < w2_envelope.
  std::mt19937_64 rng(42);
  auto logu = [&](double a, double b) {
    return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(rng));
  };
  int below_low = 0;
  for (int i = 0; i < 20000; ++i) {
    PffParams p;
    p.bm = logu(0.1, 100);
    p.ms = logu(0.01, 10);
    p.bs = logu(0.1, 1000);
    p.ks = logu(0.01, 1000);
    p.kf = logu(0.05, 2);
    p.d = logu(1e-3, 5);
    StabilityBand b = analyze_pff(p);
    EXPECT_EQ(b.envelope_conservative, !(b.w2 < b.w2_envelope));
    if (b.w2 < b.w_envelope_low) {
      ++below_low;
      EXPECT_FALSE(b.envelope_conservative);
      EXPECT_GE(pff_lambda_min(p, b.w2), -2 * p.kp * p.kf);  // sanity: it is a real crossing
      EXPECT_NEAR(pff_lambda(p, b.w2), 0.0, 1e-8);
    }
  }
  EXPECT_GT(below_low, 10);
}

TEST(Pff, AgreesWithBruteForceOnRandomSets) {
  std::mt19937_64 rng(20261214);
  auto logu = [&](double a, double b) {
    return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(rng));
  };
  int compared = 0, early = 0, nonconservative = 0;
  for (int i = 0; i < 2500; ++i) {
    PffParams p;
    p.bm = logu(0.1, 100);
    p.ms = logu(0.01, 10);
    p.bs = logu(0.1, 1000);
    p.ks = logu(0.01, 1000);
    p.kp = logu(0.2, 5);
    p.kf = logu(0.05, 2);
    p.d = logu(1e-3, 5);
    StabilityBand b = analyze_pff(p);
    ASSERT_EQ(b.band, Band::kBounded);
    const double period = std::numbers::pi / p.d;
    const double wmax = (std::isfinite(b.w2_envelope) ? std::floor(b.w2_envelope / period) + 2 : 2) * period;
    const double w0 = std::sqrt(p.ks / p.ms);
    const double step = std::min({period / 3000, wmax / 3e4, std::max(w0, 1e-6) / 200, b.w2 / 300});
    if (wmax / step > 2e6) continue;  // keep the test fast: skip extreme scale ratios
    Brute br = brute_force(p, wmax, step);
    SCOPED_TRACE(::testing::Message() << "bm=" << p.bm << " ms=" << p.ms << " bs=" << p.bs << " ks=" << p.ks
                                      << " kp=" << p.kp << " kf=" << p.kf << " d=" << p.d);
    EXPECT_NEAR(b.w2, br.w2, 1e-8 * br.w2);
    EXPECT_NEAR(b.w1, br.w1, 1e-8 * std::max(br.w1, 1e-3));
    ++compared;
    early += b.early_crossing;
    nonconservative += !b.envelope_conservative;
  }
  EXPECT_GT(compared, 2000);
  EXPECT_GT(early, 50);            // the sample covers early crossings...
  EXPECT_GT(nonconservative, 50);  // ...and non-conservative envelopes
}

TEST(Pff, ValidateNamesBadParameter) {
  PffParams p;
  p.bs = 0;
  EXPECT_NE(p.validate().find("bs"), std::string::npos);
  p = {};
  p.d = -1;
  EXPECT_NE(p.validate().find("delay"), std::string::npos);
  p = {};
  p.ms = std::nan("");
  EXPECT_NE(p.validate().find("ms"), std::string::npos);
}

TEST(Pff, AtTheKsBoundTheBandIsTheLimitFromBelow) {
  // Equality in (4.18): rounding must not create a crossing at w ~ 0 (regression).
  PffParams p;
  p.bs = 9.45248993977253;
  p.ks = pff_ks_bound(p);
  StabilityBand at = analyze_pff(p);
  p.ks *= 1 - 1e-9;
  StabilityBand below = analyze_pff(p);
  EXPECT_FALSE(at.early_crossing);
  EXPECT_NEAR(at.w2, below.w2, 1e-6 * below.w2);
  EXPECT_GT(at.w2, 1.0);
}
