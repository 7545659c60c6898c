// Passivity observers of section 4.4: total (4.32), non-conservative (4.33)-(4.37), trend with
// threshold (4.4.1) and the two-sided delayed form (4.39)-(4.41).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "teletune/control/passivity_observer.hpp"

using namespace teletune::control;

TEST(PassivityObserver, ConfigValidation) {
  PassivityObserverConfig c;
  EXPECT_NO_THROW(PassivityObserver{c});
  c.T = 0.0;
  EXPECT_THROW(PassivityObserver{c}, std::invalid_argument);
  EnergyTrendConfig t;
  t.tau = -1.0;
  EXPECT_THROW(EnergyTrend{t}, std::invalid_argument);
  NonConservativeObserverConfig n;
  n.kbar_m = -1.0;
  EXPECT_THROW(NonConservativePassivityObserver{n}, std::invalid_argument);
}

TEST(PassivityObserver, PassiveMassDamperNonnegative) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(0.5, 3.0);
  for (int trial = 0; trial < 20; ++trial) {
    const double m = U(rng), b = U(rng), w1 = U(rng), w2 = 4 * U(rng), a1 = U(rng), a2 = U(rng);
    PassivityObserverConfig c;
    c.T = 0.001;
    c.trapezoidal = trial % 2 == 0;
    PassivityObserver po(c);
    double v = 0.0, Emax = 0.0, Emin = 0.0, diss = 0.0;
    for (int k = 0; k < 10000; ++k) {
      const double t = k * c.T;
      const double f = a1 * std::sin(w1 * t) + a2 * std::sin(w2 * t);  // force on the plant
      ASSERT_EQ(po.step(f, v, 0.0, 0.0), StepStatus::kOk);
      Emax = std::max(Emax, po.energy());
      Emin = std::min(Emin, po.energy());
      diss += c.T * b * v * v;
      v += c.T * (f - b * v) / m;  // m vdot + b v = f
    }
    EXPECT_GE(Emin, -1e-3 * Emax) << trial;
    EXPECT_FALSE(po.violated());
    // energy balance: E = 1/2 m v^2 + int b v^2 (to the integration error)
    EXPECT_NEAR(po.energy(), 0.5 * m * v * v + diss, 2e-2 * Emax) << trial;
  }
}

TEST(PassivityObserver, NegativeDampingDetected) {
  // a mass pushed by an operator pulse, coupled through the observed port to an active element
  // f = -b v (b > 0: negative damping); the port power f v = -b v^2 drains the observed energy
  PassivityObserverConfig c;
  c.T = 0.001;
  c.trend.threshold = 0.01;
  PassivityObserver po(c);
  const double m = 1.0, b = 0.5;
  double v = 0.0;
  int detected_at = -1;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * c.T;
    const double f_op = t < 0.2 ? 1.0 : 0.0;
    const double f = -b * v;  // force of the element, power f v into it
    po.step(f, v, 0.0, 0.0);
    if (po.violated() && po.trend_active() && detected_at < 0) detected_at = k;
    v += c.T * (f_op - f) / m;
  }
  EXPECT_GE(detected_at, 0);
  EXPECT_LT(po.energy(), -0.01);
  EXPECT_LT(po.trend(), -c.trend.threshold);
}

TEST(PassivityObserver, NonConservativeIgnoresMassSpringOscillation) {
  // master rendering mbar xdd + bbar xd + kbar x = f_h (3.6) in free motion (f_e^d = 0), the
  // operator moving it back and forth: the stored energy returns to the operator periodically.
  const double mb = 1.0, bb = 0.2, kb = 50.0, T = 0.001;
  PassivityObserverConfig pc;
  pc.T = T;
  pc.trapezoidal = true;
  pc.trend.threshold = 0.05;
  pc.trend.tau = 2.0;
  PassivityObserver total(pc);
  NonConservativeObserverConfig nc;
  nc.T = T;
  nc.mbar_m = mb;
  nc.kbar_m = kb;
  nc.trend = pc.trend;
  NonConservativePassivityObserver ncpo(nc);
  double x = 0.0, xd = 0.0, diss = 0.0;
  bool total_flag = false, nc_flag = false, nc_violated = false;
  double worst_437 = 0.0;
  auto force = [](double t) { return 10.0 * std::sin(3.0 * t); };
  auto acc = [&](double t, double xx, double vv) { return (force(t) - bb * vv - kb * xx) / mb; };
  for (int k = 0; k < 20000; ++k) {
    const double t = k * T;
    const double f_h = force(t);
    total.step(f_h, xd, 0.0, 0.0);
    NonConservativeSample s;
    s.f_h = f_h;
    s.xd_m = xd;
    s.x_m = x;
    ncpo.step(s);
    total_flag = total_flag || total.trend_active();
    nc_flag = nc_flag || ncpo.trend_active();
    nc_violated = nc_violated || ncpo.violated();
    // (4.37) in free motion with ideal master: E_nc = int bbar xd^2
    worst_437 = std::max(worst_437, std::fabs(ncpo.energy_nc() - diss));
    // RK4 of the continuous-time device, so that the check measures the observer, not the plant
    const double prev = xd;
    const double k1x = xd, k1v = acc(t, x, xd);
    const double k2x = xd + 0.5 * T * k1v, k2v = acc(t + 0.5 * T, x + 0.5 * T * k1x, xd + 0.5 * T * k1v);
    const double k3x = xd + 0.5 * T * k2v, k3v = acc(t + 0.5 * T, x + 0.5 * T * k2x, xd + 0.5 * T * k2v);
    const double k4x = xd + T * k3v, k4v = acc(t + T, x + T * k3x, xd + T * k3v);
    x += T / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    xd += T / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    diss += T * bb * 0.5 * (prev * prev + xd * xd);
  }
  EXPECT_TRUE(total_flag);   // the trend of the total energy mistakes the reservoir for activity
  EXPECT_FALSE(nc_flag);
  EXPECT_FALSE(nc_violated);
  EXPECT_LT(worst_437, 1e-4);  // trapezoidal rule: O(T^2)
  std::printf("[po] |E_nc - int bbar xd^2| <= %.2e J\n", worst_437);
}

