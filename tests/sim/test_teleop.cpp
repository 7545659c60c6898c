// The 1-DOF teleoperation loop: channel delay, verdict rule, metrics, scenario files.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "teletune/core/error.hpp"
#include "teletune/sim/experiments.hpp"
#include "teletune/sim/scenario.hpp"
#include "teletune/sim/teleop.hpp"

namespace ts = teletune::sim;

namespace {
ts::TeleopScenario free_motion(double delay) {
  ts::TeleopScenario s;
  s.duration = 5.0;
  s.channel.delay = delay;
  s.channel.kf = 0.3;
  s.master.m = s.slave.m = 1.0;
  s.master.b = s.slave.b = 2.0;
  for (ts::DeviceSpec* d : {&s.master, &s.slave}) {
    d->controller.kind = ts::ControllerKind::kImpedance;
    d->controller.estimate = {1.0, 2.0};
  }
  s.slave.controller.target = {1.0, 20.0, 100.0};
  s.op.shape = ts::ForceShape::kSine;
  s.op.amplitude = 2.0;
  s.op.frequency = 2.0;
  return s;
}
}  // namespace

TEST(SimTeleop, DefaultsValid) {
  EXPECT_NO_THROW(ts::validate(ts::TeleopScenario{}));
}

// (2.9): the master position the slave receives is x_m(t - d), sample for sample.
TEST(SimTeleop, ChannelDelaysBySamples) {
  const ts::TeleopResult r = ts::simulate_teleop(free_motion(0.1));
  const auto& xm = r.trace["xm"];
  const auto& xd = r.trace["xm_d"];
  for (std::size_t k = 25; k < xm.size(); ++k) ASSERT_EQ(xd[k], xm[k - 25]) << k;
  for (std::size_t k = 0; k < 25; ++k) ASSERT_EQ(xd[k], 0.0);
}

// Time-varying delay: the received sample is the last one sent at or before t - d(t).
TEST(SimTeleop, TimeVaryingDelay) {
  ts::TeleopScenario s = free_motion(0.1);
  s.channel.delay_amplitude = 0.05;
  s.channel.delay_frequency = 0.5;
  const ts::TeleopResult r = ts::simulate_teleop(s);
  const auto& t = r.trace["t"];
  const auto& xm = r.trace["xm"];
  const auto& xd = r.trace["xm_d"];
  for (std::size_t k = 100; k < xm.size(); ++k) {
    const double d = 0.1 + 0.05 * std::sin(2 * M_PI * 0.5 * t[k]);
    const long j = static_cast<long>(std::floor((t[k] - d) / 0.004 + 1e-9));
    ASSERT_EQ(xd[k], xm[static_cast<std::size_t>(j)]) << k;
  }
}

// Free motion with exact models: the slave tracks the delayed master closely.
TEST(SimTeleop, FreeMotionTracking) {
  const ts::TeleopResult r = ts::simulate_teleop(free_motion(0.0));
  EXPECT_EQ(r.verdict, ts::Verdict::kStable) << r.verdict_reason;
  EXPECT_LT(r.metrics.tracking_rms, 0.01);
  EXPECT_EQ(r.metrics.bounces, 0);
  // energy balance: what the operator put in equals what the network holds (no wall)
  EXPECT_NEAR(r.metrics.energy_environment, 0.0, 1e-12);
  EXPECT_NEAR(r.metrics.energy_network, r.metrics.energy_operator, 1e-12);
}

// Verdict rule: a bounded loop is stable, a divergent one unstable with the time it left.
TEST(SimTeleop, VerdictDetectsDivergenceAndOscillation) {
  ts::TeleopScenario s = free_motion(0.0);
  s.master.controller.target = {1.0, -3.0, 4.0};  // negative damping: rejected (targets must be >= 0)
  EXPECT_THROW(ts::simulate_teleop(s), std::invalid_argument);
  // undamped master with a large amplitude: keeps oscillating
  ts::TeleopScenario o;
  o.slave_enabled = false;
  o.duration = 10.0;
  o.master.b = 0.0;
  o.master.x0 = 0.1;
  o.master.controller.kind = ts::ControllerKind::kImpedance;
  o.master.controller.estimate = {1.0, 0.0};
  o.master.controller.target = {1.0, 0.0, 100.0};
  o.channel.kf = 0.0;
  ts::TeleopResult r = ts::simulate_teleop(o);
  EXPECT_EQ(r.verdict, ts::Verdict::kUnstable);
  EXPECT_NE(r.verdict_reason.find("oscillating"), std::string::npos) << r.verdict_reason;
  // the same with damping decays: stable
  o.master.controller.target.bbar = 40.0;
  r = ts::simulate_teleop(o);
  EXPECT_EQ(r.verdict, ts::Verdict::kStable) << r.verdict_reason;
  // and a large delayed force loop diverges past the bounds
  ts::TeleopScenario d = o;
  d.master.controller.target = {1.0, 0.0, 0.0};
  d.op.shape = ts::ForceShape::kConstant;
  d.op.amplitude = 100.0;
  r = ts::simulate_teleop(d);
  EXPECT_EQ(r.verdict, ts::Verdict::kUnstable);
  EXPECT_LT(r.verdict_time, 10.0);
}

