// apply_tuning: a tuning file's design replaces the scenario's controllers, including the sliding
// controllers of the "smc" section, and the world is kept.
#include <gtest/gtest.h>

#include <cmath>

#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"
#include "teletune/sim/experiments.hpp"
#include "teletune/sim/scenario.hpp"

using namespace teletune;
using namespace teletune::sim;

namespace {

tuning_file::Tuning base_tuning() {
  tuning_file::Tuning t;
  t.sample_time = 0.002;
  t.design_delay = 0.1;
  t.kp = 1.0;
  t.kf = 0.3;
  t.master = {1.0, 4.0, 4.0};
  t.L = {1.0, 10.0, 20.0, 1.0};
  t.H = {2.0, 40.0, 200.0, 2.0};
  return t;
}

Json smc_device(const std::string& law) {
  Json d;
  d["law"] = law;
  if (law == "super_twisting") d["gains"] = {{"k1", 7.0}, {"k2", 9.0}};
  else if (law == "suboptimal") d["gains"] = {{"u_max", 40.0}, {"alpha_star", 0.4}};
  else d["gains"] = {{"K", 3.5}, {"phi", 0.02}};
  d["estimate"] = {{"m_hat", 1.3}, {"b_hat", 2.1}};
  d["uncertainty"] = {{"zeta_min", 0.8}, {"zeta_max", 1.2}, {"eta_max", 0.5}, {"veq_max", 10.0},
                      {"rho_rate_max", 2.0}};
  return d;
}

TeleopScenario world() {
  TeleopScenario s;
  s.duration = 2.0;
  s.master.m = 1.0;
  s.master.b = 2.0;
  s.slave.m = 1.0;
  s.slave.b = 2.0;
  s.channel.delay = 0.05;
  s.wall.enabled = true;
  s.wall.position = 0.05;
  s.op.shape = ForceShape::kStep;
  s.op.amplitude = 2.0;
  return s;
}

}  // namespace

TEST(ApplyTuning, WithoutSmcSectionKeepsTheScenarioControllersKind) {
  TeleopScenario s = world();
  s.master.controller.kind = ControllerKind::kImpedance;
  apply_tuning(s, base_tuning(), 'H');
  EXPECT_EQ(s.master.controller.kind, ControllerKind::kImpedance);
  EXPECT_DOUBLE_EQ(s.T, 0.002);
  EXPECT_DOUBLE_EQ(s.slave.controller.target.bbar, 40.0);  // profile H
  EXPECT_DOUBLE_EQ(s.channel.delay, 0.05);              // the world is kept
  EXPECT_TRUE(s.wall.enabled);
}

TEST(ApplyTuning, SmcSectionConfiguresEachDevice) {
  tuning_file::Tuning t = base_tuning();
  t.smc = {{"master", smc_device("super_twisting")}, {"slave", smc_device("saturation")}};
  TeleopScenario s = world();
  s.master.controller.kind = ControllerKind::kImpedance;
  apply_tuning(s, t, 'L');
  EXPECT_EQ(s.master.controller.kind, ControllerKind::kSta);
  EXPECT_DOUBLE_EQ(s.master.controller.law.k1, 7.0);
  EXPECT_DOUBLE_EQ(s.master.controller.law.k2, 9.0);
  EXPECT_DOUBLE_EQ(s.master.controller.estimate.m_hat, 1.3);
  EXPECT_DOUBLE_EQ(s.master.controller.estimate.b_hat, 2.1);
  EXPECT_EQ(s.slave.controller.kind, ControllerKind::kSmc);
  EXPECT_EQ(s.slave.controller.law.switching, control::Switching::kSaturation);
  EXPECT_DOUBLE_EQ(s.slave.controller.law.K, 3.5);
  EXPECT_DOUBLE_EQ(s.slave.controller.law.phi, 0.02);
  EXPECT_DOUBLE_EQ(s.slave.controller.target.bbar, 10.0);  // profile L stays the sliding target
  // and the configured scenario runs. Against the default 6e5 N/m wall this saturated SMC at
  // T = 2 ms buzzes at the 123 Hz wall mode (5.96 N amplitude, the sustained-oscillation rule of
  // VerdictSpec); a 2e4 N/m wall (mode at 22 Hz) is contacted cleanly.
  const ExperimentResult buzz = run_scenario(s);
  EXPECT_EQ(buzz.verdict, Verdict::kUnstable);
  EXPECT_NE(buzz.verdict_reason.find("fe_wall oscillates"), std::string::npos) << buzz.verdict_reason;
  s.wall.stiffness = 2e4;
  const ExperimentResult r = run_scenario(s);
  EXPECT_EQ(r.verdict, Verdict::kStable) << r.verdict_reason;
}

