#include "teletune/control_io/tuning.hpp"

#include <algorithm>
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

bool same_sample_time(double a, double b) { return std::fabs(a - b) <= kSampleTimeRelTolerance * std::max(a, b); }

// Which of `key` and its deprecated alias `old` is given ("" if neither): both is an error; the
// alias is noted once per file (`seen`).
std::string aliased(const JsonView& v, const std::string& key, const std::string& old, std::vector<LoadNote>& notes,
                    bool& seen) {
  const bool has_new = v.has(key), has_old = v.has(old);
  if (has_new && has_old) v.fail(fmt::format("give {} only ({} is its deprecated name)", key, old), old);
  if (!has_old) return has_new ? key : std::string();
  if (!seen)
    notes.push_back({LoadNote::Kind::kDeprecatedKey,
                     fmt::format("{} at {}: deprecated key, read as \"{}\" (see CHANGELOG.md)", v.file(), v.path() + "/" + old,
                                 key)});
  seen = true;
  return old;
}

int int_0_1000(const JsonView& j, const std::string& key) {
  const int n = j.integer(key);
  if (n < 0 || n > 1000) j.fail(fmt::format("expected an integer from 0 to 1000, got {}", n), key);
  return n;
}

// Section "actuator" at controller sample time T. The dead time must be in controller samples:
// written by identify actuator as dead_time_s / dead_time_samples (at T) / log_dead_time_samples
// (at log_sample_time); an old section giving only log samples (delay_samples at sample_time) is
// read when its log ran at T and refused otherwise (no silent "2 samples at 2 ms = 2 at 1 ms").
std::vector<ActuatorJoint> read_actuator(const JsonView& sec, double T, std::vector<LoadNote>& notes) {
  sec.only_keys({"model", "description", "log_sample_time", "sample_time", "method", "joints"});
  const std::string model = sec.string("model");
  if (model != "first_order" && model != "second_order" && model != "third_order" && model != "fir")
    sec.fail(fmt::format("expected \"first_order\", \"second_order\", \"third_order\" or \"fir\", got \"{}\"", model),
             "model");
  bool seen_ts = false, seen_delay = false;
  const std::string ts_key = aliased(sec, "log_sample_time", "sample_time", notes, seen_ts);
  const double T_log = ts_key.empty() ? 0.0 : positive(sec, ts_key);
  const bool same_clock = T_log == 0.0 || same_sample_time(T_log, T);
  if (model == "fir" && !same_clock)
    sec.fail(fmt::format("FIR taps are per log sample ({} = {} s) and do not hold at the file's sample_time {} s: "
                         "identify a continuous model (first_order, second_order, third_order) for this controller",
                         ts_key, T_log, T),
             "model");
  std::vector<ActuatorJoint> out;
  JsonView joints = sec.at("joints");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    JsonView j = joints.at(i);
    j.only_keys({"joint", "input", "output", "dead_time_s", "dead_time_samples", "log_dead_time_samples",
                 "delay_samples", "taps", "gain", "pole", "numerator", "denominator", "poles", "dc_gain",
                 "bandwidth_3db", "fit_percent", "converged", "validation_fit_percent"});
    ActuatorJoint a;
    a.joint = j.has("joint") ? j.integer("joint") : static_cast<int>(i) + 1;
    a.model = model;
    a.log_sample_time = T_log;
    const std::string log_key = aliased(j, "log_dead_time_samples", "delay_samples", notes, seen_delay);
    if (j.has("dead_time_samples")) {
      a.delay_samples = int_0_1000(j, "dead_time_samples");
      if (!j.has("dead_time_s")) j.fail("missing required key (the dead time in seconds, beside dead_time_samples)", "dead_time_s");
      const double dts = nonneg(j, "dead_time_s");
      a.dead_time = a.delay_samples * T;
      if (std::fabs(dts - a.dead_time) > kDeadTimeTolerance * T)
        j.fail(fmt::format("dead_time_s = {} s is {:.6g} controller samples at sample_time = {} s, not "
                           "dead_time_samples = {}", dts, dts / T, T, a.delay_samples),
               "dead_time_s");
      a.log_delay_samples = a.delay_samples;
      if (!log_key.empty()) {
        a.log_delay_samples = int_0_1000(j, log_key);
        if (T_log == 0.0) sec.fail(fmt::format("missing required key (the log's sample time, for joints/{}/{})", i, log_key), "log_sample_time");
        const DeadTimeConversion c = convert_dead_time(a.log_delay_samples, T_log, T);
        if (!c.ok || c.samples != a.delay_samples)
          j.fail(fmt::format("{} = {} at {} = {} s does not convert to dead_time_samples = {}: {}", log_key,
                             a.log_delay_samples, ts_key, T_log, a.delay_samples,
                             c.ok ? fmt::format("it is {} controller samples", c.samples) : c.message),
                 log_key);
      } else if (T_log > 0.0 && !same_clock) {
        j.fail(fmt::format("missing required key (the identified dead time in samples of the log at {} s)", T_log),
               "log_dead_time_samples");
      }
    } else if (!log_key.empty()) {
      const int n = int_0_1000(j, log_key);
      if (!same_clock) {
        const DeadTimeConversion c = convert_dead_time(n, T_log, T);
        sec.fail(fmt::format(
                     "sample time {} s of the actuator log differs from the file's sample_time {} s, and joints/{} "
                     "gives the dead time in log samples only ({} = {}) with no conversion to controller samples "
                     "(dead_time_s, dead_time_samples); refused: {}. Re-run `teletune identify actuator --tuning` "
                     "to store it converted",
                     T_log, T, i, log_key, n,
                     c.ok ? fmt::format("{} log samples are {} controller samples ({} s)", n, c.samples, c.seconds)
                          : c.message),
                 ts_key);
      }
      a.delay_samples = a.log_delay_samples = n;
      a.dead_time = n * T;
      if (T_log == 0.0 && i == 0)
        notes.push_back({LoadNote::Kind::kDeprecatedKey,
                         fmt::format("{} at {}: no log_sample_time: the dead time is taken as controller samples at "
                                     "sample_time {} s", sec.file(), sec.path(), T)});
    } else {
      j.fail("missing required key (the dead time in controller samples)", "dead_time_samples");
    }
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
                 "not_identified", "std", "velocity_lag", "lugre", "runtime_model", "selection"});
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
    if (j.has("velocity_lag")) {
      JsonView lag = j.at("velocity_lag");
      lag.only_keys({"time_constant", "units"});
      const double T = lag.number("time_constant");
      if (!(T > 0) || !(T <= 10.0))
        lag.fail(fmt::format("expected a lag 0 < T_L <= 10 s, got {}", T), "time_constant");
      f.memory_time = T;
      f.runtime_model = "frictional_memory";
    }
    if (j.has("lugre")) {
      JsonView lg = j.at("lugre");
      lg.only_keys({"sigma0", "sigma1", "units"});
      f.lugre_sigma0 = lg.number("sigma0");
      f.lugre_sigma1 = lg.number("sigma1");
      if (!(f.lugre_sigma0 > 0)) lg.fail(fmt::format("expected a bristle stiffness > 0 [N m/rad], got {}", f.lugre_sigma0), "sigma0");
      if (!(f.lugre_sigma1 >= 0)) lg.fail(fmt::format("expected a bristle damping >= 0 [N m s/rad], got {}", f.lugre_sigma1), "sigma1");
    }
    if (j.has("runtime_model")) {
      const Json& rm = j.json()["runtime_model"];
      const std::string m = rm.is_string() ? rm.get<std::string>() : std::string();
      if (m != "static_b4" && m != "simplified_613" && m != "frictional_memory" && m != "lugre" && m != "lugre_joint")
        j.fail(fmt::format("expected \"static_b4\", \"simplified_613\", \"frictional_memory\", \"lugre\" or "
                           "\"lugre_joint\", got {}",
                           rm.dump()),
               "runtime_model");
      if ((m == "frictional_memory") != (f.memory_time > 0))
        j.fail(m == "frictional_memory" ? "frictional_memory needs \"velocity_lag\": {\"time_constant\": T_L}"
                                        : fmt::format("\"velocity_lag\" is only run by frictional_memory, not {}", m),
               "runtime_model");
      const bool lugre = m == "lugre" || m == "lugre_joint";
      if (lugre != (f.lugre_sigma0 > 0))
        j.fail(lugre ? m + " needs \"lugre\": {\"sigma0\", \"sigma1\"}"
                     : fmt::format("\"lugre\" is only run by lugre and lugre_joint, not {}", m),
               "runtime_model");
      if (m == "simplified_613" && !j.has("simplified"))
        j.fail("simplified_613 needs the \"simplified\" model", "runtime_model");
      f.runtime_model = m;
    }
    if (!j.has("runtime_model") && f.lugre_sigma0 > 0)
      j.fail("\"lugre\" without \"runtime_model\" (lugre or lugre_joint)", "runtime_model");
    if (j.has("selection") && !j.json()["selection"].is_object()) j.fail("expected an object", "selection");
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

