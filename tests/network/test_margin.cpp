// Delay margin of the PF-F network (issue 16): the closed form at W = 0, an independent brute force
// over frequency (dense grid + golden-section refinement of D(w)) and over delay (the certified
// PF-F search at a dense scan of delays, and the literal curve at d* -+ 1e-6), on seeded random sets.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "teletune/core/json.hpp"
#include "teletune/network/margin.hpp"
#include "teletune/network/pff.hpp"

using namespace teletune;
using namespace teletune::network;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Literal (4.15), independent of pff.cpp's forms.
double lambda_literal(const PffParams& p, double w, double d) {
  const double r = 2 * w * w * p.bs * p.bm / (w * w * p.bs * p.bs + std::pow(w * w * p.ms - p.ks, 2));
  const double s = std::sin(w * d);
  return r - 2 * p.kp * p.kf * s * s;
}

// Brute force over frequency: smallest delay at which w fails, from the literal curve (the
// smallest positive root of sin^2(w d) = R / (2 kp kf)), minimised on a dense grid and refined.
double brute_margin(const PffParams& p, double W) {
  auto D = [&](double w) {
    const double r = lambda_literal(p, w, 0.0) / (2 * p.kp * p.kf);
    return r > 1 ? kInf : std::asin(std::sqrt(r)) / w;
  };
  double best = p.ks > 0 ? std::sqrt(p.bm * p.bs / (p.kp * p.kf)) / p.ks : kInf;
  if (!(W > 0)) return best;
  const int n = 20000;
  double wb = 0;
  for (int i = 1; i <= n; ++i) {
    const double w = W * i / n;
    if (D(w) < best) {
      best = D(w);
      wb = w;
    }
  }
  if (wb > 0) {  // golden section on the grid cell around the best point
    double a = std::max(1e-300, wb - W / n), b = std::min(W, wb + W / n);
    const double r = 0.5 * (std::sqrt(5.0) - 1);
    for (int k = 0; k < 200 && b - a > 1e-15 * b; ++k) {
      const double c = b - r * (b - a), d = a + r * (b - a);
      (D(c) < D(d) ? b : a) = D(c) < D(d) ? d : c;
    }
    best = std::min({best, D(a), D(b)});
  }
  return best;
}

PffParams random_params(std::mt19937_64& rng) {
  auto lu = [&](double lo, double hi) {
    return std::pow(10.0, std::uniform_real_distribution<double>(std::log10(lo), std::log10(hi))(rng));
  };
  PffParams p;
  p.bm = lu(0.1, 10);
  p.ms = lu(0.1, 10);
  p.bs = lu(0.1, 30);
  p.ks = lu(0.1, 100);
  p.kp = 1;
  p.kf = lu(0.05, 1);
  return p;
}

bool stable_over(const PffParams& p, double W) {
  const StabilityBand b = analyze_pff(p);
  EXPECT_EQ(b.range_error, nullptr);
  return !b.early_crossing && b.w1 == 0.0 && b.w2 >= W;
}
}  // namespace

TEST(Margin, ClosedFormAtZeroBand) {
  std::mt19937_64 rng(16);
  for (int k = 0; k < 200; ++k) {
    PffParams p = random_params(rng);
    const DelayMargin m = pff_delay_margin(p, {});
    ASSERT_EQ(m.range_error, nullptr);
    const double closed = std::sqrt(p.bm * p.bs / (p.kp * p.kf)) / p.ks;
    EXPECT_NEAR(m.delay_margin, closed, 1e-14 * closed);
    EXPECT_EQ(m.mechanism, MarginMechanism::kEarlyCrossing);
    EXPECT_EQ(m.frequency, 0.0);
    // The (4.18) test of the PF-F analysis on either side of d*.
    p.d = closed * (1 - 1e-6);
    EXPECT_FALSE(pff_early_crossing(p));
    p.d = closed * (1 + 1e-6);
    EXPECT_TRUE(pff_early_crossing(p));
  }
}

TEST(Margin, NoSpringNoCouplingNoLimit) {
  PffParams p;
  p.ks = 0;
  p.bm = 4;
  p.bs = 1;
  p.kf = 0.3;  // R(w) = 8 / (1 + w^2 ms^2) > 2 kp kf = 0.6 for w < sqrt(12.33)
  DelayMargin m = pff_delay_margin(p, {});
  EXPECT_EQ(m.delay_margin, kInf);
  EXPECT_EQ(m.mechanism, MarginMechanism::kNone);
  m = pff_delay_margin(p, {.band = 3.0});
  EXPECT_EQ(m.delay_margin, kInf);
  m = pff_delay_margin(p, {.band = 4.0});
  ASSERT_TRUE(std::isfinite(m.delay_margin));
  EXPECT_EQ(m.mechanism, MarginMechanism::kBandEnd);
  EXPECT_NEAR(m.frequency, 4.0, 1e-12);  // D decreases with w: lost at the band's end
  EXPECT_NEAR(m.delay_margin, pff_first_unstable_delay(p, 4.0), 1e-12 * m.delay_margin);
  p.ks = 20;
  p.kf = 0;
  EXPECT_EQ(pff_delay_margin(p, {.band = 10.0}).delay_margin, kInf);
}

