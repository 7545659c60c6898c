#include "teletune/control_io/tuning.hpp"

#include <cmath>
#include <tuple>

#include <fmt/format.h>

#include "teletune/control_io/tuning_file.hpp"
#include "teletune/core/error.hpp"

namespace teletune::tuning_file {
namespace {

double positive(const JsonView& v, const std::string& key) {
  const double x = v.number(key);
  if (!(x > 0)) v.fail(fmt::format("expected a number > 0, got {}", x), key);
  return x;
}
double nonneg(const JsonView& v, const std::string& key) {
  const double x = v.number(key);
  if (!(x >= 0)) v.fail(fmt::format("expected a number >= 0, got {}", x), key);
  return x;
}
double in_unit(const JsonView& v, const std::string& key) {
  const double x = v.number(key);
  if (!(x >= 0 && x <= 1)) v.fail(fmt::format("expected a number in [0, 1], got {}", x), key);
  return x;
}

SlaveProfile read_profile(const JsonView& v) {
  v.only_keys({"ms", "bs", "ks", "scale", "band", "note"});
  SlaveProfile p;
  p.ms = positive(v, "ms");
  p.bs = positive(v, "bs");
  p.ks = nonneg(v, "ks");
  p.scale = v.has("scale") ? positive(v, "scale") : 1.0;
  return p;
}

std::vector<ActuatorJoint> read_actuator(const JsonView& sec) {
  sec.only_keys({"model", "description", "sample_time", "method", "joints"});
  const std::string model = sec.string("model");
  if (model != "first_order" && model != "second_order" && model != "fir")
    sec.fail(fmt::format("expected \"first_order\", \"second_order\" or \"fir\", got \"{}\"", model), "model");
  std::vector<ActuatorJoint> out;
  JsonView joints = sec.at("joints");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    JsonView j = joints.at(i);
    j.only_keys({"joint", "input", "output", "delay_samples", "taps", "gain", "pole", "numerator", "denominator",
                 "poles", "dc_gain", "bandwidth_3db", "fit_percent", "converged", "validation_fit_percent"});
    ActuatorJoint a;
    a.joint = j.has("joint") ? j.integer("joint") : static_cast<int>(i) + 1;
    a.delay_samples = j.integer("delay_samples");
    if (a.delay_samples < 0 || a.delay_samples > 1000)
      j.fail(fmt::format("expected an integer from 0 to 1000, got {}", a.delay_samples), "delay_samples");
    a.model = model;
    if (model == "fir") {
      a.taps = j.numbers("taps");
      if (a.taps.empty()) j.fail("expected at least one tap", "taps");
    } else {
      a.numerator = j.numbers("numerator");
      a.denominator = j.numbers("denominator");
      if (a.denominator.empty() || a.denominator[0] == 0.0)
        j.fail("expected a denominator with a non-zero leading coefficient", "denominator");
      if (a.numerator.size() > a.denominator.size())
        j.fail("improper model: numerator degree above denominator degree", "numerator");
    }
    out.push_back(std::move(a));
  }
  return out;
}

control::FrictionSide read_side(const JsonView& v, bool negative_side) {
  v.only_keys({"kappa", "tau_c", "tau_s", "alpha", "eta", "std"});
  control::FrictionSide s;
  s.kappa = nonneg(v, "kappa");
  s.tau_c = v.number("tau_c");
  s.tau_s = v.number("tau_s");
  s.alpha = nonneg(v, "alpha");
  s.eta = v.number("eta");
  if (negative_side ? (s.tau_c > 0 || s.tau_s > 0) : (s.tau_c < 0 || s.tau_s < 0))
    v.fail(negative_side ? "negative-side tau_c and tau_s must be <= 0 (thesis sign convention)"
                         : "positive-side tau_c and tau_s must be >= 0");
  return s;
}

std::vector<FrictionJoint> read_friction(const JsonView& sec) {
  sec.only_keys({"model", "units", "joints"});
  std::vector<FrictionJoint> out;
  JsonView joints = sec.at("joints");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    JsonView j = joints.at(i);
    j.only_keys({"joint", "positive", "negative", "q_o", "qd_threshold", "simplified", "validation_rms",
                 "not_identified", "std"});
    FrictionJoint f;
    f.joint = (j.has("joint") && !j.json()["joint"].is_null()) ? j.integer("joint") : static_cast<int>(i) + 1;
    f.model.positive = read_side(j.at("positive"), false);
    f.model.negative = read_side(j.at("negative"), true);
    f.model.q_o = j.optional_number("q_o").value_or(0.0);
    f.model.qd_threshold = j.has("qd_threshold") ? nonneg(j, "qd_threshold") : 0.005;
    if (j.has("simplified")) {
      JsonView s = j.at("simplified");
      s.only_keys({"positive", "negative", "qd_threshold"});
      for (auto [name, side, neg] : {std::tuple{"positive", &f.simplified.positive, false},
                                     std::tuple{"negative", &f.simplified.negative, true}}) {
        JsonView v = s.at(name);
        v.only_keys({"kappa", "tau_c"});
        side->kappa = nonneg(v, "kappa");
        side->tau_c = v.number("tau_c");
        side->tau_s = side->tau_c;
        if (neg ? side->tau_c > 0 : side->tau_c < 0) v.fail("tau_c has the wrong sign for this side", "tau_c");
      }
      f.qd_threshold_simple = s.has("qd_threshold") ? nonneg(s, "qd_threshold") : 0.001;
      f.simplified.qd_threshold = f.qd_threshold_simple;
    }
    if (j.has("not_identified")) {
      const Json& ni = j.json()["not_identified"];
      if (!ni.is_array()) j.fail("expected an array", "not_identified");
      for (const auto& e : ni) f.not_identified.push_back(e.is_string() ? e.get<std::string>() : e.dump());
    }
    out.push_back(f);
  }
  return out;
}

}  // namespace

