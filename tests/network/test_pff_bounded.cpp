// Bounded work of the PF-F Llewellyn analysis at extreme parameters (issue 18): the cases that
// walked every hump of sin^2(w d) (or never progressed) answer in a bounded number of curve
// evaluations, with w1/w2 checked against an independent long-double computation in local
// coordinates about the zero pi/d of sin(w d); out-of-range parameter sets are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "teletune/network/pff.hpp"

using namespace teletune::network;

namespace {
using ld = long double;
constexpr ld kPiL = 3.141592653589793238462643383279502884L;

PffParams thesis_with(double bm, double ks) {
  PffParams p;  // bm 4, ms 1, bs 10, ks 20, kp 1, kf 0.3, d 0.1
  p.bm = bm;
  p.ks = ks;
  return p;
}

// Literal (4.15) in long double (exponent range 1e4932: no overflow of ks^2 or w^4 ms^2), with the
// delay term written about the zero w = (k pi + u) / d: sin^2(w d) = sin^2(u).
ld lambda_local(const PffParams& p, int k, ld u) {
  const ld w = (k * kPiL + u) / p.d;
  const ld bm = p.bm, ms = p.ms, bs = p.bs, ks = p.ks;
  const ld r = 2 * w * w * bs * bm / (w * w * bs * bs + (w * w * ms - ks) * (w * w * ms - ks));
  const ld s = std::sin(u);
  return r - 2 * static_cast<ld>(p.kp) * p.kf * s * s;
}

// Root of lambda_local in u on [a, b] (opposite signs), by bisection to the last bit.
ld bisect_local(const PffParams& p, int k, ld a, ld b) {
  const bool neg_a = lambda_local(p, k, a) < 0;
  for (int i = 0; i < 20000 && a != b; ++i) {
    const ld m = a / 2 + b / 2;
    if (m == a || m == b) break;
    (((lambda_local(p, k, m) < 0) == neg_a) ? a : b) = m;
  }
  return a / 2 + b / 2;
}

// Local brute force of the sliver around pi/d: on a logarithmic grid of u in both directions the
// sign changes nearest to u = 0 (where Lambda = R(pi/d) > 0), refined by bisection.
struct Sliver {
  ld u1, u2;
};
Sliver sliver_brute_force(const PffParams& p) {
  EXPECT_GT(lambda_local(p, 1, 0), 0);
  Sliver s{};
  for (int side : {-1, 1}) {
    ld prev = 0;
    for (ld e = -300; e <= 0; e += 0.25L) {
      const ld u = side * std::pow(10.0L, e) * (kPiL / 2);
      if (lambda_local(p, 1, u) < 0) {
        (side < 0 ? s.u1 : s.u2) = bisect_local(p, 1, prev, u);
        break;
      }
      prev = u;
    }
  }
  return s;
}

void expect_sliver_band(const PffParams& p) {
  ASSERT_EQ(p.validate(), "");
  ASSERT_EQ(pff_range_check(p), "");
  const StabilityBand b = analyze_pff(p);
  ASSERT_EQ(b.range_error, nullptr) << b.range_error;
  EXPECT_LE(b.evaluations, 1000);
  EXPECT_TRUE(b.early_crossing);
  EXPECT_EQ(b.band, Band::kBounded);
  const Sliver s = sliver_brute_force(p);
  ASSERT_LT(s.u1, 0);
  ASSERT_GT(s.u2, 0);
  const ld w1 = (kPiL + s.u1) / p.d, w2 = (kPiL + s.u2) / p.d, width = (s.u2 - s.u1) / p.d;
  EXPECT_NEAR(b.w1, static_cast<double>(w1), 1e-10 * static_cast<double>(w1));
  EXPECT_NEAR(b.w2, static_cast<double>(w2), 1e-10 * static_cast<double>(w2));
  // The width is resolved in local coordinates although w1 == w2 in double.
  EXPECT_NEAR(b.band_width, static_cast<double>(width), 1e-8 * static_cast<double>(width));
  EXPECT_GT(b.band_width, 0.0);
}
}  // namespace

