// First-order sliding mode control of the 1-DOF master/slave: surface (3.29)/(3.37), equivalent
// control (3.33)/(3.39), switching (3.40) and the gain bound (3.48), on plants simulated here.
#include <gtest/gtest.h>

#include "plants_1dof.hpp"

#include <cmath>
#include <random>
#include <string>

#include "teletune/control/impedance.hpp"
#include "teletune/control/smc.hpp"

namespace tc = teletune::control;

namespace {
using teletune::test::Ideal;
using teletune::test::Plant;


// Table 3.1 master: real b = 2, m = 1; estimated 2.6, 1.2; desired mbar 1, bbar 4, kbar 4.
tc::MasterSmcConfig table31(double K) {
  tc::MasterSmcConfig c;
  c.device.estimate = {1.2, 2.6};
  c.device.target = {1.0, 4.0, 4.0};
  c.device.kf = 1.0;
  c.surface.dt = 0.004;
  c.surface.integral_sliding = true;
  c.law.K = K;
  c.law.kind = tc::Switching::kSign;
  return c;
}

// Runs the Table 3.1 master with a constant plant disturbance d [N] and an operator force step
// fh0 at t = 0.5 s for 6 s; returns max |Sigma|.
double run_master(double K, double d, double fh0) {
  tc::MasterSmc ctl(table31(K));
  Plant p{1.0, 2.0};
  double worst = 0;
  for (int k = 0; k < 1500; ++k) {
    const double t = k * 0.004, fh = t >= 0.5 ? fh0 : 0.0;
    ctl.step({p.x, p.v, fh, 0.0});
    worst = std::max(worst, std::fabs(ctl.surface().Sigma()));
    p.advance(ctl.force() + fh + d, 0.004);
  }
  return worst;
}
}  // namespace

TEST(Smc, ConfigValidation) {
  EXPECT_NO_THROW(tc::MasterSmc{tc::MasterSmcConfig{}});
  auto c = table31(1.0);
  c.law.K = -1;
  try {
    tc::MasterSmc m(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("law.K"), std::string::npos);
  }
  c = table31(1.0);
  c.law.kind = tc::Switching::kSigmoid;
  c.law.phi = 0;
  EXPECT_THROW(tc::MasterSmc{c}, std::invalid_argument);
  c = table31(1.0);
  c.surface.dt = 0;
  EXPECT_THROW(tc::MasterSmc{c}, std::invalid_argument);
  tc::SlaveSmcConfig s;
  s.device.target.mbar = 0;
  EXPECT_THROW(tc::SlaveSmc{s}, std::invalid_argument);
}

// With K = 0 the controller is v = v_eq: the master's (3.33) reproduces the impedance law (3.7)
// and the slave's (3.39) with (3.12) reproduces (3.13), exactly, for random signals.
TEST(Smc, EquivalentControlReproducesImpedanceLaws) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3, 3), pos(0.5, 3);
  for (int i = 0; i < 100; ++i) {
    tc::MasterSmcConfig mc;
    mc.device.estimate = {pos(rng), pos(rng)};
    mc.device.target = {pos(rng), pos(rng), pos(rng)};
    mc.device.kf = pos(rng);
    mc.law.K = 0.0;
    tc::MasterSmc smc(mc);
    tc::MasterImpedanceController imp(mc.device);
    const tc::MasterSignals ms{u(rng), u(rng), u(rng), u(rng)};
    smc.step(ms);
    imp.step(ms);
    EXPECT_NEAR(smc.force(), imp.force(), 1e-12 * (1 + std::fabs(imp.force())));

    tc::SlaveSmcConfig sc;
    sc.device.estimate = {pos(rng), pos(rng)};
    sc.device.target = {pos(rng), pos(rng), pos(rng)};
    sc.device.master_target = {pos(rng), pos(rng), pos(rng)};
    sc.device.kp = pos(rng);
    sc.device.kf = pos(rng);
    sc.law.K = 0.0;
    tc::SlaveSmc ssmc(sc);
    tc::SlaveImpedanceController simp(sc.device);
    const tc::SlaveSignals ss{u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
    ssmc.step(ss);
    simp.step(ss);
    EXPECT_NEAR(ssmc.force(), simp.force(), 1e-12 * (1 + std::fabs(simp.force())));
  }
}