DeadTimeConversion convert_dead_time(int log_samples, double log_sample_time, double sample_time) {
  DeadTimeConversion c;
  c.exact = log_samples * log_sample_time / sample_time;
  const double r = std::round(c.exact);
  c.ok = std::fabs(c.exact - r) <= kDeadTimeTolerance;
  if (c.ok) {
    c.samples = static_cast<int>(r);
    c.seconds = c.samples * sample_time;
  } else {
    c.seconds = log_samples * log_sample_time;
    c.message = fmt::format("{} log sample{} at T_log = {} s ({:.6g} s) is {:.6g} controller samples at T = {} s, "
                            "not a whole number (tolerance {} samples)",
                            log_samples, log_samples == 1 ? "" : "s", log_sample_time, c.seconds, c.exact, sample_time,
                            kDeadTimeTolerance);
  }
  return c;
}

Tuning tuning_from_json(const Json& doc, const std::string& file, const LoadOptions& opt) {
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
  if (v.has("actuator")) t.actuator = read_actuator(v.at("actuator"), t.sample_time, t.notes);
  if (v.has("friction")) t.friction = read_friction(v.at("friction"));
  if (v.has("smc")) {
    v.at("smc").expect_object();
    t.smc = doc["smc"];
  }
  if (v.has("provenance")) t.provenance = doc["provenance"];
  // The gate (stability_check.hpp): L must be absolutely stable from w = 0 at d + T; H is reported.
  const StabilityCheck& c = t.stability.emplace(check_stability(t));
  if (!c.passed()) {
    if (opt.check_stability) throw UnstableTuningError(c, stability_message(c, c.L, file, true));
    t.notes.push_back({LoadNote::Kind::kStability, stability_message(c, c.L, file, false) +
                                                       "; loaded unchecked (LoadOptions::check_stability = false)"});
  }
  if (!c.H.stable_from_zero) t.notes.push_back({LoadNote::Kind::kStability, stability_message(c, c.H, file, false)});
  return t;
}