TEST(ApplyTuning, PredictiveAndSuboptimalLaws) {
  tuning_file::Tuning t = base_tuning();
  Json slave = smc_device("sigmoid");
  slave["predictive"] = {{"delay_samples", 3}};
  t.smc = {{"master", smc_device("suboptimal")}, {"slave", slave}};
  TeleopScenario s = world();
  apply_tuning(s, t);
  EXPECT_EQ(s.master.controller.kind, ControllerKind::kSuboptimal);
  EXPECT_DOUBLE_EQ(s.master.controller.law.u_max, 40.0);
  EXPECT_DOUBLE_EQ(s.master.controller.law.alpha_star, 0.4);
  EXPECT_EQ(s.slave.controller.kind, ControllerKind::kPredictiveSmc);
  EXPECT_EQ(s.slave.controller.law.delay_steps, 3);
  EXPECT_EQ(s.slave.controller.law.switching, control::Switching::kSigmoid);
}

TEST(ApplyTuning, BadSmcSectionNamesTheFileAndPath) {
  tuning_file::Tuning t = base_tuning();
  Json bad = smc_device("saturation");
  bad["law"] = "bang_bang";
  t.smc = {{"slave", bad}};
  TeleopScenario s = world();
  try {
    apply_tuning(s, t, 'L', "my_tuning.json");
    FAIL() << "accepted an unknown law";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("my_tuning.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("/smc/slave/law"), std::string::npos) << e.what();
  }
}

// The oscillation rule counts reversals with a hysteresis of half the amplitude threshold: a slow
// curved motion with a fast small ripple (force chattering in contact) is not an oscillation, a
// sustained swing larger than the threshold is.
namespace {
Trace verdict_trace(double ripple, double swing) {
  Trace tr;
  tr.add("t");
  tr.add("xm");
  tr.add("vm");
  const double T = 0.004;
  for (int i = 0; i <= 2500; ++i) {  // 10 s
    const double t = i * T;
    const double x = 0.3 * std::sin(0.2 * t) + ripple * std::sin(2 * M_PI * 15 * t) + swing * std::sin(2 * M_PI * 2 * t);
    const double v = 0.06 * std::cos(0.2 * t) + ripple * 2 * M_PI * 15 * std::cos(2 * M_PI * 15 * t) +
                     swing * 2 * M_PI * 2 * std::cos(2 * M_PI * 2 * t);
    tr["t"].push_back(t);
    tr["xm"].push_back(x);
    tr["vm"].push_back(v);
  }
  return tr;
}
Verdict verdict_of(const Trace& tr, std::string& reason) {
  Verdict v = Verdict::kStable;
  double when = 0;
  apply_verdict(VerdictSpec{}, tr, false, 10.0, v, reason, when);
  return v;
}
}  // namespace

TEST(Verdict, RippleOnASlowMotionIsNotAnOscillation) {
  std::string why;
  // 0.3 mm ripple at 15 Hz (many velocity reversals) on a 0.3 m slow sine: stable
  EXPECT_EQ(verdict_of(verdict_trace(3e-4, 0.0), why), Verdict::kStable) << why;
  // a 5 mm swing at 2 Hz: unstable, reported with its reversals
  EXPECT_EQ(verdict_of(verdict_trace(3e-4, 5e-3), why), Verdict::kUnstable);
  EXPECT_NE(why.find("reversals of swings"), std::string::npos) << why;
  // a swing just below the hysteresis (0.4 mm amplitude, 0.8 mm peak-to-peak < 1 mm): stable
  EXPECT_EQ(verdict_of(verdict_trace(0.0, 4e-4), why), Verdict::kStable) << why;
}

// Profile switches retarget a running sliding controller with set_target (bumpless): the two-state
// scheme with an SMC slave switches and stays stable on the 4.5.2 scenario.
TEST(ApplyTuning, TwoStateWithSlidingSlaveRetargetsOnline) {
  TeleopScenario s = load_scenario(std::string(TELETUNE_SOURCE_DIR) + "/data/scenarios/two_state.json");
  s.slave.controller.kind = ControllerKind::kSmc;
  s.slave.controller.estimate = {1.2, 2.6};
  s.slave.controller.law.switching = control::Switching::kSigmoid;
  s.slave.controller.law.K = 2.0;
  s.slave.controller.law.phi = 0.01;
  s.duration = 20.0;
  const ExperimentResult r = run_scenario(s);
  ASSERT_EQ(r.runs.size(), 1u);
  EXPECT_EQ(r.verdict, Verdict::kStable) << r.verdict_reason;
  EXPECT_GE(r.runs[0].metrics.at("profile_switches").get<int>(), 2);
}

// With a tuning file, simulate_teleop runs the runtime factory's controllers (what a robot loading
// the file runs). Three checks: (1) the factory's DeviceSmc gives bit for bit the run of the
// scenario's own description of the same controllers (the two mappings agree); (2) the file's
// Levant velocity differentiator is in the loop (the run changes, stays stable, and says so);
// (3) a description edited after apply_tuning is refused instead of silently not running.
namespace {
TeleopScenario runtime_world(const tuning_file::Tuning& t, char profile = 'L') {
  TeleopScenario s = world();
  s.wall.stiffness = 2000.0;
  s.wall.damping = 20.0;
  apply_tuning(s, t, profile, "rt.json");
  return s;
}
void expect_same_trace(const Trace& a, const Trace& b) {
  ASSERT_EQ(a.columns.size(), b.columns.size());
  for (std::size_t c = 0; c < a.columns.size(); ++c) {
    ASSERT_EQ(a.columns[c].size(), b.columns[c].size());
    for (std::size_t i = 0; i < a.columns[c].size(); ++i)
      ASSERT_EQ(a.columns[c][i], b.columns[c][i]) << "column " << a.names[c] << " sample " << i;
  }
}
}  // namespace

TEST(ApplyTuningRuntime, FactoryControllersEqualTheScenarioDescription) {
  for (const char* laws : {"sta/sigmoid", "suboptimal/predictive"}) {
    tuning_file::Tuning t = base_tuning();
    if (std::string(laws) == "sta/sigmoid") {
      t.smc = {{"master", smc_device("super_twisting")}, {"slave", smc_device("sigmoid")}};
    } else {
      Json slave = smc_device("sigmoid");
      slave["predictive"] = {{"delay_samples", 3}};
      t.smc = {{"master", smc_device("suboptimal")}, {"slave", slave}};
    }
    for (AdaptationMode mode : {AdaptationMode::kFixed, AdaptationMode::kTwoState}) {
      TeleopScenario s = runtime_world(t);
      s.adaptation.mode = mode;
      ASSERT_TRUE(s.runtime);
      const TeleopResult a = simulate_teleop(s);
      ASSERT_EQ(a.runtime_notes.size(), 2u) << laws;
      EXPECT_NE(a.runtime_notes[0].find("DeviceSmc"), std::string::npos) << a.runtime_notes[0];
      EXPECT_NE(a.runtime_notes[1].find("ImpedanceScheduler"), std::string::npos) << a.runtime_notes[1];
      TeleopScenario d = s;
      d.runtime.reset();  // the simulator's own adapters from the description
      const TeleopResult b = simulate_teleop(d);
      EXPECT_TRUE(b.runtime_notes.empty());
      expect_same_trace(a.trace, b.trace);
    }
  }
}

TEST(ApplyTuningRuntime, LevantVelocityOfTheFileRunsInTheLoop) {
  tuning_file::Tuning t = base_tuning();
  Json slave = smc_device("sigmoid");
  slave["differentiator"] = {{"order", 2}, {"lipschitz", 50.0}};
  t.smc = {{"master", smc_device("super_twisting")}, {"slave", slave}};
  TeleopScenario s = runtime_world(t);
  const TeleopResult a = simulate_teleop(s);
  ASSERT_EQ(a.runtime_notes.size(), 2u);
  EXPECT_EQ(a.runtime_notes[0].find("Levant"), std::string::npos) << a.runtime_notes[0];
  EXPECT_NE(a.runtime_notes[1].find("Levant velocity"), std::string::npos) << a.runtime_notes[1];
  TeleopScenario d = s;
  d.runtime.reset();  // measured velocities
  const TeleopResult b = simulate_teleop(d);
  EXPECT_EQ(a.verdict, Verdict::kStable) << a.verdict_reason;
  // the slave's force differs (estimated vs measured velocity), the master's first samples do not
  const auto& fa = a.trace["fs"];
  const auto& fb = b.trace["fs"];
  double diff = 0.0;
  for (std::size_t i = 0; i < fa.size(); ++i) diff = std::max(diff, std::fabs(fa[i] - fb[i]));
  EXPECT_GT(diff, 1e-6);
  // the master (no differentiator) sees nothing of it before the slave's force comes back
  const auto& ma = a.trace["fm"];
  const auto& mb = b.trace["fm"];
  const auto n_same = static_cast<std::size_t>(std::floor(s.channel.delay / s.T));
  for (std::size_t i = 0; i < n_same; ++i) ASSERT_EQ(ma[i], mb[i]) << "sample " << i;
}

TEST(ApplyTuningRuntime, EditedDescriptionIsRefused) {
  tuning_file::Tuning t = base_tuning();
  t.smc = {{"slave", smc_device("sigmoid")}};
  struct Edit {
    const char* field;
    void (*apply)(TeleopScenario&);
  };
  const Edit edits[] = {
      {"adaptation.energy_threshold", [](TeleopScenario& s) { s.adaptation.two_state.E_bar *= 2; }},
      {"adaptation.dwell", [](TeleopScenario& s) { s.adaptation.two_state.dwell += 0.1; }},
      {"adaptation.require_contact", [](TeleopScenario& s) { s.adaptation.two_state.require_contact = false; }},
      {"slave.controller.target", [](TeleopScenario& s) { s.slave.controller.target.kbar += 1; }},
      {"channel.kf", [](TeleopScenario& s) { s.channel.kf = 0.5; }},
      {"sample_time", [](TeleopScenario& s) { s.T = 0.001; }},
  };
  for (const Edit& e : edits) {
    TeleopScenario s = runtime_world(t);
    EXPECT_NO_THROW(validate(s));
    e.apply(s);
    try {
      validate(s);
      FAIL() << "accepted an edited " << e.field;
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(e.field), std::string::npos) << ex.what();
      EXPECT_NE(std::string(ex.what()).find("rt.json"), std::string::npos) << ex.what();
    }
  }
  // profile H: the slave's target is H's
  TeleopScenario h = runtime_world(t, 'H');
  EXPECT_NO_THROW(validate(h));
  EXPECT_DOUBLE_EQ(h.slave.controller.target.kbar, t.H.ks);
}
