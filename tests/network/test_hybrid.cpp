// General hybrid-matrix analysis: agreement with the PF-F closed forms, the ideal transparent
// matrix, passivity (4.38) and pole conditions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "teletune/network/hybrid.hpp"
#include "teletune/network/transparency.hpp"

using namespace teletune::network;

TEST(Hybrid, PffMatrixGivesTheLlewellynCurve) {
  PffParams p;
  p.km = 3.0;
  p.mm = 2.0;
  HybridMatrix h = HybridMatrix::from_pff(p);
  for (double w : {0.01, 0.5, 3.0, 10.0, 42.0, 1e3}) {
    EXPECT_NEAR(llewellyn_eta(h, w), pff_lambda(p, w), 1e-12 * std::max(1.0, std::fabs(pff_lambda(p, w))));
    EXPECT_NEAR(llewellyn_envelope(h, w), pff_lambda_min(p, w), 1e-12);
  }
}

TEST(Hybrid, GeneralPathAgreesWithPffPath) {
  std::mt19937_64 rng(7);
  auto logu = [&](double a, double b) {
    return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(rng));
  };
  for (int i = 0; i < 60; ++i) {
    PffParams p;
    p.bm = logu(0.5, 50);
    p.ms = logu(0.1, 5);
    p.bs = logu(1, 100);
    p.ks = logu(0.1, 200);
    p.kp = logu(0.5, 2);
    p.kf = logu(0.1, 1);
    p.d = logu(0.01, 1);
    StabilityBand a = analyze_pff(p);
    HybridStability b = analyze_hybrid(HybridMatrix::from_pff(p));
    SCOPED_TRACE(i);
    ASSERT_TRUE(b.poles.ok);
    EXPECT_EQ(a.band, b.band);
    EXPECT_NEAR(a.w2, b.w2, 1e-8 * a.w2);
    if (a.early_crossing) EXPECT_NEAR(a.w1, b.w1, 1e-8 * a.w1);
    else EXPECT_EQ(b.w1, 0.0);
    if (std::isinf(a.w2_envelope)) EXPECT_TRUE(std::isinf(b.w2_envelope));
    else EXPECT_NEAR(a.w2_envelope, b.w2_envelope, 1e-8 * a.w2_envelope);
  }
}

TEST(Hybrid, IdealTransparentMatrixIsCos2wdMinusOne) {
  const double d = 0.2;
  HybridMatrix h = HybridMatrix::ideal(d);
  for (double w : {0.1, 1.0, 7.0, 30.0}) EXPECT_NEAR(llewellyn_eta(h, w), std::cos(2 * w * d) - 1, 1e-12);
  // Ideal transparency: Zt = Ze (with the round-trip delay).
  Environment e;
  for (double w : {0.1, 1.0, 10.0}) {
    cplx zt = transmitted_impedance(h, e, w);
    cplx want = e.at(w) * std::exp(cplx(0, -2 * w * d));
    EXPECT_NEAR(std::abs(zt - want), 0.0, 1e-9 * std::abs(want));
  }
}

TEST(Hybrid, PffWithoutDelayAndEqualScalingIsPassive) {
  PffParams p;
  p.d = 0;
  p.kp = p.kf = 0.7;
  p.km = 2.0;
  PassivityResult r = analyze_passivity(HybridMatrix::from_pff(p), 1.0);
  EXPECT_TRUE(r.poles.ok) << r.poles.reason;
  EXPECT_TRUE(r.passive);
  EXPECT_GE(r.raisbeck_worst_value, -1e-12);
  EXPECT_LE(r.scattering_norm, 1.0 + 1e-9);
  // Unequal scaling or delay breaks passivity.
  p.kf = 0.3;
  EXPECT_FALSE(analyze_passivity(HybridMatrix::from_pff(p), 1.0).passive);
  p.kf = 0.7;
  p.d = 0.1;
  PassivityResult q = analyze_passivity(HybridMatrix::from_pff(p), 1.0);
  EXPECT_FALSE(q.passive);
  EXPECT_GT(q.scattering_norm, 1.0);
}

TEST(Hybrid, PoleConditions) {
  HybridMatrix h = HybridMatrix::from_pff(PffParams{});
  EXPECT_TRUE(llewellyn_pole_conditions(h).ok);
  h.h22.den = {1.0, -1.0, 2.0};  // RHP poles
  PoleCheck c = llewellyn_pole_conditions(h);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.reason.find("H22"), std::string::npos);
  EXPECT_EQ(analyze_hybrid(h).band, Band::kEmpty);
  h = HybridMatrix::from_pff(PffParams{});
  h.h11.num = {1.0, 2.0, -3.0};  // negative residue at s = 0
  EXPECT_FALSE(llewellyn_pole_conditions(h).ok);
}

TEST(Hybrid, ValidateRejectsBadEntries) {
  RationalTF t{{1.0}, {0.0, 0.0}, 0.0};
  EXPECT_NE(t.validate().find("all-zero"), std::string::npos);
  t = {{1.0, 0.0, 0.0, 0.0}, {1.0, 1.0}, 0.0};
  EXPECT_NE(t.validate().find("improper"), std::string::npos);
  t = {{1.0}, {1.0}, -1.0};
  EXPECT_FALSE(t.validate().empty());
}

TEST(Transparency, LimitsAndZWidth) {
  PffParams p;
  p.d = 0;
  HybridMatrix h = HybridMatrix::from_pff(p);
  // Ze -> 0 and Ze -> inf limits of (4.28) agree with the closed forms.
  for (double w : {0.3, 3.0, 30.0}) {
    Environment tiny{1e-12, 1e-12}, huge{1e12, 1e12};
    EXPECT_NEAR(std::abs(transmitted_impedance(h, tiny, w) - zt_min(h, w)), 0.0, 1e-6 * std::abs(zt_min(h, w)));
    EXPECT_NEAR(std::abs(transmitted_impedance(h, huge, w) - zt_max(h, w)), 0.0, 1e-6 * std::abs(zt_max(h, w)));
    // Kt from (4.31) equals Zt / Ze * (Ve/Vh) relation: Fh = Kt Fe with Fe = Ze Ve.
    Environment e;
    cplx H11, H12, H21, H22;
    h.at(w, H11, H12, H21, H22);
    const cplx Ze = e.at(w);
    const cplx Ve_over_Vh = -H21 / (1.0 + H22 * Ze);
    EXPECT_NEAR(std::abs(force_fidelity(h, e, w) * Ze * Ve_over_Vh - transmitted_impedance(h, e, w)), 0.0,
                1e-9 * std::abs(transmitted_impedance(h, e, w)));
  }
  // Z-width converges with the grid.
  auto grid = [](int n) {
    std::vector<double> w(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) w[static_cast<std::size_t>(i)] = 0.1 * std::pow(1e3, i / double(n - 1));
    return w;
  };
  const double z1 = z_width(h, grid(2000)), z2 = z_width(h, grid(8000));
  EXPECT_GT(z1, 0.0);
  EXPECT_NEAR(z1, z2, 1e-4 * z2);
  // Brute force: midpoint rule on a uniform grid.
  double acc = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double w = 0.1 + (100.0 - 0.1) * (i + 0.5) / n;
    acc += std::fabs(std::log10(std::abs(zt_max(h, w))) - std::log10(std::abs(zt_min(h, w))));
  }
  EXPECT_NEAR(z2, acc / n, 1e-4 * z2);
}