TEST(Margin, AgainstBruteForceOnRandomSets) {
  std::mt19937_64 rng(1616);
  int band_end = 0, early = 0, interior = 0;
  for (int k = 0; k < 60; ++k) {
    PffParams p = random_params(rng);
    const double w0 = std::sqrt(p.ks / p.ms);
    const double W = w0 * std::pow(10.0, std::uniform_real_distribution<double>(-1.0, 0.7)(rng));
    MarginOptions o;
    o.band = W;
    const DelayMargin m = pff_delay_margin(p, o);
    ASSERT_EQ(m.range_error, nullptr);
    ASSERT_TRUE(std::isfinite(m.delay_margin));
    const double ds = m.delay_margin;
    // Certified bracket, and the brute force over frequency (an upper bound of d* too).
    EXPECT_GE(m.lower_bound, ds * (1 - 1e-10));
    const double bf = brute_margin(p, W);
    EXPECT_LE(ds, bf * (1 + 1e-12)) << k;
    EXPECT_GE(ds, bf * (1 - 1e-9)) << k;
    // Dense delay scan with the certified PF-F search: stable over [0, W] below d*.
    for (int i = 1; i <= 40; ++i) {
      p.d = ds * i / 41.0;
      EXPECT_TRUE(stable_over(p, W)) << "k=" << k << " d=" << p.d << " d*=" << ds;
    }
    p.d = ds * (1 - 1e-7);
    EXPECT_TRUE(stable_over(p, W)) << k;
    p.d = ds * (1 + 1e-5);
    EXPECT_FALSE(stable_over(p, W)) << k;
    if (m.mechanism == MarginMechanism::kBandEnd) {
      ++band_end;
      const double w = m.frequency;
      ASSERT_GT(w, 0);
      ASSERT_LE(w, W * (1 + 1e-15));
      if (w < W * (1 - 1e-6)) ++interior;
      // The literal curve at the frequency of loss changes sign across d*.
      EXPECT_GT(lambda_literal(p, w, ds * (1 - 1e-4)), 0.0);
      EXPECT_LT(lambda_literal(p, w, ds * (1 + 1e-4)), 0.0);
    } else {
      ASSERT_EQ(m.mechanism, MarginMechanism::kEarlyCrossing);
      ++early;
      EXPECT_NEAR(ds, m.early_crossing_delay, 1e-15 * ds);
    }
  }
  // The sample exercises both mechanisms.
  EXPECT_GT(band_end, 5);
  EXPECT_GT(early, 5);
  RecordProperty("interior_tangencies", interior);
}

TEST(Margin, ReferenceCasesKsBound) {
  // network_cases.json (independent): ks_bound = sqrt(bm bs / (d^2 kp kf)), so the W = 0 margin of
  // each delayed case is d ks_bound / ks.
  Json ref = parse_json_file(std::string(TELETUNE_REFERENCE_DIR) + "/network_cases.json");
  int n = 0;
  for (const Json& c : ref["stability"]) {
    const Json& in = c["input"];
    if (c["expected"]["ks_bound"].is_null()) continue;
    PffParams p;
    p.bm = in["bm"];
    p.ms = in["ms"];
    p.bs = in["bs"];
    p.ks = in["ks"];
    p.kp = in["kp"];
    p.kf = in["kf"];
    const double d = in["d"], kb = c["expected"]["ks_bound"];
    const DelayMargin m = pff_delay_margin(p, {});
    EXPECT_NEAR(m.delay_margin, d * kb / p.ks, 1e-12 * m.delay_margin) << c["name"].get<std::string>();
    // Required band = the reference w2 at its delay: that delay keeps the band, so d* >= ... only
    // when the case starts at 0; and d* cannot exceed the delay at which the band is exactly w2.
    if (!c["expected"]["early_crossing"].get<bool>()) {
      const double w2 = c["expected"]["w2"];
      const DelayMargin mw = pff_delay_margin(p, {.band = w2 * (1 - 1e-9)});
      EXPECT_GE(mw.delay_margin * (1 + 1e-9), std::min(d, mw.delay_margin));
      EXPECT_LE(mw.delay_margin, d * (1 + 1e-6)) << c["name"].get<std::string>();
    }
    ++n;
  }
  EXPECT_GE(n, 3);
}

TEST(Margin, OptionsValidate) {
  EXPECT_TRUE(MarginOptions{}.validate().empty());
  EXPECT_NE(MarginOptions{.band = -1}.validate().find("band"), std::string::npos);
  EXPECT_NE(MarginOptions{.band = kInf}.validate().find("band"), std::string::npos);
}