TEST(PffBounded, Ks1e30IsASliverAroundPiOverD) { expect_sliver_band(thesis_with(4, 1e30)); }
TEST(PffBounded, Ks1e40IsASliverAroundPiOverD) { expect_sliver_band(thesis_with(4, 1e40)); }
TEST(PffBounded, Bm1e100Ks1e100IsASliverAroundPiOverD) { expect_sliver_band(thesis_with(1e100, 1e100)); }

TEST(PffBounded, Ks1e300IsRefused) {
  // R(pi/d) ~ 1e-595: the sliver around pi/d (relative width 1e-298) is below double range.
  const PffParams p = thesis_with(4, 1e300);
  const StabilityBand b = analyze_pff(p);
  ASSERT_NE(b.range_error, nullptr);
  EXPECT_LE(b.evaluations, 1000);
  const std::string m = pff_range_message(p, b.range_error);
  EXPECT_NE(m.find("--ks"), std::string::npos) << m;
  EXPECT_NE(m.find("double precision"), std::string::npos) << m;
}

TEST(PffBounded, Bm1e40AnswersFromTheEnvelopeWithinOnePeriod) {
  // The period pi/d = 31 rad/s is 1e-20 of w2 ~ 6e20: below the resolution of w. w2 comes from the
  // envelope, certified to pi/(2d); the envelope root checked against (4.22) in long double.
  const PffParams p = thesis_with(1e40, 20);
  ASSERT_EQ(pff_range_check(p), "");
  const StabilityBand b = analyze_pff(p);
  ASSERT_EQ(b.range_error, nullptr) << b.range_error;
  EXPECT_LE(b.evaluations, 1000);
  EXPECT_FALSE(b.early_crossing);
  EXPECT_EQ(b.w1, 0.0);
  const ld kk = static_cast<ld>(p.kp) * p.kf, ms = p.ms, bs = p.bs, ks = p.ks, bm = p.bm;
  const ld a = kk * ms * ms, bq = kk * bs * bs - 2 * kk * ks * ms - bs * bm, c = kk * ks * ks;
  const ld high = std::sqrt((-bq + std::sqrt(bq * bq - 4 * a * c)) / (2 * a));
  EXPECT_NEAR(b.w2_envelope, static_cast<double>(high), 1e-14 * static_cast<double>(high));
  const double period = std::numbers::pi / p.d;
  EXPECT_DOUBLE_EQ(b.w2_uncertainty, period / 2);
  EXPECT_GE(b.w2, b.w2_envelope);  // > in exact arithmetic; equal at the resolution of w
  EXPECT_LE(b.w2, b.w2_envelope + period);
  EXPECT_LT(b.w2_uncertainty, 1e-10 * b.w2);
  EXPECT_EQ(b.band, Band::kBounded);
}

TEST(PffBounded, EnvelopeShortcutAgreesWithTheSearchBelowIt) {
  // Just below the shortcut (x_high ~ 1e10 periods) the hump-by-hump search near x_high runs in
  // local coordinates; its w2 must lie in the bracket the shortcut certifies above it.
  for (double bm : {1e15, 1e17, 1e19}) {
    const PffParams p = thesis_with(bm, 20);
    const StabilityBand b = analyze_pff(p);
    ASSERT_EQ(b.range_error, nullptr);
    EXPECT_EQ(b.w2_uncertainty, 0.0);
    const double period = std::numbers::pi / p.d;
    EXPECT_GT(b.w2, b.w2_envelope * (1 - 1e-15)) << bm;
    EXPECT_LE(b.w2, b.w2_envelope + period) << bm;
    EXPECT_LE(b.evaluations, 2000);
  }
}

