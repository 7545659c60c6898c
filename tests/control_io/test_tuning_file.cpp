// Tuning file: round trip and one test per rejection, each naming the JSON path.
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>

#include "teletune/control_io/factory.hpp"
#include "teletune/control_io/stability_check.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/control_io/tuning_file.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"
#include "teletune/network/pff.hpp"

using namespace teletune;
using namespace teletune::tuning_file;

namespace {
Tuning sample() {
  Tuning t;
  t.sample_time = 0.002;
  t.design_delay = 0.25;
  t.kp = 1.5;
  t.kf = 0.4;
  t.master = {2.0, 3.0, 0.5};
  t.L = {1.0, 9.0, 20.0, 1.0};  // ks below (4.19)'s bound sqrt(bm bs / (kp kf)) / (d + T) = 26.6 N/m
  t.H = {10.0, 90.0, 1000.0, 10.0};
  t.switching = {0.07, 0.4, 0.3};
  t.adaptation = {0.02, 0.2, 0.03, 2.0};
  ActuatorJoint a;
  a.joint = 2;
  a.delay_samples = 1;  // identified at T_log = T
  a.log_delay_samples = 1;
  a.log_sample_time = 0.002;
  a.model = "second_order";
  a.numerator = {-24.42, 2.486e4};
  a.denominator = {1, 304.3, 2.486e4};
  t.actuator.push_back(a);
  FrictionJoint f;
  f.joint = 3;
  f.model.positive = {0.1, 0.2, 0.3, 50, 0.01};
  f.model.negative = {0.12, -0.21, -0.31, 40, 0.02};
  f.model.qd_threshold = 0.004;
  f.simplified.positive = {0.1, 0.2, 0.2, 0, 0};
  f.simplified.negative = {0.12, -0.21, -0.21, 0, 0};
  f.qd_threshold_simple = 0.001;
  t.friction.push_back(f);
  t.smc = Json{{"note", "gains"}};
  return t;
}

std::string write_temp(const Json& doc, const std::string& name) {
  auto p = (std::filesystem::temp_directory_path() / ("teletune_" + std::to_string(::getpid()) + "_" + name)).string();
  write_file_atomically(p, doc.dump(2));
  return p;
}

// (4.19) in closed form: the w^2 coefficient of Lambda, 2 (bm bs / ks^2 - kp kf d^2), vanishes at
// ks = sqrt(bm bs / (kp kf)) / d.
double ks_bound_419(const Tuning& t, const SlaveProfile& p) {
  return std::sqrt(t.master.bm * p.bs / (t.kp * t.kf)) / (t.design_delay + t.sample_time);
}

// Brute force: the sign of Lambda (4.15) just after w = 0, on the curve itself.
bool curve_positive_near_zero(const Tuning& t, const SlaveProfile& s) {
  network::PffParams p{t.master.mm, t.master.bm, t.master.km, s.ms, s.bs, s.ks, t.kp, t.kf,
                       t.design_delay + t.sample_time};
  const double w0 = std::sqrt(s.ks / s.ms);
  for (double w : {1e-3 * w0, 1e-2 * w0})
    if (!(network::pff_lambda(p, w) > 0)) return false;
  return true;
}

bool has_note(const Tuning& t, LoadNote::Kind kind, const std::string& fragment) {
  for (const auto& n : t.notes)
    if (n.kind == kind && n.message.find(fragment) != std::string::npos) return true;
  return false;
}

void expect_rejected(Json doc, const std::string& path_fragment) {
  try {
    tuning_from_json(doc, "t.json");
    FAIL() << "accepted a bad file; expected an error at " << path_fragment;
  } catch (const InputError& e) {
    EXPECT_NE(e.where().json_path.find(path_fragment), std::string::npos)
        << "path " << e.where().json_path << " message " << e.what();
    EXPECT_EQ(e.code(), ExitCode::kBadInput);
  }
}
}  // namespace

