// Tuning file: round trip and one test per rejection, each naming the JSON path.
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "teletune/control_io/tuning.hpp"
#include "teletune/control_io/tuning_file.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"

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
  t.L = {1.0, 9.0, 100.0, 1.0};
  t.H = {10.0, 90.0, 1000.0, 10.0};
  t.switching = {0.07, 0.4, 0.3};
  t.adaptation = {0.02, 0.2, 0.03, 2.0};
  ActuatorJoint a;
  a.joint = 2;
  a.delay_samples = 1;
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
    d["actuator"]["model"] = "third_order";
    expect_rejected(d, "/actuator/model");
  }
  {
    Json d = good;
    d["actuator"]["joints"][0]["delay_samples"] = -1;
    expect_rejected(d, "/actuator/joints/0/delay_samples");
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