TEST(PffBounded, RandomExtremeSetsAnswerOrRefuseInBoundedWork) {
  // Log-uniform over 1e-300..1e300 (delays 1e-9..1e4 s): every set is refused by the range check,
  // refused by the search (range_error), or answered with finite, ordered crossings.
  std::mt19937_64 rng(18);
  auto logu = [&](double a, double b) {
    return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(rng));
  };
  int answered = 0, refused = 0;
  for (int i = 0; i < 20000; ++i) {
    PffParams p;
    p.bm = logu(1e-300, 1e300);
    p.ms = logu(1e-300, 1e300);
    p.bs = logu(1e-300, 1e300);
    p.ks = logu(1e-300, 1e300);
    p.kp = logu(1e-300, 1e300);
    p.kf = logu(1e-300, 1e300);
    p.d = logu(1e-9, 1e4);
    if (i % 2) {  // half of them with moderate scales, so that many are answered
      p.bm = logu(1e-30, 1e30);
      p.ks = logu(1e-30, 1e30);
      p.ms = logu(1e-10, 1e10);
      p.bs = logu(1e-10, 1e10);
      p.kp = logu(1e-5, 1e5);
      p.kf = logu(1e-5, 1e5);
    }
    const StabilityBand b = analyze_pff(p);
    ASSERT_LE(b.evaluations, kMaxPffEvaluations) << "bm=" << p.bm << " ms=" << p.ms << " bs=" << p.bs << " ks=" << p.ks
                                                 << " kp=" << p.kp << " kf=" << p.kf << " d=" << p.d;
    if (!pff_range_check(p).empty() || b.range_error) {
      ++refused;
      continue;
    }
    ++answered;
    SCOPED_TRACE(::testing::Message() << "bm=" << p.bm << " ms=" << p.ms << " bs=" << p.bs << " ks=" << p.ks
                                      << " kp=" << p.kp << " kf=" << p.kf << " d=" << p.d);
    ASSERT_EQ(b.band, Band::kBounded);
    EXPECT_LE(b.evaluations, 5000);
    EXPECT_TRUE(std::isfinite(b.w1) && std::isfinite(b.w2) && std::isfinite(b.band_width));
    EXPECT_GE(b.w2, b.w1);
    EXPECT_GT(b.band_width, 0.0);
    EXPECT_EQ(b.early_crossing, b.w1 > 0);
    EXPECT_EQ(b.envelope_conservative, !(b.w2 < b.w2_envelope));
  }
  EXPECT_GT(answered, 5000);
  EXPECT_GT(refused, 5000);
}

// The evaluation cap (met only near a tangency: Lambda touching 0) is flagged as the search's own
// limit, apart from the range refusals, so that the CLI can exit 1 (numerical) instead of 2.
TEST(PffBounded, SearchLimitIsFlaggedApartFromRangeRefusals) {
  PffParams p;
  p.bm = 4;
  p.ms = 1;
  p.bs = 7.16425574;
  p.ks = 9.7248065181492276;  // within 1e-9 of the ks where the curve touches 0 near w = 0.18
  p.kp = 1;
  p.kf = 0.303;
  p.d = 1;
  // The second-order certificate (the default) answers this near-tangency cheaply and certified; the
  // first-order search alone meets the cap there, which is how the flag is exercised.
  const StabilityBand c = analyze_pff(p);
  ASSERT_EQ(c.range_error, nullptr) << c.range_error;
  EXPECT_LE(c.evaluations, 2000);
  pff_set_second_order(false);
  const StabilityBand b = analyze_pff(p);
  pff_set_second_order(true);
  EXPECT_EQ(c.early_crossing, false);
  // The curve dips to -7e-11 near w = 0.181 (40-digit check): the crossing just before it is found.
  EXPECT_LT(c.w2, 0.19);
  EXPECT_GT(lambda_local(p, 0, c.w2 * (1 - 1e-8) * p.d), 0);
  EXPECT_LT(lambda_local(p, 0, c.w2 * (1 + 1e-3) * p.d), 0);
  ASSERT_NE(b.range_error, nullptr);
  EXPECT_TRUE(b.search_limit);
  EXPECT_GT(b.evaluations, kMaxPffEvaluations);
  EXPECT_TRUE(pff_range_check(p).empty());  // representable parameters
  const std::string m = pff_search_limit_message(p, b);
  EXPECT_NE(m.find("numerical limit"), std::string::npos) << m;
  EXPECT_NE(m.find("near-tangency"), std::string::npos) << m;
  p.bm = 1e200;
  p.bs = 1e-200;
  const StabilityBand r = analyze_pff(p);
  ASSERT_NE(r.range_error, nullptr);
  EXPECT_FALSE(r.search_limit);
}