TEST(TuningFile, RoundTrip) {
  Tuning t = sample();
  Json j = tuning_to_json(t);
  auto p = (std::filesystem::temp_directory_path() / ("teletune_rt_" + std::to_string(::getpid()) + ".json")).string();
  write_file_atomically(p, j.dump(2));
  Tuning u = load_tuning(p);
  EXPECT_EQ(u.sample_time, t.sample_time);
  EXPECT_EQ(u.design_delay, t.design_delay);
  EXPECT_EQ(u.kp, t.kp);
  EXPECT_EQ(u.kf, t.kf);
  EXPECT_EQ(u.master.bm, t.master.bm);
  EXPECT_EQ(u.master.km, t.master.km);
  EXPECT_EQ(u.L.ks, t.L.ks);
  EXPECT_EQ(u.H.scale, t.H.scale);
  EXPECT_EQ(u.switching.dwell, t.switching.dwell);
  EXPECT_EQ(u.adaptation.tau_to_h, t.adaptation.tau_to_h);
  ASSERT_EQ(u.actuator.size(), 1u);
  EXPECT_EQ(u.actuator[0].denominator, t.actuator[0].denominator);
  EXPECT_EQ(u.actuator[0].delay_samples, 1);
  EXPECT_EQ(u.actuator[0].dead_time, 0.002);
  EXPECT_EQ(u.actuator[0].log_delay_samples, 1);
  EXPECT_EQ(u.actuator[0].log_sample_time, 0.002);
  ASSERT_EQ(u.friction.size(), 1u);
  EXPECT_EQ(u.friction[0].model.negative.tau_s, -0.31);
  EXPECT_EQ(u.friction[0].model.qd_threshold, 0.004);
  EXPECT_EQ(u.smc, t.smc);
  // A second round trip is byte-identical.
  EXPECT_EQ(tuning_to_json(u).dump(), j.dump());
}

TEST(TuningFile, Rejections) {
  Json good = tuning_to_json(sample());
  {
    Json d = good;
    d["format"] = "something-else";
    expect_rejected(d, "/format");
  }
  {
    Json d = good;
    d["version"] = 99;
    expect_rejected(d, "/version");
  }
  {
    Json d = good;
    d.erase("kp");
    expect_rejected(d, "/kp");
  }
  {
    Json d = good;
    d["extra"] = 1;
    expect_rejected(d, "/extra");
  }
  {
    Json d = good;
    d["sample_time"] = "fast";
    expect_rejected(d, "/sample_time");
  }
  {
    Json d = good;
    d["sample_time"] = -0.001;
    expect_rejected(d, "/sample_time");
  }
  {
    Json d = good;
    d["profiles"]["L"]["bs"] = 0;
    expect_rejected(d, "/profiles/L/bs");
  }
  {
    Json d = good;
    d["profiles"].erase("H");
    expect_rejected(d, "/profiles/H");
  }
  {
    Json d = good;
    d["master"]["mass"] = 1;
    expect_rejected(d, "/master/mass");
  }
  {
    Json d = good;
    d["switching"]["recover_fraction"] = 2;
    expect_rejected(d, "/switching/recover_fraction");
  }
  {
    Json d = good;
    d["actuator"]["model"] = "fourth_order";
    expect_rejected(d, "/actuator/model");
  }
  {
    Json d = good;
    d["actuator"]["joints"][0]["dead_time_samples"] = -1;
    expect_rejected(d, "/actuator/joints/0/dead_time_samples");
  }
  {
    Json d = good;
    d["friction"]["joints"][0]["negative"]["tau_c"] = 0.2;
    expect_rejected(d, "/friction/joints/0/negative");
  }
  {
    Json d = good;
    d["friction"]["joints"][0]["positive"]["kappa"] = -1;
    expect_rejected(d, "/friction/joints/0/positive/kappa");
  }
  for (const Json& bad : {Json(0.0), Json(-0.01), Json(11.0), Json("30 ms")}) {
    Json d = good;
    d["friction"]["joints"][0]["velocity_lag"] = {{"time_constant", bad}};
    expect_rejected(d, "/friction/joints/0/velocity_lag/time_constant");
  }
  {
    Json d = good;
    d["friction"]["joints"][0]["velocity_lag"] = {{"tau", 0.03}};
    expect_rejected(d, "/friction/joints/0/velocity_lag");
  }
  {
    Json d = good;
    d["friction"]["joints"][0]["selection"] = "frictional_memory";
    expect_rejected(d, "/friction/joints/0/selection");
  }
  for (const char* m : {"lugre", "frictional_memory"}) {  // unknown; memory without its lag
    Json d = good;
    d["friction"]["joints"][0]["runtime_model"] = m;
    expect_rejected(d, "/friction/joints/0/runtime_model");
  }
  {
    Json d = good;  // LuGre parameters without the model that runs them, and the reverse
    d["friction"]["joints"][0]["lugre"] = {{"sigma0", 100.0}, {"sigma1", 0.1}};
    expect_rejected(d, "/friction/joints/0/runtime_model");
    d["friction"]["joints"][0]["runtime_model"] = "static_b4";
    expect_rejected(d, "/friction/joints/0/runtime_model");
    d["friction"]["joints"][0]["lugre"]["sigma0"] = -1.0;
    d["friction"]["joints"][0]["runtime_model"] = "lugre_joint";
    expect_rejected(d, "/friction/joints/0/lugre/sigma0");
    d["friction"]["joints"][0].erase("lugre");
    expect_rejected(d, "/friction/joints/0/runtime_model");
  }
  {
    Json d = good;  // a lag that the named model would not run
    d["friction"]["joints"][0]["velocity_lag"] = {{"time_constant", 0.03}};
    d["friction"]["joints"][0]["runtime_model"] = "static_b4";
    expect_rejected(d, "/friction/joints/0/runtime_model");
  }
}

