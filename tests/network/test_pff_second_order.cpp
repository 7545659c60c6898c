// The crossing search's second-order certificate (pff.cpp) near tangencies of the Llewellyn curve:
// on random sets tuned to touch zero (kp kf = the minimum of R / (2 sin^2(w d)) times 1 -+ delta),
// the certified search never accepts a curve that a dense long-double scan finds negative, agrees
// with the first-order search alone, and spends a few hundred evaluations where the first-order
// search needs ~delta^-1/2 of them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "teletune/network/pff.hpp"

using namespace teletune::network;

namespace {
using ld = long double;

// rho(w) = R(w) / (2 sin^2(w d)): Lambda >= 0 exactly where kp kf <= rho (literal (4.15), long double).
ld rho(const PffParams& p, ld w) {
  const ld bm = p.bm, ms = p.ms, bs = p.bs, ks = p.ks;
  const ld r = 2 * w * w * bs * bm / (w * w * bs * bs + (w * w * ms - ks) * (w * w * ms - ks));
  const ld s = std::sin(w * static_cast<ld>(p.d));
  return r / (2 * s * s);
}
ld lambda(const PffParams& p, ld w) {
  const ld s = std::sin(w * static_cast<ld>(p.d));
  return 2 * s * s * (rho(p, w) - static_cast<ld>(p.kp) * p.kf);
}

struct Tangent {
  bool ok = false;
  ld w = 0, rho = 0;  // the touching point and kp kf there
};
// First interior local minimum of rho on (0, 3 pi / d), refined by golden section; ok when rho(0+)
// is above it (by 1e-6 relative), so that kp kf = rho_min is a first tangency.
Tangent first_tangent(const PffParams& p) {
  const int n = 30000;
  const ld top = 3 * 3.14159265358979323846L / p.d, dw = top / n;
  ld prev2 = rho(p, dw), prev = rho(p, 2 * dw);
  for (int i = 3; i <= n; ++i) {
    const ld cur = rho(p, i * dw);
    if (prev < prev2 && prev <= cur) {
      ld a = (i - 2) * dw, b = i * dw;
      const ld gr = (std::sqrt(5.0L) - 1) / 2;
      for (int k = 0; k < 200; ++k) {
        const ld c = b - gr * (b - a), d = a + gr * (b - a);
        (rho(p, c) < rho(p, d) ? b : a) = (rho(p, c) < rho(p, d) ? d : c);
      }
      Tangent t;
      t.w = (a + b) / 2;
      t.rho = rho(p, t.w);
      const ld start = static_cast<ld>(p.bm) * p.bs / (static_cast<ld>(p.ks) * p.ks * p.d * p.d);  // rho(0+)
      t.ok = start > t.rho * (1 + 1e-6L);  // the first local minimum: rho is above it before
      return t;
    }
    prev2 = prev;
    prev = cur;
  }
  return {};
}

std::vector<PffParams> near_tangent_bases(int want, unsigned seed) {
  std::mt19937_64 rng(seed);
  auto logu = [&](double a, double b) {
    return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(rng));
  };
  std::vector<PffParams> v;
  for (int tries = 0; static_cast<int>(v.size()) < want && tries < 4 * want; ++tries) {
    PffParams p;
    p.bm = logu(0.5, 10);
    p.ms = logu(0.3, 3);
        p.d = logu(0.05, 6);
    p.kp = 1;
    // rho decreases from w = 0 (so it has an interior minimum in the first hump, like the robust
    // tune's sets at d >= 1 s) when the w^4 coefficient of (4.18) at kp kf = rho(0+) is negative:
    // 1/Q^2 > 2 + X0^2/3, i.e. bs^2 > ks ms (2 + ks d^2 / (3 ms)).
    p.ks = logu(0.5, 50) / (p.d * p.d) * p.ms;
    p.bs = std::sqrt(p.ks * p.ms * (2 + p.ks * p.d * p.d / (3 * p.ms))) * logu(1.001, 1.5);
    p.kf = 0.3;
    const Tangent t = first_tangent(p);
    if (!t.ok) continue;
    p.kf = static_cast<double>(t.rho);
    v.push_back(p);
  }
  return v;
}

struct SecondOrderGuard {
  explicit SecondOrderGuard(bool on) : old(pff_second_order()) { pff_set_second_order(on); }
  ~SecondOrderGuard() { pff_set_second_order(old); }
  bool old;
};
}  // namespace

