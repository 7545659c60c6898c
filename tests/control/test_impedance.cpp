// Inverse dynamics + impedance control, master (3.7) and slave (3.13), on 1-DOF plants simulated
// here with the real parameters (the controllers only see estimates).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "teletune/control/impedance.hpp"
#include "plants_1dof.hpp"

namespace tc = teletune::control;

namespace {
// The shared 1-DOF plants (RK4, independent of lib/control), with 20 substeps per sample here.
struct Plant : teletune::test::Plant {
  void advance(double u, double dt) { teletune::test::Plant::advance(u, dt, 20); }
};
struct Ideal : teletune::test::Ideal {
  void advance(double f, double dt) { teletune::test::Ideal::advance(f, dt, 20); }
};
double fh_profile(double t) { return t < 1.0 ? 0.0 : (t < 6.0 ? 5.0 : -2.0); }
}  // namespace

TEST(Impedance, ConfigValidation) {
  tc::MasterImpedanceConfig c;
  EXPECT_NO_THROW(tc::MasterImpedanceController{c});
  c.estimate.m_hat = 0;
  try {
    tc::MasterImpedanceController m(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("m_hat"), std::string::npos);
  }
  tc::SlaveImpedanceConfig s;
  s.master_target.mbar = -1;
  EXPECT_THROW(tc::SlaveImpedanceController{s}, std::invalid_argument);
}

// With exact estimates, the master under (3.7) follows the desired impedance (3.6); with the
// Table 3.1 estimates (b=2, m=1 real; 2.6, 1.2 estimated) it follows (3.15) instead:
// (m/m_hat) mbar x'' + [bbar + mbar/m_hat (b - b_hat)] x' + kbar x = f_h.
TEST(Impedance, MasterFollowsDesiredOrPredictedClosedLoop) {
  const double dt = 0.001, m = 1.0, b = 2.0;
  const tc::ImpedanceTarget tgt{1.0, 4.0, 4.0};
  for (int exact = 1; exact >= 0; --exact) {
    tc::MasterImpedanceConfig c;
    c.estimate = exact ? tc::PlantEstimate{m, b} : tc::PlantEstimate{1.2, 2.6};
    c.target = tgt;
    tc::MasterImpedanceController ctl(c);
    Plant p{m, b};
    const double mh = c.estimate.m_hat, bh = c.estimate.b_hat;
    Ideal desired{tgt.mbar, tgt.bbar, tgt.kbar};
    Ideal predicted{m / mh * tgt.mbar, tgt.bbar + tgt.mbar / mh * (b - bh), tgt.kbar};
    double err_pred = 0, err_des = 0, span = 0;
    for (int k = 0; k < 10000; ++k) {
      const double t = k * dt, fh = fh_profile(t);
      ASSERT_EQ(ctl.step({p.x, p.v, fh, 0.0}), tc::StepStatus::kOk);
      p.advance(ctl.force() + fh, dt);
      desired.advance(fh, dt);
      predicted.advance(fh, dt);
      err_pred = std::max(err_pred, std::fabs(p.x - predicted.x));
      err_des = std::max(err_des, std::fabs(p.x - desired.x));
      span = std::max(span, std::fabs(desired.x));
    }
    // ZOH of the force at 1 ms: deviation well below 1 % of the 1.25 m excursion.
    EXPECT_LT(err_pred, 0.005 * span) << "exact=" << exact;
    if (exact) {
      EXPECT_LT(err_des, 0.005 * span);
    } else {
      EXPECT_GT(err_des, 0.02 * span);  // the uncertainty visibly degrades the impedance
    }
    std::printf("master exact=%d: max |x - (3.15)| %.2e m, max |x - (3.6)| %.2e m (span %.2f)\n",
                exact, err_pred, err_des, span);
  }
}