TEST(TuningFile, FrictionVelocityLagRoundTripsAndSelectsTheRuntimeModel) {
  Tuning t = sample();
  ASSERT_EQ(t.friction.size(), 1u);
  EXPECT_EQ(t.friction[0].memory_time, 0.0);
  EXPECT_EQ(t.friction[0].runtime_model, "static_b4");
  EXPECT_FALSE(tuning_to_json(t)["friction"]["joints"][0].contains("velocity_lag"));
  t.friction[0].memory_time = 0.031;
  t.friction[0].runtime_model = "frictional_memory";
  const Json j = tuning_to_json(t);
  EXPECT_EQ(j["friction"]["joints"][0]["velocity_lag"]["time_constant"], 0.031);
  const auto p = (std::filesystem::temp_directory_path() / ("teletune_lag_" + std::to_string(::getpid()) + ".json")).string();
  write_file_atomically(p, j.dump(2));
  const Tuning u = load_tuning(p);
  std::filesystem::remove(p);
  ASSERT_EQ(u.friction.size(), 1u);
  EXPECT_EQ(u.friction[0].memory_time, 0.031);
  EXPECT_EQ(u.friction[0].runtime_model, "frictional_memory");
  EXPECT_EQ(tuning_to_json(u).dump(), j.dump());
  // A file without "runtime_model" (before it existed): frictional_memory from its velocity_lag.
  Json old = j;
  old["friction"]["joints"][0].erase("runtime_model");
  EXPECT_EQ(tuning_from_json(old, "old.json").friction[0].runtime_model, "frictional_memory");
  old["friction"]["joints"][0].erase("velocity_lag");
  EXPECT_EQ(tuning_from_json(old, "old.json").friction[0].runtime_model, "static_b4");
  // simplified_613 round-trips.
  Tuning s = u;
  s.friction[0].memory_time = 0.0;
  s.friction[0].runtime_model = "simplified_613";
  EXPECT_EQ(tuning_from_json(tuning_to_json(s), "s.json").friction[0].runtime_model, "simplified_613");
  // lugre_joint with its sigmas round-trips.
  s.friction[0].runtime_model = "lugre_joint";
  s.friction[0].lugre_sigma0 = 120.0;
  s.friction[0].lugre_sigma1 = 0.3;
  const Tuning l = tuning_from_json(tuning_to_json(s), "l.json");
  EXPECT_EQ(l.friction[0].runtime_model, "lugre_joint");
  EXPECT_EQ(l.friction[0].lugre_sigma0, 120.0);
  EXPECT_EQ(l.friction[0].lugre_sigma1, 0.3);
}

