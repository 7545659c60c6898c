// What the pipeline validates: the sustained-oscillation verdict (up to Nyquist), drift versus
// divergence, the identified actuator transfer function and friction in the plant, and the
// README example's contact (no sample-rate limit cycle, smooth contact force).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"
#include "teletune/sim/experiments.hpp"
#include "teletune/sim/scenario.hpp"
#include "teletune/sim/teleop.hpp"

using namespace teletune;
using namespace teletune::sim;

namespace {

std::vector<double> times(double T, double duration) {
  std::vector<double> t;
  for (long i = 0; i * T <= duration + 1e-12; ++i) t.push_back(static_cast<double>(i) * T);
  return t;
}

// A master alone, impedance-controlled with an exact estimate and mbar = m_hat, bbar = b_hat, so
// its command is f_m = b_hat v - f_h + (f_h - bbar v - kbar x) = -kbar x: zero for kbar = 0 and
// the plant sees the operator force alone.
TeleopScenario master_alone(double F, double duration) {
  TeleopScenario s;
  s.slave_enabled = false;
  s.duration = duration;
  s.T = 0.001;
  s.master.m = 1.0;
  s.master.b = 2.0;
  s.master.controller.kind = ControllerKind::kImpedance;
  s.master.controller.estimate = {1.0, 2.0};
  s.master.controller.target = {1.0, 2.0, 0.0};
  s.channel.kf = 0.0;
  s.op.shape = ForceShape::kConstant;
  s.op.amplitude = F;
  return s;
}

}  // namespace

// The README pipeline's failure of issue 13: the contact force alternating 12.855 / 11.696 N from
// one 4 ms sample to the next is a sustained 125 Hz (Nyquist) oscillation of amplitude 0.58 N.
TEST(Oscillation, PeriodTwoTraceIsFoundAtNyquist) {
  const double T = 0.004;
  const auto t = times(T, 10.0);
  std::vector<double> f(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) f[i] = i % 2 ? 11.696 : 12.855;
  Oscillation o;
  ASSERT_TRUE(detect_oscillation(t, f, 0.1, 1.0, o));
  EXPECT_NEAR(o.frequency, 1.0 / (2.0 * T), 1e-9);
  EXPECT_NEAR(o.amplitude, 0.5 * (12.855 - 11.696), 1e-9);
  EXPECT_DOUBLE_EQ(o.start, 0.0);
  // the std of the sample-to-sample change of a period-2 sequence is twice its amplitude
  // (TeleopMetrics::contact_force_step_std), far above the 0.1 N target
  EXPECT_GT(2.0 * o.amplitude, 0.1);
  // below the threshold: not an oscillation
  EXPECT_FALSE(detect_oscillation(t, f, 1.2, 1.0, o));
}

// The same period-2 sequence decaying (an impact ring), and a slow ramp with a small ripple, are
// not sustained oscillations; a 30 Hz sine above the threshold on a ramp is, at its frequency.
TEST(Oscillation, DecayingRingAndRippleAreNotSustained) {
  const double T = 0.004;
  const auto t = times(T, 10.0);
  std::vector<double> ring(t.size()), ripple(t.size()), sine(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double sgn = i % 2 ? -1.0 : 1.0;
    ring[i] = 12.0 + sgn * 0.58 * std::exp(-t[i] / 0.05);      // decays in a few tens of ms
    ripple[i] = 2.0 * t[i] + 0.04 * std::sin(2 * std::numbers::pi * 40 * t[i]);  // 0.08 N pp < 0.1 N
    sine[i] = 5.0 + 0.3 * t[i] + 0.2 * std::sin(2 * std::numbers::pi * 30 * t[i]);
  }
  Oscillation o;
  EXPECT_FALSE(detect_oscillation(t, ring, 0.1, 1.0, o));
  EXPECT_FALSE(detect_oscillation(t, ripple, 0.1, 1.0, o));
  ASSERT_TRUE(detect_oscillation(t, sine, 0.1, 1.0, o));
  EXPECT_NEAR(o.frequency, 30.0, 30.0 * 0.1);  // sampled at 250 Hz: half periods of 4-5 samples
  EXPECT_NEAR(o.amplitude, 0.2, 0.02);
  // a ring that lasts 1.5 s (bounces dying out after an impact) is not sustained over 2 windows
  std::vector<double> bursts(t.size(), 0.0);
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= 1.0 && t[i] < 2.5) bursts[i] = 5.0 + 2.0 * std::sin(2 * std::numbers::pi * 20 * t[i]);
  EXPECT_FALSE(detect_oscillation(t, bursts, 0.1, 1.0, o));
}

