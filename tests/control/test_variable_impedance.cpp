// Variable impedance of section 4.5: two-state machine (Fig. 4.21) and the continuous law.
#include <gtest/gtest.h>

#include <cmath>

#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/variable_impedance.hpp"

using namespace teletune::control;

TEST(VariableImpedance, DefaultsValid) {
  EXPECT_NO_THROW(TwoStateImpedance{});
  EXPECT_NO_THROW(ContinuousImpedanceAdaptation{});
  TwoStateImpedanceConfig c;
  c.E_bar = 0.0;
  EXPECT_THROW(TwoStateImpedance{c}, std::invalid_argument);
  c = TwoStateImpedanceConfig{};
  c.L.ms = 0.0;
  EXPECT_THROW(TwoStateImpedance{c}, std::invalid_argument);
  ContinuousAdaptationConfig a;
  a.tau_to_H = 0.0;
  EXPECT_THROW(ContinuousImpedanceAdaptation{a}, std::invalid_argument);
}

TEST(VariableImpedance, TwoStateSwitchesOnObservedTrendAndBack) {
  // the observed network: a device of mass m moved by the operator, whose internal damping is
  // 0.5 N s/m in free motion, -1 (active) in contact with profile H and +5 in contact with L.
  // Its non-conservative energy (4.33) is int b v^2: the trend drops only while it is active.
  TwoStateImpedanceConfig c;
  c.T = 0.001;
  c.E_bar = 0.05;
  c.dwell = 0.1;
  TwoStateImpedance sm(c);
  NonConservativeObserverConfig oc;
  oc.T = c.T;
  oc.mbar_m = 1.0;
  oc.trend.tau = 0.3;
  NonConservativePassivityObserver po(oc);
  double v = 0.0, t_L = -1.0, t_H = -1.0;
  for (int k = 0; k < 8000; ++k) {
    const double t = k * c.T;
    const bool contact = t >= 1.0 && t < 4.0;
    const double f_op = 2.0 * std::sin(2.0 * t);
    const double b = !contact ? 0.5 : (sm.state() == ImpedanceState::kH ? -1.0 : 5.0);
    NonConservativeSample s;
    s.f_h = f_op;
    s.xd_m = v;
    po.step(s);
    sm.step(po.trend(), contact);
    if (sm.state() == ImpedanceState::kL && t_L < 0) t_L = t;
    if (t_L > 0 && sm.state() == ImpedanceState::kH && t_H < 0) t_H = t;
    v += c.T * (f_op - b * v) / oc.mbar_m;
  }
  ASSERT_GT(t_L, 1.0);   // only after the contact started ...
  EXPECT_LT(t_L, 2.0);   // ... and soon after
  ASSERT_GE(t_H, 4.0);   // restored when the contact is lost
  EXPECT_LT(t_H, 4.5);
  EXPECT_EQ(sm.switches(), 2);
  EXPECT_EQ(sm.profile().ks, c.H.ks);
}

TEST(VariableImpedance, TwoStateDoesNotChatter) {
  TwoStateImpedanceConfig c;
  c.T = 0.001;
  c.dwell = 0.2;
  c.require_contact = false;
  c.restore_requires_no_contact = false;
  TwoStateImpedance sm(c);
  // trend oscillating across -Ebar every sample for 2 s
  for (int k = 0; k < 2000; ++k) sm.step(k % 2 ? -2.0 * c.E_bar : 0.0, true);
  EXPECT_LE(sm.switches(), static_cast<int>(2.0 / c.dwell) + 1);
  EXPECT_GE(sm.switches(), 2);
  // hysteresis: a trend between -Ebar and -recover_fraction Ebar keeps L
  TwoStateImpedance h(c);
  h.step(-2.0 * c.E_bar, true);
  ASSERT_EQ(h.state(), ImpedanceState::kL);
  for (int k = 0; k < 1000; ++k) h.step(-0.75 * c.E_bar, true);
  EXPECT_EQ(h.state(), ImpedanceState::kL);
  EXPECT_EQ(h.step(std::nan(""), true), StepStatus::kNonFiniteInput);
  EXPECT_EQ(h.state(), ImpedanceState::kL);
}

TEST(VariableImpedance, ContinuousLaw) {
  ContinuousAdaptationConfig c;
  c.T = 0.001;
  ContinuousImpedanceAdaptation ad(c);
  EXPECT_EQ(ad.profile().bs, c.H.bs);
  // active energy far above E_dead + E_span: rho -> 1 with tau_to_L
  const int n = static_cast<int>(std::round(c.tau_to_L / c.T));
  for (int k = 0; k < n; ++k) EXPECT_EQ(ad.step(1.0), StepStatus::kSaturated);
  EXPECT_NEAR(ad.rho(), 1.0 - std::exp(-1.0), 1e-9);
  for (int k = 0; k < 20 * n; ++k) ad.step(1.0);
  EXPECT_NEAR(ad.profile().ks, c.L.ks, 1e-3 * c.H.ks);
  // back to H with the slow tau_to_H
  const int m = static_cast<int>(std::round(c.tau_to_H / c.T));
  const double rho0 = ad.rho();
  for (int k = 0; k < m; ++k) ad.step(0.0);
  EXPECT_NEAR(ad.rho(), rho0 * std::exp(-1.0), 1e-6);
  // proportional region: steady rho = (a - E_dead) / E_span
  ContinuousImpedanceAdaptation p(c);
  const double a = c.E_dead + 0.4 * c.E_span;
  for (int k = 0; k < 100000; ++k) p.step(a);
  EXPECT_NEAR(p.rho(), 0.4, 1e-9);
  EXPECT_NEAR(p.profile().bs, 0.6 * c.H.bs + 0.4 * c.L.bs, 1e-6);
  EXPECT_EQ(p.step(INFINITY), StepStatus::kNonFiniteInput);
  EXPECT_NEAR(p.rho(), 0.4, 1e-9);
}