TEST(TuningFile, AddSectionKeepsHistoryAndRefusesToOverwriteInput) {
  auto dir = std::filesystem::temp_directory_path();
  auto in = (dir / "teletune_in.json").string(), out = (dir / "teletune_out.json").string();
  Json d = tuning_to_json(sample());
  d["provenance"] = make_provenance("first", {});
  write_file_atomically(in, d.dump());
  add_section(in, out, "smc", Json{{"k", 1}}, "second");
  Json o = parse_json_file(out);
  EXPECT_EQ(o["smc"]["k"], 1);
  EXPECT_EQ(o["provenance"]["command_line"], "second");
  ASSERT_EQ(o["provenance"]["history"].size(), 1u);
  EXPECT_EQ(o["provenance"]["history"][0]["command_line"], "first");
  EXPECT_EQ(o["provenance"]["inputs"][0]["sha256"].get<std::string>().size(), 64u);
  EXPECT_THROW(add_section(in, in, "smc", Json{{"k", 2}}, "x"), UsageError);
  EXPECT_EQ(parse_json_file(in), d);
}

// ------------------------------------------------------------------------------ the load gate

TEST(LoadGate, RefusesAnUnstableProfileLNamingProfileAndCheck) {
  Tuning t = sample();
  t.L.ks = 1e6;
  const double bound = ks_bound_419(t, t.L);
  ASSERT_GT(t.L.ks, bound);
  ASSERT_FALSE(curve_positive_near_zero(t, t.L));  // the curve itself dips below 0 near w = 0
  const std::string p = write_temp(tuning_to_json(t), "unstable.json");
  try {
    (void)load_tuning(p);
    FAIL() << "an unstable profile L was loaded";
  } catch (const UnstableTuningError& e) {
    EXPECT_EQ(e.code(), ExitCode::kNegativeVerdict);
    const std::string m = e.what();
    EXPECT_NE(m.find(p + ": profiles.L is not absolutely stable from w = 0 at d + T = 0.252 s"), std::string::npos) << m;
    EXPECT_NE(m.find("early crossing: ks = 1e6 > bound"), std::string::npos) << m;
    EXPECT_NE(m.find("N/m of (4.19)); refused"), std::string::npos) << m;
    EXPECT_NEAR(e.check().L.band.ks_bound, bound, 1e-12 * bound);
    EXPECT_FALSE(e.check().passed());
  }
  // load_controllers goes through the same gate
  EXPECT_THROW((void)load_controllers(p), UnstableTuningError);
  // the explicit escape hatch: loads, and says so
  const Tuning u = load_tuning(p, {.check_stability = false});
  EXPECT_EQ(u.L.ks, 1e6);
  ASSERT_TRUE(u.stability);
  EXPECT_FALSE(u.stability->passed());
  EXPECT_TRUE(has_note(u, LoadNote::Kind::kStability, "loaded unchecked (LoadOptions::check_stability = false)"));
  std::filesystem::remove(p);
}