TEST(PffSecondOrder, NeverAcceptsANegativeCurveAndStaysCheapNearTangencies) {
  const auto bases = near_tangent_bases(24, 11);
  ASSERT_GE(bases.size(), 12u);
  int checked = 0;
  for (const PffParams& base : bases) {
    const Tangent t = first_tangent(base);
    ASSERT_TRUE(t.ok);
    for (double delta : {1e-4, 1e-6, 1e-8, 1e-10}) {
      for (int side : {-1, +1}) {
        PffParams p = base;
        p.kf = static_cast<double>(t.rho * (1 + side * static_cast<ld>(delta)));
        const StabilityBand b = analyze_pff(p);
        ASSERT_EQ(b.range_error, nullptr) << b.range_error;
        ASSERT_FALSE(b.early_crossing);
        const ld at = lambda(p, t.w);
        if (side > 0) {
          // Dips below zero at the touching point: the crossing must be found at or before it.
          ASSERT_LT(at, 0) << delta;
          EXPECT_LE(b.w2, static_cast<double>(t.w) * (1 + 1e-12)) << "accepted a negative curve, delta " << delta;
          EXPECT_GT(lambda(p, static_cast<ld>(b.w2) * (1 - 1e-9L)), 0);
        } else {
          ASSERT_GT(at, 0) << delta;
          EXPECT_GT(b.w2, static_cast<double>(t.w)) << delta;
          // Dense scan up to the reported w2 (and densely about the touching point): no negative point.
          const int n = 20000;
          for (int i = 1; i < n; ++i) {
            const ld w = static_cast<ld>(b.w2) * i / n * (1 - 1e-9L);
            ASSERT_GT(lambda(p, w), 0) << "missed a negative point at w = " << static_cast<double>(w);
          }
          for (int i = -2000; i <= 2000; ++i) {
            const ld w = t.w * (1 + i * 1e-7L);
            if (w < static_cast<ld>(b.w2) * (1 - 1e-9L)) {
              ASSERT_GT(lambda(p, w), 0);
            }
          }
        }
        // O(log 1/delta) work: the first-order search alone needs ~1e5 evaluations at delta 1e-8.
        EXPECT_LE(b.evaluations, 1500) << "delta " << delta << " side " << side;
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 96);
}

TEST(PffSecondOrder, SameAnswersAsTheFirstOrderSearch) {
  // Where the first-order search alone stays within its evaluation bound, both give the same w2.
  const auto bases = near_tangent_bases(12, 5);
  ASSERT_GE(bases.size(), 6u);
  long evals_old = 0, evals_new = 0;
  for (const PffParams& base : bases) {
    for (double delta : {1e-3, 1e-5, -1e-5, -1e-3}) {
      PffParams p = base;
      p.kf = base.kf * (1 + delta);
      StabilityBand a, b;
      {
        SecondOrderGuard off(false);
        a = analyze_pff(p);
      }
      b = analyze_pff(p);
      ASSERT_EQ(a.range_error, nullptr);
      ASSERT_EQ(b.range_error, nullptr);
      EXPECT_EQ(a.early_crossing, b.early_crossing);
      EXPECT_NEAR(b.w2, a.w2, 1e-10 * a.w2) << delta;
      EXPECT_NEAR(b.w1, a.w1, 1e-10 * std::max(a.w1, 1e-300));
      evals_old += a.evaluations;
      evals_new += b.evaluations;
    }
  }
  EXPECT_LT(evals_new, evals_old);
}

TEST(PffSecondOrder, RandomSetsAgreeWithTheFirstOrderSearch) {
  // Ordinary (not near-tangent) sets, delays 1 ms to 5 s, early crossings included.
  std::mt19937_64 rng(3);
  auto logu = [&](double a, double b) {
    return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(rng));
  };
  for (int i = 0; i < 3000; ++i) {
    PffParams p;
    p.bm = logu(0.1, 100);
    p.ms = logu(0.01, 10);
    p.bs = logu(0.1, 1000);
    p.ks = logu(0.01, 1000);
    p.kp = logu(0.2, 5);
    p.kf = logu(0.05, 2);
    p.d = logu(1e-3, 5);
    StabilityBand a;
    {
      SecondOrderGuard off(false);
      a = analyze_pff(p);
    }
    const StabilityBand b = analyze_pff(p);
    ASSERT_EQ((a.range_error == nullptr), (b.range_error == nullptr)) << i;
    if (a.range_error) continue;
    EXPECT_EQ(a.early_crossing, b.early_crossing);
    EXPECT_NEAR(b.w2, a.w2, 1e-10 * a.w2) << i;
    EXPECT_NEAR(b.w1, a.w1, 1e-10 * a.w1) << i;
    EXPECT_LE(b.evaluations, a.evaluations) << i;  // it only prunes
  }
}