TEST(PassivityObserver, TrendRecoversWhenEnergyStopsFalling) {
  EnergyTrendConfig c;
  c.T = 0.01;
  c.tau = 0.5;
  c.threshold = 0.1;
  EnergyTrend tr(c);
  tr.step(5.0);
  tr.step(4.0);  // drop of 1 J below the peak (the reference already decays by one sample)
  EXPECT_NEAR(tr.trend(), -std::exp(-c.T / c.tau), 1e-12);
  EXPECT_TRUE(tr.active());
  for (int k = 0; k < 50; ++k) tr.step(4.0);  // 0.5 s = one tau more
  EXPECT_NEAR(tr.trend(), -std::exp(-51 * c.T / c.tau), 1e-12);
  for (int k = 0; k < 200; ++k) tr.step(4.0);
  EXPECT_FALSE(tr.active());
  tr.step(6.0);  // rises are followed at once
  EXPECT_EQ(tr.trend(), 0.0);
}

TEST(PassivityObserver, TwoSidedDelayed) {
  // a 2-port that transmits the master's incoming power to the slave port after d samples,
  // scaled by eta: passive for eta <= 1, active for eta > 1
  const double T = 0.004;
  const int d = 50;
  for (double eta : {0.8, 1.0, 1.3}) {
    TwoSidedPassivityObserver master({T}), slave({T});
    std::vector<double> Ein_m(d + 1, 0.0), Ein_s(d + 1, 0.0);  // ring buffers of the channel
    std::vector<double> Pm_hist(d + 1, 0.0);
    bool violated = false;
    double Wmin = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const double t = k * T;
      const double v_m = std::sin(2.0 * t), f_h = 3.0 * v_m * (v_m > 0 ? 1.0 : 0.2);
      const double Pm = f_h * v_m;
      Pm_hist[k % (d + 1)] = Pm;
      const double Pm_delayed = k >= d ? Pm_hist[(k - d) % (d + 1)] : 0.0;
      // slave port: outgoing power eta * Pm_delayed; as f v with v_s = 1 m/s
      const double v_s = 1.0, f_slave = -eta * Pm_delayed;
      const double Em_in_del = k >= d ? Ein_m[(k - d) % (d + 1)] : 0.0;
      const double Es_in_del = k >= d ? Ein_s[(k - d) % (d + 1)] : 0.0;
      master.step(f_h, v_m, Es_in_del);
      slave.step(f_slave, v_s, Em_in_del);
      Ein_m[k % (d + 1)] = master.incoming();
      Ein_s[k % (d + 1)] = slave.incoming();
      violated = violated || master.violated() || slave.violated();
      Wmin = std::min(Wmin, slave.observed());
      EXPECT_GE(master.incoming(), 0.0);
      EXPECT_GE(slave.outgoing(), 0.0);
      EXPECT_NEAR(master.port_energy(), master.incoming() - master.outgoing(), 1e-12);
    }
    if (eta <= 1.0) {
      EXPECT_FALSE(slave.violated()) << eta;
      EXPECT_GE(Wmin, -1e-9) << eta;
    } else {
      EXPECT_TRUE(violated) << eta;
    }
  }
}

TEST(PassivityObserver, NonFiniteInputKeepsState) {
  PassivityObserver po;
  po.step(1.0, 1.0, 0.0, 0.0);
  const double E = po.energy();
  EXPECT_EQ(po.step(std::nan(""), 1.0, 0.0, 0.0), StepStatus::kNonFiniteInput);
  EXPECT_EQ(po.energy(), E);
  NonConservativePassivityObserver nc;
  NonConservativeSample s;
  s.x_m = INFINITY;
  EXPECT_EQ(nc.step(s), StepStatus::kNonFiniteInput);
  EXPECT_EQ(nc.energy_nc(), 0.0);
  TwoSidedPassivityObserver ts;
  EXPECT_EQ(ts.step(1.0, std::nan(""), 0.0), StepStatus::kNonFiniteInput);
  EXPECT_EQ(ts.incoming(), 0.0);
}