// sigma' = x'' - v_eq: on the nominal plant (estimates = real) with K = 0, sigma stays at its
// initial value while an operator force step drives the device (|Sigma| only from the ZOH).
TEST(Smc, SigmaIsInvariantUnderNominalEquivalentControl) {
  auto c = table31(0.0);
  c.device.estimate = {1.0, 2.0};
  tc::MasterSmc ctl(c);
  Plant p{1.0, 2.0, 0.3, -0.2};
  double worst = 0, xmax = 0;
  for (int k = 0; k < 2000; ++k) {
    const double fh = k > 100 ? 5.0 : 0.0;
    ctl.step({p.x, p.v, fh, 0.0});
    worst = std::max(worst, std::fabs(ctl.surface().Sigma()));
    xmax = std::max(xmax, std::fabs(p.x));
    p.advance(ctl.force() + fh, 0.004);
  }
  EXPECT_GT(xmax, 1.0);
  EXPECT_LT(worst, 0.02);  // vs sigma excursion ~5 if the surface and v_eq disagreed
  std::printf("nominal plant, K = 0: max |Sigma| = %.2e\n", worst);
}

TEST(Smc, GainBoundFormula) {
  // (3.48): [mu + eta + max(zmax-1, 1-zmin) v] / zmin
  EXPECT_NEAR(tc::smc_gain_bound(0.5, 2.0, 0.8, 1.5, 4.0), (0.5 + 2.0 + 0.5 * 4.0) / 0.8, 1e-14);
  EXPECT_NEAR(tc::smc_gain_bound(0.0, 1.0, 0.5, 0.9, 2.0), (1.0 + 0.5 * 2.0) / 0.5, 1e-14);
  EXPECT_NEAR(tc::smc_gain_bound(0.0, 1.0, 1.0, 1.0, 7.0), 1.0, 1e-14);
  EXPECT_TRUE(std::isnan(tc::smc_gain_bound(0.0, 1.0, 0.0, 1.0, 1.0)));
  EXPECT_TRUE(std::isnan(tc::smc_gain_bound(0.0, 1.0, 1.2, 1.0, 1.0)));
  EXPECT_TRUE(std::isnan(tc::smc_gain_bound(-1.0, 1.0, 1.0, 1.0, 1.0)));
}

// Constant disturbance d at rest: eta = d/m, v_eq ~ 0, zeta = 1.2 known, so (3.48) gives
// K* = d / (m zeta) and it is tight: K = 1.05 K* keeps |Sigma| in the chattering band,
// K = 0.9 K* loses sliding (Sigma drifts at (eta - zeta K) per second).
TEST(Smc, GainBoundIsTightForConstantDisturbance) {
  const double d = 3.0, m = 1.0, zeta = 1.2;
  const double Kb = tc::smc_gain_bound(0.0, d / m, zeta, zeta, 0.0);
  EXPECT_NEAR(Kb, 2.5, 1e-12);
  const double band = 0.05;  // chattering band: zeta K dt ~ 0.012
  EXPECT_LT(run_master(1.05 * Kb, d, 0.0), band);
  EXPECT_GT(run_master(0.9 * Kb, d, 0.0), 5 * band);
  // bisection on the gain ratio where sliding is lost
  double lo = 0.5, hi = 1.5;
  for (int i = 0; i < 12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (run_master(mid * Kb, d, 0.0) < band ? hi : lo) = mid;
  }
  std::printf("constant disturbance: sliding lost below K = %.3f x (3.48) bound %.3f\n", hi, Kb);
  EXPECT_GT(hi, 0.9);
  EXPECT_LT(hi, 1.05);
}