// apply_verdict reports the sustained oscillation of the contact force (a column the position rule
// cannot see: micrometres) with its frequency and amplitude.
TEST(Oscillation, VerdictNamesFrequencyAndAmplitude) {
  Trace tr;
  for (const char* c : {"t", "xm", "vm", "xs", "vs", "fe", "fe_wall"}) tr.add(c);
  const auto t = times(0.004, 10.0);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double f = i % 2 ? 11.696 : 12.855;
    tr["t"].push_back(t[i]);
    tr["xm"].push_back(0.3);
    tr["vm"].push_back(0.0);
    tr["xs"].push_back(0.1 + f / 6e5);
    tr["vs"].push_back(0.0);
    tr["fe"].push_back(f);
    tr["fe_wall"].push_back(f);
  }
  Verdict v = Verdict::kStable;
  std::string why;
  double when = 0;
  Oscillation o;
  apply_verdict(VerdictSpec{}, tr, true, 10.0, v, why, when, &o);
  EXPECT_EQ(v, Verdict::kUnstable);
  EXPECT_EQ(o.signal, "fe_wall");
  EXPECT_NE(why.find("125 Hz"), std::string::npos) << why;
  EXPECT_NE(why.find("amplitude 0.58"), std::string::npos) << why;
}

// km = 0 under a steady force: the master drifts at F / bbar (a slow drift, not instability); the
// same run with a drift speed limit below that speed is a divergence.
TEST(Verdict, DriftIsNotDivergence) {
  TeleopScenario s = master_alone(0.5, 50.0);
  const double v_inf = 0.5 / s.master.b;  // 0.25 m/s: 10 m after ~40 s
  TeleopResult r = simulate_teleop(s);
  EXPECT_EQ(r.verdict, Verdict::kDrifted) << r.verdict_reason;
  EXPECT_NE(r.verdict_reason.find("drifted"), std::string::npos);
  EXPECT_NEAR(r.verdict_time, 10.0 / v_inf + s.master.m / s.master.b, 0.1);  // x = v (t - m/b) for t >> m/b
  s.verdict.drift_velocity = 0.1;
  r = simulate_teleop(s);
  EXPECT_EQ(r.verdict, Verdict::kUnstable);
  EXPECT_NE(r.verdict_reason.find("diverged"), std::string::npos) << r.verdict_reason;
}

// The identified second-order actuator F2 = (-24.42 s + 24860)/(s^2 + 304.3 s + 24860) of (6.11)
// behind a 4 ms dead time: the applied force's step response against its closed form by residues,
// y(t) = N(0)/D(0) + sum_i N(p_i) / (p_i D'(p_i)) e^{p_i t}.
TEST(Actuator, SecondOrderStepResponseMatchesClosedForm) {
  TeleopScenario s = master_alone(0.0, 0.2);
  s.master.m = 1e9;  // the master does not move: its impedance command is constant
  s.master.controller.estimate = {2.0, 2.0};  // f_m = F (m_hat / mbar - 1) = F
  s.op.amplitude = 1.0;
  s.master.actuator.numerator = {-24.42, 24860.0};
  s.master.actuator.denominator = {1.0, 304.3, 24860.0};
  s.master.actuator.delay = 0.004;
  const TeleopResult r = simulate_teleop(s);
  ASSERT_EQ(r.verdict, Verdict::kStable) << r.verdict_reason;
  const auto& t = r.trace["t"];
  const auto& um = r.trace["um"];
  const auto& fm = r.trace["fm"];
  // step response of N/D: y = N(0)/D(0) + sum_i N(p_i) / (p_i D'(p_i)) e^{p_i t}
  const std::complex<double> disc = std::sqrt(std::complex<double>(304.3 * 304.3 - 4 * 24860.0));
  const std::complex<double> p[2] = {(-304.3 + disc) / 2.0, (-304.3 - disc) / 2.0};
  auto step = [&](double tt) {
    if (tt < 0) return 0.0;
    std::complex<double> y = 24860.0 / 24860.0;
    for (const auto& pi : p) y += (-24.42 * pi + 24860.0) / (pi * (2.0 * pi + 304.3)) * std::exp(pi * tt);
    return y.real();
  };
  double worst = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    ASSERT_NEAR(fm[i], 1.0, 1e-6);
    worst = std::max(worst, std::fabs(um[i] - step(t[i] - 0.004)));
  }
  EXPECT_LT(worst, 1e-6);  // RK4 at h = 0.1 ms on poles of |p| = 158 rad/s: ~(|p| h)^4 / 120
  // an unstable or improper filter is refused
  s.master.actuator.denominator = {1.0, -304.3, 24860.0};
  EXPECT_THROW(validate(s), std::invalid_argument);
  s.master.actuator.denominator = {1.0, 304.3, 24860.0};
  s.master.actuator.numerator = {1.0, -24.42, 24860.0};
  EXPECT_THROW(validate(s), std::invalid_argument);
}