TEST(LoadGate, AgreesWithTheClosedFormBoundAndTheCurve) {
  // Either side of (4.19) at d + T: 1 % below loads, 1 % above is refused; the curve agrees.
  for (double f : {0.5, 0.99, 1.01, 2.0}) {
    Tuning t = sample();
    t.L.ks = f * ks_bound_419(t, t.L);
    const Json doc = tuning_to_json(t);
    const bool stable = f < 1;
    EXPECT_EQ(curve_positive_near_zero(t, t.L), stable) << f;
    if (stable) {
      const Tuning u = tuning_from_json(doc, "t.json");
      EXPECT_TRUE(u.stability && u.stability->passed()) << f;
    } else {
      EXPECT_THROW((void)tuning_from_json(doc, "t.json"), UnstableTuningError) << f;
    }
    // the loader's verdict is check_stability()'s (the function check-config reports)
    EXPECT_EQ(check_stability(t).passed(), stable) << f;
  }
}

TEST(LoadGate, ProfileHIsReportedNotRefused) {
  Tuning t = sample();  // H: ks = 1000 > its bound sqrt(3 x 90 / 0.6) / 0.252 = 84 N/m
  ASSERT_GT(t.H.ks, ks_bound_419(t, t.H));
  const Tuning u = tuning_from_json(tuning_to_json(t), "t.json");
  ASSERT_TRUE(u.stability);
  EXPECT_TRUE(u.stability->passed());
  EXPECT_FALSE(u.stability->H.stable_from_zero);
  EXPECT_TRUE(has_note(u, LoadNote::Kind::kStability,
                       "t.json: profiles.H is not absolutely stable from w = 0 at d + T = 0.252 s (early crossing"));
  EXPECT_TRUE(has_note(u, LoadNote::Kind::kStability, "reported, not refused"));
  // an H inside its bound gives no note
  t.H.ks = 0.5 * ks_bound_419(t, t.H);
  EXPECT_TRUE(tuning_from_json(tuning_to_json(t), "t.json").notes.empty());
}

// ------------------------------------------------------- the actuator's dead time in two clocks

TEST(DeadTime, ConvertsLogSamplesToControllerSamples) {
  const DeadTimeConversion a = convert_dead_time(2, 0.002, 0.001);  // 2 samples at 2 ms, T = 1 ms
  EXPECT_TRUE(a.ok);
  EXPECT_EQ(a.samples, 4);
  EXPECT_DOUBLE_EQ(a.seconds, 0.004);
  const DeadTimeConversion b = convert_dead_time(1, 0.003, 0.002);  // 1 sample at 3 ms, T = 2 ms
  EXPECT_FALSE(b.ok);
  EXPECT_DOUBLE_EQ(b.exact, 1.5);
  EXPECT_NE(b.message.find("is 1.5 controller samples at T = 0.002 s, not a whole number"), std::string::npos)
      << b.message;
  // Exhaustive against integer arithmetic: T_log = p ms, T = q ms; n p / q is whole iff q | n p.
  for (int n = 0; n <= 12; ++n)
    for (int p = 1; p <= 8; ++p)
      for (int q = 1; q <= 8; ++q) {
        const DeadTimeConversion c = convert_dead_time(n, p * 1e-3, q * 1e-3);
        ASSERT_EQ(c.ok, (n * p) % q == 0) << n << " " << p << " " << q;
        if (c.ok) {
          EXPECT_EQ(c.samples, n * p / q);
          EXPECT_NEAR(c.seconds, n * p * 1e-3, 1e-15);
        }
      }
}

namespace {
// A 1 ms tuning file with an actuator section as identify actuator writes it from a 2 ms log.
Json doc_with_actuator(const Json& section) {
  Tuning t = sample();
  t.sample_time = 0.001;
  t.actuator.clear();
  Json d = tuning_to_json(t);
  d["actuator"] = section;
  return d;
}
Json converted_section() {
  return Json{{"model", "first_order"},
              {"log_sample_time", 0.002},
              {"joints", Json::array({Json{{"joint", 1},
                                           {"dead_time_s", 0.004},
                                           {"dead_time_samples", 4},
                                           {"log_dead_time_samples", 2},
                                           {"numerator", {74.93}},
                                           {"denominator", {1, 72.9}}}})}};
}
}  // namespace