// Worst case with an operator step (f_h = 5 N) and d = 3 N: bounds from the ideal (3.6)
// response (|x'| <= 5/(2e) = 0.92 m/s, |v_eq| <= 5 m/s), eta = ((b_hat - b) x' + d)/m.
// The (3.48) gain keeps sliding; the actual threshold lies below it (the bound is sufficient,
// not necessary: its worst cases do not occur together); half the threshold loses sliding.
TEST(Smc, GainBoundKeepsSlidingUnderOperatorStep) {
  const double d = 3.0, xd_max = 5.0 / (2.0 * std::exp(1.0)), veq_max = 5.0;
  const double eta_max = (0.6 * xd_max + d) / 1.0;
  const double Kb = tc::smc_gain_bound(0.0, eta_max, 1.2, 1.2, veq_max);
  const double band = 0.05;
  EXPECT_LT(run_master(Kb, d, 5.0), band);
  double lo = 0.1, hi = 1.5;
  for (int i = 0; i < 12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (run_master(mid * Kb, d, 5.0) < band ? hi : lo) = mid;
  }
  std::printf("operator step + d: (3.48) bound %.3f, sliding lost below %.3f x bound\n", Kb, hi);
  EXPECT_LT(hi, 1.0);
  EXPECT_GT(run_master(0.5 * hi * Kb, d, 5.0), 2 * band);
}

// In sliding, the uncertain master follows the desired impedance (3.6) despite the Table 3.1
// errors, and the smooth switchings (3.49)/(3.50) trade a small error for far less chattering.
TEST(Smc, SlidingRestoresDesiredImpedance) {
  double err[3], chat[3];
  const tc::Switching kinds[3] = {tc::Switching::kSign, tc::Switching::kSaturation,
                                  tc::Switching::kSigmoid};
  for (int i = 0; i < 3; ++i) {
    auto c = table31(10.0);
    c.law.kind = kinds[i];
    c.law.phi = 0.05;
    tc::MasterSmc ctl(c);
    Plant p{1.0, 2.0};
    Ideal ideal{1.0, 4.0, 4.0};
    double e = 0, sq = 0, mean = 0;
    int n = 0;
    double prevf = 0;
    for (int k = 0; k < 5000; ++k) {
      const double t = k * 0.004, fh = t >= 10.0 ? 5.0 : 0.0;
      ctl.step({p.x, p.v, fh, 0.0});
      if (t > 12.0) {  // after the transient: chattering = rms of force increments
        sq += std::pow(ctl.force() - prevf, 2);
        mean += 1;
      }
      prevf = ctl.force();
      p.advance(ctl.force() + fh, 0.004);
      ideal.advance(fh, 0.004);
      e = std::max(e, std::fabs(p.x - ideal.x));
      ++n;
    }
    err[i] = e;
    chat[i] = std::sqrt(sq / mean);
  }
  std::printf("max |x - x_ideal|: sign %.2e sat %.2e sigm %.2e; force-increment rms: %.2e %.2e %.2e\n",
              err[0], err[1], err[2], chat[0], chat[1], chat[2]);
  for (int i = 0; i < 3; ++i) EXPECT_LT(err[i], 0.01);  // of a 1.25 m step (impedance: 0.12 m)
  EXPECT_LT(chat[1], 0.1 * chat[0]);
  EXPECT_LT(chat[2], 0.1 * chat[0]);
}

TEST(Smc, NonFiniteInputZeroForceStateUntouched) {
  tc::MasterSmc m(table31(5.0));
  m.step({0.1, 0.0, 1.0, 0.0});
  m.step({0.11, 0.1, 1.0, 0.0});
  const double s = m.surface().sigma(), io = m.surface().integral();
  EXPECT_EQ(m.step({0.12, NAN, 1.0, 0.0}), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(m.force(), 0.0);
  EXPECT_EQ(m.surface().sigma(), s);
  EXPECT_EQ(m.surface().integral(), io);
  tc::SlaveSmc sl({});
  EXPECT_EQ(sl.step({0, 0, 0, 0, 0, -INFINITY, 0}), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(sl.force(), 0.0);
}