Tuning tuning_from_json(const Json& doc, const std::string& file) {
  check_format(doc, file);
  JsonView v(doc, file);
  v.only_keys({"format", "version", "units", "provenance", "sample_time", "design_delay", "kp", "kf", "master",
               "profiles", "switching", "adaptation", "optimisation", "analysis", "actuator", "friction", "smc"});
  Tuning t;
  t.sample_time = positive(v, "sample_time");
  if (t.sample_time > 1.0) v.fail(fmt::format("expected a sample time <= 1 s, got {}", t.sample_time), "sample_time");
  t.design_delay = nonneg(v, "design_delay");
  t.kp = positive(v, "kp");
  t.kf = nonneg(v, "kf");
  {
    JsonView m = v.at("master");
    m.only_keys({"mm", "bm", "km"});
    t.master.mm = positive(m, "mm");
    t.master.bm = positive(m, "bm");
    t.master.km = nonneg(m, "km");
  }
  {
    JsonView p = v.at("profiles");
    p.only_keys({"L", "H"});
    t.L = read_profile(p.at("L"));
    t.H = read_profile(p.at("H"));
  }
  if (v.has("switching")) {
    JsonView s = v.at("switching");
    s.only_keys({"energy_threshold", "recover_fraction", "dwell"});
    t.switching.energy_threshold = positive(s, "energy_threshold");
    t.switching.recover_fraction = in_unit(s, "recover_fraction");
    t.switching.dwell = nonneg(s, "dwell");
  }
  if (v.has("adaptation")) {
    JsonView a = v.at("adaptation");
    a.only_keys({"e_dead", "e_span", "tau_to_l", "tau_to_h", "law"});
    t.adaptation.e_dead = nonneg(a, "e_dead");
    t.adaptation.e_span = positive(a, "e_span");
    t.adaptation.tau_to_l = positive(a, "tau_to_l");
    t.adaptation.tau_to_h = positive(a, "tau_to_h");
  }
  if (v.has("actuator")) t.actuator = read_actuator(v.at("actuator"));
  if (v.has("friction")) t.friction = read_friction(v.at("friction"));
  if (v.has("smc")) {
    v.at("smc").expect_object();
    t.smc = doc["smc"];
  }
  if (v.has("provenance")) t.provenance = doc["provenance"];
  return t;
}

Tuning load_tuning(const std::string& path) { return tuning_from_json(parse_json_file(path), path); }

Json tuning_to_json(const Tuning& t) {
  Json j;
  j["format"] = kFormatName;
  j["version"] = kFormatVersion;
  j["units"] = "SI: kg, N s/m, N/m, s, rad/s, J; torques N m";
  if (!t.provenance.is_null()) j["provenance"] = t.provenance;
  j["sample_time"] = t.sample_time;
  j["design_delay"] = t.design_delay;
  j["kp"] = t.kp;
  j["kf"] = t.kf;
  j["master"] = {{"mm", t.master.mm}, {"bm", t.master.bm}, {"km", t.master.km}};
  auto prof = [](const SlaveProfile& p) { return Json{{"ms", p.ms}, {"bs", p.bs}, {"ks", p.ks}, {"scale", p.scale}}; };
  j["profiles"] = {{"L", prof(t.L)}, {"H", prof(t.H)}};
  j["switching"] = {{"energy_threshold", t.switching.energy_threshold},
                    {"recover_fraction", t.switching.recover_fraction},
                    {"dwell", t.switching.dwell}};
  j["adaptation"] = {{"e_dead", t.adaptation.e_dead},
                     {"e_span", t.adaptation.e_span},
                     {"tau_to_l", t.adaptation.tau_to_l},
                     {"tau_to_h", t.adaptation.tau_to_h}};
  if (!t.actuator.empty()) {
    Json arr = Json::array();
    for (const auto& a : t.actuator) {
      Json e{{"joint", a.joint}, {"delay_samples", a.delay_samples}};
      if (a.model == "fir") e["taps"] = a.taps;
      else {
        e["numerator"] = a.numerator;
        e["denominator"] = a.denominator;
      }
      arr.push_back(e);
    }
    j["actuator"] = {{"model", t.actuator.front().model}, {"joints", arr}};
  }
  if (!t.friction.empty()) {
    Json arr = Json::array();
    auto side = [](const control::FrictionSide& s) {
      return Json{{"kappa", s.kappa}, {"tau_c", s.tau_c}, {"tau_s", s.tau_s}, {"alpha", s.alpha}, {"eta", s.eta}};
    };
    for (const auto& f : t.friction)
      arr.push_back(Json{{"joint", f.joint},
                         {"positive", side(f.model.positive)},
                         {"negative", side(f.model.negative)},
                         {"q_o", f.model.q_o},
                         {"qd_threshold", f.model.qd_threshold},
                         {"simplified",
                          {{"positive", {{"kappa", f.simplified.positive.kappa}, {"tau_c", f.simplified.positive.tau_c}}},
                           {"negative", {{"kappa", f.simplified.negative.kappa}, {"tau_c", f.simplified.negative.tau_c}}},
                           {"qd_threshold", f.qd_threshold_simple}}},
                         {"not_identified", f.not_identified}});
    j["friction"] = {{"model", "B.7"}, {"joints", arr}};
  }
  if (!t.smc.is_null()) j["smc"] = t.smc;
  return j;
}

}  // namespace teletune::tuning_file