TEST(SimTeleop, ScenarioJsonRoundTripAndErrors) {
  ts::TeleopScenario s = free_motion(0.2);
  s.wall.enabled = true;
  s.adaptation.mode = ts::AdaptationMode::kTwoState;
  const teletune::Json j = ts::scenario_to_json(s);
  const ts::TeleopScenario back = ts::scenario_from_json(j, "mem.json");
  EXPECT_EQ(ts::scenario_to_json(back).dump(), j.dump());
  teletune::Json bad = j;
  bad["channel"]["dealy"] = 0.1;
  try {
    ts::scenario_from_json(bad, "bad.json");
    FAIL();
  } catch (const teletune::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dealy"), std::string::npos) << e.what();
    EXPECT_EQ(e.code(), teletune::ExitCode::kBadInput);
  }
  bad = j;
  bad["master"]["controller"]["kind"] = "pid";
  EXPECT_THROW(ts::scenario_from_json(bad, "bad.json"), teletune::InputError);
  bad = j;
  bad["duration"] = -1;
  EXPECT_THROW(ts::scenario_from_json(bad, "bad.json"), teletune::InputError);
}

// Every example in data/scenarios loads and runs.
TEST(SimTeleop, ExampleScenariosRun) {
  for (const char* f : {"free_motion.json", "delay_contact.json", "master_step_sta.json", "two_state.json"}) {
    const std::string path = std::string(TELETUNE_SOURCE_DIR) + "/data/scenarios/" + f;
    ts::TeleopScenario s = ts::load_scenario(path);
    s.duration = std::min(s.duration, 5.0);
    const ts::ExperimentResult r = ts::run_scenario(s);
    EXPECT_EQ(r.runs.size(), 1u) << f;
  }
}

// Operator as an impedance (2.12): the hand spring and damper act on the master; with an exact
// impedance loop mbar x'' + bbar x' + kbar x = f_h and f_h = F - b_h x' - k_h x, the master
// settles at F / (kbar + k_h), and the measured f_h at F k_bar / (kbar + k_h).
TEST(SimTeleop, OperatorImpedance) {
  ts::TeleopScenario s;
  s.slave_enabled = false;
  s.duration = 15.0;
  s.master.m = 1.0;
  s.master.b = 2.0;
  s.master.controller.kind = ts::ControllerKind::kImpedance;
  s.master.controller.estimate = {1.0, 2.0};
  s.master.controller.target = {1.0, 4.0, 4.0};
  s.channel.kf = 0.0;
  s.op.shape = ts::ForceShape::kConstant;
  s.op.amplitude = 5.0;
  s.op.bh = 8.0;
  s.op.kh = 16.0;
  const ts::TeleopResult r = ts::simulate_teleop(s);
  EXPECT_NEAR(r.trace["xm"].back(), 5.0 / 20.0, 1e-4);
  EXPECT_NEAR(r.trace["fh"].back(), 5.0 * 4.0 / 20.0, 1e-3);
}

// Actuator input delay: with a 3-sample delay the force reaching the plant is the command of
// three samples before (first-order filter off); the plant acceleration column shows it.
TEST(SimTeleop, ActuatorDelayShiftsTheCommand) {
  ts::TeleopScenario s;
  s.slave_enabled = false;
  s.duration = 1.0;
  s.master.b = 0.0;
  s.master.controller.kind = ts::ControllerKind::kImpedance;
  s.master.controller.estimate = {1.0, 0.0};
  s.master.controller.target = {1.0, 4.0, 4.0};
  s.channel.kf = 0.0;
  s.op.shape = ts::ForceShape::kSine;
  s.op.amplitude = 1.0;
  s.op.frequency = 3.0;
  s.master.actuator.delay = 0.012;
  const ts::TeleopResult r = ts::simulate_teleop(s);
  const auto& fm = r.trace["fm"];
  const auto& fh = r.trace["fh"];
  const auto& am = r.trace["am"];
  for (std::size_t k = 3; k < fm.size(); ++k) ASSERT_NEAR(am[k], fm[k - 3] + fh[k], 1e-9) << k;
}