// A third-order actuator (what identify actuator's AIC selection may write): F3 = K p wn^2 (1 + s/z)
// / ((s + p)(s^2 + 2 zeta wn s + wn^2)) with p = 60, wn = 150, zeta = 0.5, z = 400, behind a 4 ms
// dead time: the applied force's step response against the residue closed form
// y(t) = N(0)/D(0) + sum_i N(p_i) / (p_i D'(p_i)) e^{p_i t} over its three poles.
TEST(Actuator, ThirdOrderStepResponseMatchesClosedForm) {
  TeleopScenario s = master_alone(0.0, 0.5);  // e^{-60 t} has decayed to 1e-13 at the end
  s.master.m = 1e9;
  s.master.controller.estimate = {2.0, 2.0};  // f_m = F
  s.op.amplitude = 1.0;
  const double K = 0.9, pr = 60.0, wn = 150.0, zeta = 0.5, z = 400.0;
  const double k0 = K * pr * wn * wn;
  // D = (s + p)(s^2 + 2 zeta wn s + wn^2), N = k0 (s / z + 1)
  const std::vector<double> D = {1.0, pr + 2 * zeta * wn, wn * wn + 2 * zeta * wn * pr, pr * wn * wn};
  const std::vector<double> N = {k0 / z, k0};
  s.master.actuator.numerator = N;
  s.master.actuator.denominator = D;
  s.master.actuator.delay = 0.004;
  const TeleopResult r = simulate_teleop(s);
  ASSERT_EQ(r.verdict, Verdict::kStable) << r.verdict_reason;
  const auto& t = r.trace["t"];
  const auto& um = r.trace["um"];
  const std::complex<double> wd = wn * std::sqrt(std::complex<double>(zeta * zeta - 1.0));
  const std::complex<double> p[3] = {-pr, -zeta * wn + wd, -zeta * wn - wd};
  auto Nf = [&](std::complex<double> x) { return N[0] * x + N[1]; };
  auto dD = [&](std::complex<double> x) { return 3.0 * x * x + 2.0 * D[1] * x + D[2]; };
  auto step = [&](double tt) {
    if (tt < 0) return 0.0;
    std::complex<double> y = N[1] / D[3];
    for (const auto& pi : p) y += Nf(pi) / (pi * dD(pi)) * std::exp(pi * tt);
    return y.real();
  };
  double worst = 0;
  for (std::size_t i = 0; i < t.size(); ++i) worst = std::max(worst, std::fabs(um[i] - step(t[i] - 0.004)));
  EXPECT_NEAR(um.back(), K, 1e-6);  // the DC gain
  EXPECT_LT(worst, 1e-6);           // RK4 at h = 0.1 ms on |p| <= 150 rad/s
  // Routh-Hurwitz: positive coefficients with a2 a1 <= a0 is unstable and refused
  s.master.actuator.denominator = {1.0, 1.0, 1.0, 2.0};
  s.master.actuator.numerator = {2.0};
  EXPECT_THROW(validate(s), std::invalid_argument);
  // degree 4 is refused
  s.master.actuator.denominator = {1.0, 4.0, 6.0, 4.0, 1.0};
  EXPECT_THROW(validate(s), std::invalid_argument);
}