// The collected second line of (3.13) equals the first line (random cases).
TEST(Impedance, SlaveLawMatchesExpandedFormOf313) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2), pos(0.3, 3);
  for (int i = 0; i < 200; ++i) {
    tc::SlaveImpedanceConfig c;
    c.estimate = {pos(rng), pos(rng)};
    c.target = {pos(rng), pos(rng), pos(rng)};
    c.master_target = {pos(rng), pos(rng), pos(rng)};
    c.kp = pos(rng);
    c.kf = pos(rng);
    tc::SlaveImpedanceController ctl(c);
    const tc::SlaveSignals s{u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
    ASSERT_EQ(ctl.step(s), tc::StepStatus::kOk);
    const double mh = c.estimate.m_hat, bh = c.estimate.b_hat, ms = c.target.mbar,
                 bs = c.target.bbar, ks = c.target.kbar, mm = c.master_target.mbar,
                 bm = c.master_target.bbar, km = c.master_target.kbar, kp = c.kp, kf = c.kf;
    const double expanded = (bh - mh / ms * bs) * s.xsd - mh / ms * ks * s.xs +
                            (1 - mh / ms) * s.fe + kp * mh * (bs / ms - bm / mm) * s.xmd_d +
                            kp * mh * (ks / ms - km / mm) * s.xm_d + mh / mm * kp * s.fh_d -
                            mh / mm * kf * kp * s.fe_dd;
    EXPECT_NEAR(ctl.force(), expanded, 1e-12 * (1 + std::fabs(expanded)));
  }
}

// Master and slave in closed loop (no delay) with exact estimates, slave touching a spring
// environment f_e = k_e x_s: the slave tracking error e = x_s - k_p x_m obeys (3.10)
// mbar_s e'' + bbar_s e' + kbar_s e = -f_e.
TEST(Impedance, SlaveErrorFollowsDesiredImpedance) {
  const double dt = 0.001, ke = 50.0;
  tc::MasterImpedanceConfig mc;
  mc.estimate = {1.0, 2.0};
  mc.target = {1.0, 4.0, 4.0};
  mc.kf = 0.5;
  tc::SlaveImpedanceConfig sc;
  sc.estimate = {2.0, 3.0};
  sc.target = {1.0, 20.0, 100.0};
  sc.master_target = mc.target;
  sc.kp = 2.0;
  sc.kf = mc.kf;
  tc::MasterImpedanceController master(mc);
  tc::SlaveImpedanceController slave(sc);
  Plant pm{1.0, 2.0}, ps{2.0, 3.0};
  Ideal err_model{sc.target.mbar, sc.target.bbar, sc.target.kbar};
  double worst = 0, span = 0;
  for (int k = 0; k < 8000; ++k) {
    const double t = k * dt, fh = fh_profile(t), fe = ke * ps.x;
    master.step({pm.x, pm.v, fh, fe});
    slave.step({ps.x, ps.v, pm.x, pm.v, fh, fe, fe});
    pm.advance(master.force() + fh, dt);
    ps.advance(slave.force() - fe, dt);
    err_model.advance(-fe, dt);
    const double e = ps.x - sc.kp * pm.x;
    worst = std::max(worst, std::fabs(e - err_model.x));
    span = std::max(span, std::fabs(e));
  }
  EXPECT_GT(span, 0.01);  // the contact really loads the error dynamics
  EXPECT_LT(worst, 0.02 * span);
  std::printf("slave: max |e - (3.10)| %.2e m (max |e| %.3f m)\n", worst, span);
}

TEST(Impedance, NonFiniteInputGivesZeroForce) {
  tc::MasterImpedanceController m({});
  m.step({0.1, 0.2, 1.0, 0.0});
  EXPECT_NE(m.force(), 0.0);
  EXPECT_EQ(m.step({NAN, 0.2, 1.0, 0.0}), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(m.force(), 0.0);
  tc::SlaveImpedanceController s({});
  EXPECT_EQ(s.step({0, 0, 0, 0, INFINITY, 0, 0}), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(s.force(), 0.0);
}