TEST(DeadTime, LoaderReadsTheConvertedValueAndRefusesTheUnconverted) {
  {
    const Tuning u = tuning_from_json(doc_with_actuator(converted_section()), "t.json");
    ASSERT_EQ(u.actuator.size(), 1u);
    EXPECT_EQ(u.actuator[0].delay_samples, 4);
    EXPECT_DOUBLE_EQ(u.actuator[0].dead_time, 0.004);
    EXPECT_EQ(u.actuator[0].log_delay_samples, 2);
    EXPECT_EQ(u.actuator[0].log_sample_time, 0.002);
    EXPECT_FALSE(has_note(u, LoadNote::Kind::kDeprecatedKey, ""));
    // written back unchanged
    EXPECT_EQ(tuning_to_json(u)["actuator"]["joints"][0]["dead_time_samples"], 4);
    EXPECT_EQ(tuning_to_json(u)["actuator"]["log_sample_time"], 0.002);
  }
  // the hand-edited file of the issue: 2 samples at 2 ms under a 1 ms controller, old key names
  Json old = converted_section();
  old.erase("log_sample_time");
  old["sample_time"] = 0.002;
  for (const char* k : {"dead_time_s", "dead_time_samples", "log_dead_time_samples"}) old["joints"][0].erase(k);
  old["joints"][0]["delay_samples"] = 2;
  try {
    (void)tuning_from_json(doc_with_actuator(old), "t.json");
    FAIL() << "2 log samples at 2 ms read as 2 controller samples at 1 ms";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().json_path, "/actuator/sample_time");
    const std::string m = e.what();
    EXPECT_NE(m.find("differs from the file's sample_time 0.001 s"), std::string::npos) << m;
    EXPECT_NE(m.find("2 log samples are 4 controller samples"), std::string::npos) << m;
  }
  // the old names at the file's own sample time: read, with a deprecation note per key
  old["sample_time"] = 0.001;
  {
    const Tuning u = tuning_from_json(doc_with_actuator(old), "t.json");
    EXPECT_EQ(u.actuator[0].delay_samples, 2);
    EXPECT_DOUBLE_EQ(u.actuator[0].dead_time, 0.002);
    EXPECT_TRUE(has_note(u, LoadNote::Kind::kDeprecatedKey, "t.json at /actuator/sample_time: deprecated key, read as \"log_sample_time\""));
    EXPECT_TRUE(has_note(u, LoadNote::Kind::kDeprecatedKey,
                         "t.json at /actuator/joints/0/delay_samples: deprecated key, read as \"log_dead_time_samples\""));
  }
}

TEST(DeadTime, LoaderRefusesInconsistentSections) {
  auto rejected = [](const std::function<void(Json&)>& edit, const std::string& path) {
    Json s = converted_section();
    edit(s);
    expect_rejected(doc_with_actuator(s), path);
  };
  rejected([](Json& s) { s["joints"][0]["dead_time_s"] = 0.002; }, "/actuator/joints/0/dead_time_s");
  rejected([](Json& s) { s["joints"][0]["log_dead_time_samples"] = 3; }, "/actuator/joints/0/log_dead_time_samples");
  rejected([](Json& s) { s["joints"][0].erase("dead_time_s"); }, "/actuator/joints/0/dead_time_s");
  rejected([](Json& s) { s["joints"][0].erase("log_dead_time_samples"); }, "/actuator/joints/0/log_dead_time_samples");
  rejected([](Json& s) { s["joints"][0]["delay_samples"] = 2; }, "/actuator/joints/0/delay_samples");
  rejected([](Json& s) { s["sample_time"] = 0.002; }, "/actuator/sample_time");
  rejected([](Json& s) { s["joints"][0].erase("dead_time_samples"), s["joints"][0].erase("log_dead_time_samples"); },
           "/actuator/joints/0/dead_time_samples");
  rejected(
      [](Json& s) {
        s["model"] = "fir";
        s["joints"][0]["taps"] = {0.5, 0.5};
      },
      "/actuator/model");
}