// The legacy first-order lag gain/(1 + s/w_c) and the same filter as N/D = gain w_c/(s + w_c)
// give the same applied force.
TEST(Actuator, FirstOrderTransferFunctionEqualsTheLag) {
  TeleopScenario a = master_alone(0.0, 0.5);
  a.master.m = 1e9;
  a.master.controller.estimate = {2.0, 2.0};
  a.op.shape = ForceShape::kSine;
  a.op.amplitude = 1.0;
  a.op.frequency = 30.0;
  TeleopScenario b = a;
  a.master.actuator.bandwidth = 72.9;
  a.master.actuator.gain = 1.028;
  b.master.actuator.numerator = {74.9412};  // 1.028 x 72.9
  b.master.actuator.denominator = {1.0, 72.9};
  const auto ra = simulate_teleop(a), rb = simulate_teleop(b);
  for (std::size_t i = 0; i < ra.trace["um"].size(); ++i) ASSERT_NEAR(ra.trace["um"][i], rb.trace["um"][i], 1e-9);
}

// Friction in the plant: a rotary joint model through radius r gives f = tau(x/r, x'/r)/r, and
// under a constant force the device reaches the terminal speed of b v + kappa v / r^2 + tau_c / r = F.
TEST(Friction, RotaryModelThroughARadiusSetsTheTerminalSpeed) {
  FrictionSpec f;
  f.enabled = true;
  f.kind = FrictionKind::kRotary;
  f.radius = 0.1;
  f.model.positive = {0.02, 0.14, 0.17, 4.0, 0.0};
  f.model.negative = {0.025, -0.10, -0.19, 4.1, 0.0};
  f.model.qd_threshold = 0.005;
  EXPECT_DOUBLE_EQ(friction_force(f, 0.03, 0.2), control::friction_torque(f.model, 0.3, 2.0) / 0.1);
  FrictionSpec lin = f;
  lin.kind = FrictionKind::kLinear;
  EXPECT_DOUBLE_EQ(friction_force(lin, 0.03, 0.2), control::friction_torque(f.model, 0.03, 0.2));

  TeleopScenario s = master_alone(3.0, 10.0);  // about 0.4 m/s: 4 m in 10 s, inside the bounds
  s.master.friction = f;
  const TeleopResult r = simulate_teleop(s);
  ASSERT_EQ(r.verdict, Verdict::kStable) << r.verdict_reason;
  // steady state: F = b v + tau_c/r + (tau_s - tau_c)/r exp(-alpha v / r) + kappa v / r^2; solve by bisection
  auto residual = [&](double v) {
    return 3.0 - s.master.b * v - control::friction_torque(f.model, 0.0, v / 0.1) / 0.1;
  };
  double lo = 0.0, hi = 10.0;
  for (int i = 0; i < 200; ++i) (residual(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  EXPECT_NEAR(r.trace["vm"].back(), 0.5 * (lo + hi), 1e-6);
  EXPECT_NEAR(r.trace["ff_m"].back(), 3.0 - s.master.b * r.trace["vm"].back(), 1e-5);

  // the smoothing slope (B.7) is stiff: 10 substeps at 4 ms are refused, min_substeps() is enough
  s.T = 0.004;
  s.substeps = 2;
  EXPECT_THROW(validate(s), std::invalid_argument);
  s.substeps = min_substeps(s);
  EXPECT_NO_THROW(validate(s));
  s.substeps -= 1;
  EXPECT_THROW(validate(s), std::invalid_argument);
  // a rotary model needs its radius
  s.substeps = 1000;
  s.master.friction.radius = 0.0;
  EXPECT_THROW(validate(s), std::invalid_argument);
}

// A tuning file's identified actuator and friction go into the plant of the mapped device, the
// dead time in seconds; the scenario file round-trips them; inconsistent files are refused.
TEST(IdentifiedPlant, AppliedToTheMappedDeviceAndRoundTrips) {
  tuning_file::Tuning t;
  t.sample_time = 0.001;
  tuning_file::ActuatorJoint a;
  a.joint = 1;
  a.delay_samples = 4;
  a.model = "second_order";
  a.numerator = {-24.42, 24860.0};
  a.denominator = {1.0, 304.3, 24860.0};
  t.actuator.push_back(a);
  tuning_file::FrictionJoint fj;
  fj.model.positive = {0.02, 0.14, 0.17, 4.0, 0.018};
  fj.model.negative = {0.025, -0.10, -0.19, 4.1, 0.015};
  t.friction.push_back(fj);
  TeleopScenario s;
  IdentifiedPlantMap map;
  map.actuator = PlantDevice::kSlave;
  map.friction = PlantDevice::kSlave;
  map.friction_kind = FrictionKind::kRotary;
  map.friction_radius = 0.1;
  const auto lines = apply_identified_plant(s, t, map);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(s.slave.actuator.denominator, a.denominator);
  EXPECT_DOUBLE_EQ(s.slave.actuator.delay, 0.004);
  EXPECT_TRUE(s.slave.friction.enabled);
  EXPECT_DOUBLE_EQ(s.slave.friction.radius, 0.1);
  EXPECT_FALSE(s.master.actuator.has_transfer_function());
  EXPECT_FALSE(s.master.friction.enabled);
  EXPECT_NE(lines[0].find("0.004 s"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("r = 0.1 m"), std::string::npos) << lines[1];
  EXPECT_NE(lines[1].find("Coulomb +1.4/-1 N"), std::string::npos) << lines[1];  // tau_c / r

  s.substeps = std::max(s.substeps, min_substeps(s));
  const TeleopScenario back = scenario_from_json(scenario_to_json(s), "round-trip");
  EXPECT_EQ(back.slave.actuator.numerator, a.numerator);
  EXPECT_DOUBLE_EQ(back.slave.friction.model.negative.tau_s, -0.19);
  EXPECT_EQ(back.slave.friction.kind, FrictionKind::kRotary);

  // refusals: no radius for a rotary model, a radius for a linear one, FIR, missing sections
  Json doc = scenario_to_json(s);
  doc["slave"]["friction"].erase("radius");
  EXPECT_THROW(scenario_from_json(doc, "f.json"), InputError);
  doc["slave"]["friction"]["kind"] = "linear";
  doc["slave"]["friction"]["radius"] = 0.1;
  EXPECT_THROW(scenario_from_json(doc, "f.json"), InputError);
  IdentifiedPlantMap bad = map;
  bad.friction_radius = 0.0;
  EXPECT_THROW(apply_identified_plant(s, t, bad), std::invalid_argument);
  tuning_file::Tuning fir = t;
  fir.actuator[0].model = "fir";
  fir.actuator[0].denominator.clear();
  EXPECT_THROW(apply_identified_plant(s, fir, map), std::invalid_argument);
  tuning_file::Tuning none;
  EXPECT_THROW(apply_identified_plant(s, none, map), std::invalid_argument);
}

// The README example's contact. Before: the 4 ms loop with the slave design the pipeline produced
// then (sigmoid SMC, K = 5.15 m/s^2, phi = 0.01 m/s, profile L = 1 kg, 8.47 N s/m, 53.1 N/m) is a
// period-2 limit cycle at the wall (the 123 Hz mode of the 6e5 N/m wall on the 1 kg slave sits at
// the 125 Hz Nyquist frequency), and the verdict now says so. After: the shipped scenario (1 kHz
// loop, phi = 0.05) is stable, and over the contact the std of the sample-to-sample change of the
// contact force is at most 0.1 N.
TEST(ExampleContact, NoSampleRateLimitCycle) {
  TeleopScenario s = load_scenario(std::string(TELETUNE_SOURCE_DIR) + "/data/scenarios/delay_contact.json");
  s.duration = 15.0;
  const TeleopResult ok = simulate_teleop(s);
  EXPECT_EQ(ok.verdict, Verdict::kStable) << ok.verdict_reason;
  EXPECT_FALSE(ok.metrics.oscillating);
  EXPECT_LT(ok.metrics.first_impact, 5.0);
  EXPECT_GT(ok.metrics.settled_contact_force, 1.0);  // it is in contact
  EXPECT_LE(ok.metrics.contact_force_step_std, 0.1);

  TeleopScenario old = s;
  old.T = 0.004;
  old.slave.controller.law.K = 5.15;
  old.slave.controller.law.phi = 0.01;
  old.slave.controller.target = {1.0, 8.46863, 53.1308};
  const TeleopResult bad = simulate_teleop(old);
  EXPECT_EQ(bad.verdict, Verdict::kUnstable);
  ASSERT_TRUE(bad.metrics.oscillating) << bad.verdict_reason;
  EXPECT_EQ(bad.metrics.oscillation.signal, "fe_wall");
  EXPECT_NEAR(bad.metrics.oscillation.frequency, 125.0, 1e-6);  // Nyquist of the 4 ms loop
  EXPECT_GT(bad.metrics.oscillation.amplitude, 0.05);
  EXPECT_GT(bad.metrics.contact_force_step_std, 0.1);
}