Tuning load_tuning(const std::string& path, const LoadOptions& opt) {
  return tuning_from_json(parse_json_file(path), path, opt);
}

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
      // dead_time_s is derived from the controller samples (the canonical value) on writing.
      Json e{{"joint", a.joint}, {"dead_time_s", a.delay_samples * t.sample_time}, {"dead_time_samples", a.delay_samples}};
      if (a.log_sample_time > 0) e["log_dead_time_samples"] = a.log_delay_samples;
      if (a.model == "fir") e["taps"] = a.taps;
      else {
        e["numerator"] = a.numerator;
        e["denominator"] = a.denominator;
      }
      arr.push_back(e);
    }
    j["actuator"] = {{"model", t.actuator.front().model}, {"joints", arr}};
    if (t.actuator.front().log_sample_time > 0) j["actuator"]["log_sample_time"] = t.actuator.front().log_sample_time;
  }
  if (!t.friction.empty()) {
    Json arr = Json::array();
    auto side = [](const control::FrictionSide& s) {
      return Json{{"kappa", s.kappa}, {"tau_c", s.tau_c}, {"tau_s", s.tau_s}, {"alpha", s.alpha}, {"eta", s.eta}};
    };
    for (const auto& f : t.friction) {
      Json e{{"joint", f.joint},
             {"positive", side(f.model.positive)},
             {"negative", side(f.model.negative)},
             {"q_o", f.model.q_o},
             {"qd_threshold", f.model.qd_threshold},
             {"simplified",
              {{"positive", {{"kappa", f.simplified.positive.kappa}, {"tau_c", f.simplified.positive.tau_c}}},
               {"negative", {{"kappa", f.simplified.negative.kappa}, {"tau_c", f.simplified.negative.tau_c}}},
               {"qd_threshold", f.qd_threshold_simple}}},
             {"not_identified", f.not_identified}};
      if (f.memory_time > 0) e["velocity_lag"] = {{"time_constant", f.memory_time}, {"units", "s"}};
      if (f.lugre_sigma0 > 0)
        e["lugre"] = {{"sigma0", f.lugre_sigma0}, {"sigma1", f.lugre_sigma1}, {"units", "sigma0 N m/rad, sigma1 N m s/rad"}};
      e["runtime_model"] = f.runtime_model;
      arr.push_back(e);
    }
    j["friction"] = {{"model", "B.7"}, {"joints", arr}};
  }
  if (!t.smc.is_null()) j["smc"] = t.smc;
  return j;
}

}  // namespace teletune::tuning_file
