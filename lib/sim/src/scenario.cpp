#include "teletune/sim/scenario.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "teletune/control_io/smc_section.hpp"
#include "teletune/core/error.hpp"

namespace teletune::sim {
namespace {

namespace tc = teletune::control;

bool flag(const JsonView& v, const std::string& key, bool def) { return v.has(key) ? v.boolean(key) : def; }
int integer(const JsonView& v, const std::string& key, int def) { return v.has(key) ? v.integer(key) : def; }

void read_controller(const JsonView& v, ControllerSpec& c) {
  v.expect_object();
  v.only_keys({"kind", "estimate", "impedance", "ismc", "integral_limit", "switching", "K", "phi", "k1", "k2", "u_max",
               "alpha_star", "diff_order", "diff_lipschitz", "delay_steps", "v_low", "v_high", "adaptive_reaching",
               "box_includes_smc"});
  if (v.has("kind")) {
    const std::string k = v.string("kind");
    if (!controller_kind_from_string(k, c.kind))
      v.fail("unknown controller kind '" + k + "' (expected impedance, smc, sta, suboptimal, predictive_smc or smpc)",
             "kind");
  }
  if (v.has("estimate")) {
    JsonView e = v.at("estimate");
    e.expect_object();
    e.only_keys({"m", "b"});
    c.estimate.m_hat = e.number_or("m", c.estimate.m_hat);
    c.estimate.b_hat = e.number_or("b", c.estimate.b_hat);
  }
  if (v.has("impedance")) {
    JsonView e = v.at("impedance");
    e.expect_object();
    e.only_keys({"m", "b", "k"});
    c.target.mbar = e.number_or("m", c.target.mbar);
    c.target.bbar = e.number_or("b", c.target.bbar);
    c.target.kbar = e.number_or("k", c.target.kbar);
  }
  c.integral_sliding = flag(v, "ismc", c.integral_sliding);
  c.integral_limit = v.number_or_inf("integral_limit", c.integral_limit);
  LawParams& l = c.law;
  if (v.has("switching")) {
    const std::string k = v.string("switching");
    if (!switching_from_string(k, l.switching)) v.fail("unknown switching '" + k + "' (sign, saturation, sigmoid)", "switching");
  }
  l.K = v.number_or("K", l.K);
  l.phi = v.number_or("phi", l.phi);
  l.k1 = v.number_or("k1", l.k1);
  l.k2 = v.number_or("k2", l.k2);
  l.u_max = v.number_or("u_max", l.u_max);
  l.alpha_star = v.number_or("alpha_star", l.alpha_star);
  l.diff_order = integer(v, "diff_order", l.diff_order);
  l.diff_lipschitz = v.number_or("diff_lipschitz", l.diff_lipschitz);
  l.delay_steps = integer(v, "delay_steps", l.delay_steps);
  if (v.has("v_low")) l.v_low = v.json()["v_low"].is_null() ? -kInf : v.number("v_low");
  l.v_high = v.number_or_inf("v_high", l.v_high);
  l.adaptive_reaching = flag(v, "adaptive_reaching", l.adaptive_reaching);
  l.box_includes_smc = flag(v, "box_includes_smc", l.box_includes_smc);
}

tc::FrictionSide read_friction_side(const JsonView& v) {
  v.expect_object();
  v.only_keys({"kappa", "tau_c", "tau_s", "alpha", "eta"});
  tc::FrictionSide sd;
  sd.kappa = v.number_or("kappa", 0.0);
  sd.tau_c = v.number_or("tau_c", 0.0);
  sd.tau_s = v.number_or("tau_s", sd.tau_c);
  sd.alpha = v.number_or("alpha", 0.0);
  sd.eta = v.number_or("eta", 0.0);
  if (sd.kappa < 0) v.fail("expected >= 0", "kappa");
  if (sd.alpha < 0) v.fail("expected >= 0", "alpha");
  return sd;
}

void read_friction(const JsonView& v, FrictionSpec& f) {
  v.expect_object();
  v.only_keys({"kind", "radius", "positive", "negative", "q_o", "qd_threshold"});
  f.enabled = true;
  if (!v.has("kind")) v.fail("missing \"kind\": \"rotary\" (a joint model [N m, rad] with a \"radius\") or \"linear\" [N, m]");
  const std::string k = v.string("kind");
  if (!friction_kind_from_string(k, f.kind)) v.fail("unknown kind '" + k + "' (rotary or linear)", "kind");
  if (f.kind == FrictionKind::kRotary) {
    if (!v.has("radius"))
      v.fail("a rotary friction model [N m, rad] on a linear device needs the transmission \"radius\" [m] (x = r q)");
    f.radius = v.number("radius");
    if (!(f.radius > 0)) v.fail("expected > 0 [m]", "radius");
  } else if (v.has("radius")) {
    v.fail("a linear friction model [N, m] has no transmission radius (give kind \"rotary\" for a joint model)",
           "radius");
  }
  if (v.has("positive")) f.model.positive = read_friction_side(v.at("positive"));
  if (v.has("negative")) f.model.negative = read_friction_side(v.at("negative"));
  f.model.q_o = v.number_or("q_o", 0.0);
  f.model.qd_threshold = v.number_or("qd_threshold", f.model.qd_threshold);
  if (f.model.qd_threshold < 0) v.fail("expected >= 0", "qd_threshold");
}

void read_device(const JsonView& v, DeviceSpec& d, bool slave) {
  v.expect_object();
  if (slave)
    v.only_keys({"plant", "x0", "v0", "controller", "actuator", "friction", "force_sensor_bandwidth"});
  else
    v.only_keys({"plant", "x0", "v0", "controller", "actuator", "friction"});
  if (v.has("plant")) {
    JsonView p = v.at("plant");
    p.expect_object();
    p.only_keys({"m", "b"});
    d.m = p.number_or("m", d.m);
    d.b = p.number_or("b", d.b);
  }
  d.x0 = v.number_or("x0", d.x0);
  d.v0 = v.number_or("v0", d.v0);
  if (v.has("controller")) read_controller(v.at("controller"), d.controller);
  if (v.has("actuator")) {
    JsonView a = v.at("actuator");
    a.expect_object();
    a.only_keys({"delay", "bandwidth", "gain", "force_limit", "numerator", "denominator"});
    d.actuator.delay = a.number_or("delay", d.actuator.delay);
    d.actuator.bandwidth = a.number_or_inf("bandwidth", d.actuator.bandwidth);
    d.actuator.gain = a.number_or("gain", d.actuator.gain);
    d.actuator.force_limit = a.number_or_inf("force_limit", d.actuator.force_limit);
    if (a.has("numerator") != a.has("denominator"))
      a.fail("give both \"numerator\" and \"denominator\" (descending powers of s) or neither");
    if (a.has("denominator")) {
      if (a.has("bandwidth") || a.has("gain"))
        a.fail("a transfer function replaces \"bandwidth\" and \"gain\": give one or the other");
      d.actuator.numerator = a.numbers("numerator");
      d.actuator.denominator = a.numbers("denominator");
    }
  }
  if (v.has("friction") && !v.json()["friction"].is_null()) read_friction(v.at("friction"), d.friction);
  if (slave) d.force_sensor_bandwidth = v.number_or_inf("force_sensor_bandwidth", d.force_sensor_bandwidth);
}

tc::ImpedanceProfile read_profile(const JsonView& v, tc::ImpedanceProfile p) {
  v.expect_object();
  v.only_keys({"ms", "bs", "ks"});
  p.ms = v.number_or("ms", p.ms);
  p.bs = v.number_or("bs", p.bs);
  p.ks = v.number_or("ks", p.ks);
  return p;
}

Json controller_json(const ControllerSpec& c) {
  Json j;
  j["kind"] = to_string(c.kind);
  j["estimate"] = {{"m", c.estimate.m_hat}, {"b", c.estimate.b_hat}};
  j["impedance"] = {{"m", c.target.mbar}, {"b", c.target.bbar}, {"k", c.target.kbar}};
  j["ismc"] = c.integral_sliding;
  j["integral_limit"] = json_number(c.integral_limit);
  const LawParams& l = c.law;
  switch (c.kind) {
    case ControllerKind::kImpedance: break;
    case ControllerKind::kSmc:
    case ControllerKind::kPredictiveSmc:
    case ControllerKind::kSmpc:
      j["switching"] = to_string(l.switching);
      j["K"] = l.K;
      j["phi"] = l.phi;
      if (c.kind == ControllerKind::kPredictiveSmc) j["delay_steps"] = l.delay_steps;
      if (c.kind == ControllerKind::kSmpc) {
        j["v_low"] = json_number(l.v_low);
        j["v_high"] = json_number(l.v_high);
        j["adaptive_reaching"] = l.adaptive_reaching;
        j["box_includes_smc"] = l.box_includes_smc;
      }
      break;
    case ControllerKind::kSta:
      j["k1"] = l.k1;
      j["k2"] = l.k2;
      break;
    case ControllerKind::kSuboptimal:
      j["u_max"] = l.u_max;
      j["alpha_star"] = l.alpha_star;
      j["diff_order"] = l.diff_order;
      j["diff_lipschitz"] = l.diff_lipschitz;
      break;
  }
  return j;
}

Json device_json(const DeviceSpec& d, bool slave) {
  Json j;
  j["plant"] = {{"m", d.m}, {"b", d.b}};
  j["x0"] = d.x0;
  j["v0"] = d.v0;
  j["controller"] = controller_json(d.controller);
  if (d.actuator.has_transfer_function())
    j["actuator"] = {{"delay", d.actuator.delay},
                     {"numerator", d.actuator.numerator},
                     {"denominator", d.actuator.denominator},
                     {"force_limit", json_number(d.actuator.force_limit)}};
  else
    j["actuator"] = {{"delay", d.actuator.delay},
                     {"bandwidth", json_number(d.actuator.bandwidth)},
                     {"gain", d.actuator.gain},
                     {"force_limit", json_number(d.actuator.force_limit)}};
  if (d.friction.enabled) {
    const auto& f = d.friction;
    auto side = [](const tc::FrictionSide& sd) {
      return Json{{"kappa", sd.kappa}, {"tau_c", sd.tau_c}, {"tau_s", sd.tau_s}, {"alpha", sd.alpha}, {"eta", sd.eta}};
    };
    Json fj = {{"kind", to_string(f.kind)},
               {"positive", side(f.model.positive)},
               {"negative", side(f.model.negative)},
               {"q_o", f.model.q_o},
               {"qd_threshold", f.model.qd_threshold}};
    if (f.kind == FrictionKind::kRotary) fj["radius"] = f.radius;
    j["friction"] = fj;
  }
  if (slave) j["force_sensor_bandwidth"] = json_number(d.force_sensor_bandwidth);
  return j;
}
Json profile_json(const tc::ImpedanceProfile& p) { return {{"ms", p.ms}, {"bs", p.bs}, {"ks", p.ks}}; }

}  // namespace

TeleopScenario scenario_from_json(const Json& doc, const std::string& file) {
  JsonView v(doc, file);
  v.expect_object();
  v.only_keys({"format", "version", "name", "description", "duration", "sample_time", "substeps", "metrics_window",
               "master", "slave", "channel", "wall", "operator", "adaptation", "verdict"});
  if (v.has("format") && v.string("format") != "teletune-scenario")
    v.fail("expected \"teletune-scenario\"", "format");
  if (v.has("version") && v.integer("version") != 1) v.fail("unsupported version (this build reads 1)", "version");
  TeleopScenario s;
  if (v.has("name")) s.name = v.string("name");
  if (v.has("description")) s.description = v.string("description");
  s.duration = v.number_or("duration", s.duration);
  s.T = v.number_or("sample_time", s.T);
  s.substeps = integer(v, "substeps", s.substeps);
  if (v.has("metrics_window")) {
    JsonView w = v.at("metrics_window");
    if (w.size() != 2) w.fail("expected [start, end]");
    s.metrics_start = w.json()[0].is_number() ? w.json()[0].get<double>() : 0.0;
    s.metrics_end = json_number_or_inf(w.json()[1]);
  }
  if (v.has("master")) read_device(v.at("master"), s.master, false);
  if (v.has("slave")) {
    if (v.json()["slave"].is_null())
      s.slave_enabled = false;
    else
      read_device(v.at("slave"), s.slave, true);
  }
  if (v.has("channel")) {
    JsonView c = v.at("channel");
    c.expect_object();
    c.only_keys({"delay", "delay_amplitude", "delay_frequency", "kp", "kf"});
    s.channel.delay = c.number_or("delay", s.channel.delay);
    s.channel.delay_amplitude = c.number_or("delay_amplitude", s.channel.delay_amplitude);
    s.channel.delay_frequency = c.number_or("delay_frequency", s.channel.delay_frequency);
    s.channel.kp = c.number_or("kp", s.channel.kp);
    s.channel.kf = c.number_or("kf", s.channel.kf);
  }
  if (v.has("wall") && !v.json()["wall"].is_null()) {
    JsonView w = v.at("wall");
    w.expect_object();
    w.only_keys({"position", "stiffness", "damping", "unilateral", "bounce_gap", "bounce_time"});
    s.wall.enabled = true;
    s.wall.position = w.number_or("position", s.wall.position);
    s.wall.stiffness = w.number_or("stiffness", s.wall.stiffness);
    s.wall.damping = w.number_or("damping", s.wall.damping);
    s.wall.unilateral = flag(w, "unilateral", s.wall.unilateral);
    s.wall.bounce_gap = w.number_or("bounce_gap", s.wall.bounce_gap);
    s.wall.bounce_time = w.number_or("bounce_time", s.wall.bounce_time);
  }
  if (v.has("operator")) {
    JsonView o = v.at("operator");
    o.expect_object();
    o.only_keys({"shape", "amplitude", "offset", "frequency", "start", "impedance"});
    if (o.has("shape")) {
      const std::string k = o.string("shape");
      if (!force_shape_from_string(k, s.op.shape)) o.fail("unknown shape '" + k + "' (constant, step, sine, square)", "shape");
    }
    s.op.amplitude = o.number_or("amplitude", s.op.amplitude);
    s.op.offset = o.number_or("offset", s.op.offset);
    s.op.frequency = o.number_or("frequency", s.op.frequency);
    s.op.start = o.number_or("start", s.op.start);
    if (o.has("impedance")) {
      JsonView z = o.at("impedance");
      z.expect_object();
      z.only_keys({"m", "b", "k"});
      s.op.mh = z.number_or("m", s.op.mh);
      s.op.bh = z.number_or("b", s.op.bh);
      s.op.kh = z.number_or("k", s.op.kh);
    }
  }
  if (v.has("adaptation")) {
    JsonView a = v.at("adaptation");
    a.expect_object();
    a.only_keys({"mode", "H", "L", "energy_threshold", "recover_fraction", "dwell", "require_contact",
                 "restore_requires_no_contact", "e_dead", "e_span", "tau_to_l", "tau_to_h", "trend_tau",
                 "contact_force", "contact_release_time", "observer"});
    auto& va = s.adaptation;
    if (a.has("mode")) {
      const std::string k = a.string("mode");
      if (!adaptation_mode_from_string(k, va.mode)) a.fail("unknown mode '" + k + "' (fixed, two_state, continuous)", "mode");
    }
    if (a.has("observer")) {
      const std::string k = a.string("observer");
      if (!adaptation_observer_from_string(k, va.observer))
        a.fail("unknown observer '" + k + "' (slave_received, non_conservative)", "observer");
    }
    if (a.has("H")) va.two_state.H = va.continuous.H = read_profile(a.at("H"), va.two_state.H);
    if (a.has("L")) va.two_state.L = va.continuous.L = read_profile(a.at("L"), va.two_state.L);
    va.two_state.E_bar = a.number_or("energy_threshold", va.two_state.E_bar);
    va.two_state.recover_fraction = a.number_or("recover_fraction", va.two_state.recover_fraction);
    va.two_state.dwell = a.number_or("dwell", va.two_state.dwell);
    va.two_state.require_contact = flag(a, "require_contact", va.two_state.require_contact);
    va.two_state.restore_requires_no_contact =
        flag(a, "restore_requires_no_contact", va.two_state.restore_requires_no_contact);
    va.continuous.E_dead = a.number_or("e_dead", va.continuous.E_dead);
    va.continuous.E_span = a.number_or("e_span", va.continuous.E_span);
    va.continuous.tau_to_L = a.number_or("tau_to_l", va.continuous.tau_to_L);
    va.continuous.tau_to_H = a.number_or("tau_to_h", va.continuous.tau_to_H);
    va.trend_tau = a.number_or("trend_tau", va.trend_tau);
    va.contact_force = a.number_or("contact_force", va.contact_force);
    va.contact_release_time = a.number_or("contact_release_time", va.contact_release_time);
  }
  if (v.has("verdict")) {
    JsonView r = v.at("verdict");
    r.expect_object();
    r.only_keys({"position_bound", "velocity_bound", "force_bound", "window", "oscillation_amplitude", "min_reversals",
                 "oscillation_window", "force_oscillation_amplitude", "drift_velocity"});
    s.verdict.position_bound = r.number_or("position_bound", s.verdict.position_bound);
    s.verdict.velocity_bound = r.number_or("velocity_bound", s.verdict.velocity_bound);
    s.verdict.force_bound = r.number_or("force_bound", s.verdict.force_bound);
    s.verdict.window = r.number_or("window", s.verdict.window);
    s.verdict.oscillation_amplitude = r.number_or("oscillation_amplitude", s.verdict.oscillation_amplitude);
    s.verdict.min_reversals = integer(r, "min_reversals", s.verdict.min_reversals);
    s.verdict.oscillation_window = r.number_or("oscillation_window", s.verdict.oscillation_window);
    s.verdict.force_oscillation_amplitude =
        r.number_or("force_oscillation_amplitude", s.verdict.force_oscillation_amplitude);
    s.verdict.drift_velocity = r.number_or("drift_velocity", s.verdict.drift_velocity);
  }
  try {
    validate(s);
    // the runtime controllers validate their own configuration too: build them once
  } catch (const std::invalid_argument& e) {
    InputLocation where(file);
    throw InputError(where, std::string("invalid scenario: ") + e.what());
  }
  return s;
}

TeleopScenario load_scenario(const std::string& path) { return scenario_from_json(parse_json_file(path), path); }

Json scenario_to_json(const TeleopScenario& s) {
  Json j;
  j["format"] = "teletune-scenario";
  j["version"] = 1;
  j["name"] = s.name;
  j["description"] = s.description;
  j["duration"] = s.duration;
  j["sample_time"] = s.T;
  j["substeps"] = s.substeps;
  j["metrics_window"] = Json::array({s.metrics_start, json_number(s.metrics_end)});
  j["master"] = device_json(s.master, false);
  j["slave"] = s.slave_enabled ? device_json(s.slave, true) : Json(nullptr);
  j["channel"] = {{"delay", s.channel.delay},
                  {"delay_amplitude", s.channel.delay_amplitude},
                  {"delay_frequency", s.channel.delay_frequency},
                  {"kp", s.channel.kp},
                  {"kf", s.channel.kf}};
  if (s.wall.enabled)
    j["wall"] = {{"position", s.wall.position},     {"stiffness", s.wall.stiffness},
                 {"damping", s.wall.damping},       {"unilateral", s.wall.unilateral},
                 {"bounce_gap", s.wall.bounce_gap}, {"bounce_time", s.wall.bounce_time}};
  j["operator"] = {{"shape", to_string(s.op.shape)},
                   {"amplitude", s.op.amplitude},
                   {"offset", s.op.offset},
                   {"frequency", s.op.frequency},
                   {"start", s.op.start},
                   {"impedance", {{"m", s.op.mh}, {"b", s.op.bh}, {"k", s.op.kh}}}};
  const auto& va = s.adaptation;
  j["adaptation"] = {{"mode", to_string(va.mode)},
                     {"observer", to_string(va.observer)},
                     {"H", profile_json(va.two_state.H)},
                     {"L", profile_json(va.two_state.L)},
                     {"energy_threshold", va.two_state.E_bar},
                     {"recover_fraction", va.two_state.recover_fraction},
                     {"dwell", va.two_state.dwell},
                     {"require_contact", va.two_state.require_contact},
                     {"restore_requires_no_contact", va.two_state.restore_requires_no_contact},
                     {"e_dead", va.continuous.E_dead},
                     {"e_span", va.continuous.E_span},
                     {"tau_to_l", va.continuous.tau_to_L},
                     {"tau_to_h", va.continuous.tau_to_H},
                     {"trend_tau", va.trend_tau},
                     {"contact_force", va.contact_force},
                     {"contact_release_time", va.contact_release_time}};
  j["verdict"] = {{"position_bound", s.verdict.position_bound},
                  {"velocity_bound", s.verdict.velocity_bound},
                  {"force_bound", s.verdict.force_bound},
                  {"window", s.verdict.window},
                  {"oscillation_amplitude", s.verdict.oscillation_amplitude},
                  {"min_reversals", s.verdict.min_reversals},
                  {"oscillation_window", s.verdict.oscillation_window},
                  {"force_oscillation_amplitude", s.verdict.force_oscillation_amplitude},
                  {"drift_velocity", s.verdict.drift_velocity}};
  return j;
}

namespace {
/// The sliding controller of one device as the tuning file's "smc" section configures it.
void apply_smc_device(ControllerSpec& c, const tuning_file::SmcDevice& d) {
  using tuning_file::SmcLaw;
  c.estimate = d.estimate;
  c.integral_sliding = d.ismc;
  c.integral_limit = d.integral_limit;
  switch (d.law) {
    case SmcLaw::kSign: c.law.switching = control::Switching::kSign; break;
    case SmcLaw::kSaturation: c.law.switching = control::Switching::kSaturation; break;
    case SmcLaw::kSigmoid: c.law.switching = control::Switching::kSigmoid; break;
    default: break;
  }
  if (tuning_file::is_first_order(d.law)) {
    c.kind = d.predictive_delay ? ControllerKind::kPredictiveSmc : ControllerKind::kSmc;
    c.law.K = d.K;
    c.law.phi = d.law == SmcLaw::kSign ? c.law.phi : d.phi;
    c.law.delay_steps = d.predictive_delay.value_or(0);
  } else if (d.law == SmcLaw::kSuperTwisting) {
    c.kind = ControllerKind::kSta;
    c.law.k1 = d.k1;
    c.law.k2 = d.k2;
  } else {
    c.kind = ControllerKind::kSuboptimal;
    c.law.u_max = d.u_max;
    c.law.alpha_star = d.alpha_star;
    c.law.diff_order = d.diff_order;
    c.law.diff_lipschitz = d.diff_lipschitz;
  }
}
}  // namespace

void apply_tuning(TeleopScenario& s, const tuning_file::Tuning& t, char fixed_profile, const std::string& file) {
  s.T = t.sample_time;
  s.channel.kp = t.kp;
  s.channel.kf = t.kf;
  s.master.controller.target = {t.master.mm, t.master.bm, t.master.km};
  auto& va = s.adaptation;
  va.two_state.H = va.continuous.H = t.H.profile();
  va.two_state.L = va.continuous.L = t.L.profile();
  va.two_state.E_bar = t.switching.energy_threshold;
  va.two_state.recover_fraction = t.switching.recover_fraction;
  va.two_state.dwell = t.switching.dwell;
  va.continuous.E_dead = t.adaptation.e_dead;
  va.continuous.E_span = t.adaptation.e_span;
  va.continuous.tau_to_L = t.adaptation.tau_to_l;
  va.continuous.tau_to_H = t.adaptation.tau_to_h;
  const auto& p = fixed_profile == 'H' ? t.H : t.L;
  s.slave.controller.target = {p.ms, p.bs, p.ks};
  const tuning_file::SmcSection smc = tuning_file::smc_section(t, file);
  if (smc.master) apply_smc_device(s.master.controller, *smc.master);
  if (smc.slave) apply_smc_device(s.slave.controller, *smc.slave);
  auto rt = std::make_shared<TeleopScenario::Runtime>();
  rt->tuning = std::make_shared<const tuning_file::Tuning>(t);
  rt->file = file;
  rt->profile = fixed_profile == 'H' ? 'H' : 'L';
  s.runtime = std::move(rt);
}

std::string runtime_mismatch(const TeleopScenario& s) {
  if (!s.runtime || !s.runtime->tuning) return {};
  const tuning_file::Tuning& t = *s.runtime->tuning;
  auto same = [](const control::ImpedanceProfile& a, const control::ImpedanceProfile& b) {
    return a.ms == b.ms && a.bs == b.bs && a.ks == b.ks;
  };
  auto same_target = [](const control::ImpedanceTarget& a, const control::ImpedanceTarget& b) {
    return a.mbar == b.mbar && a.bbar == b.bbar && a.kbar == b.kbar;
  };
  if (s.T != t.sample_time) return "sample_time";
  if (s.channel.kp != t.kp) return "channel.kp";
  if (s.channel.kf != t.kf) return "channel.kf";
  if (!same_target(s.master.controller.target, {t.master.mm, t.master.bm, t.master.km})) return "master.controller.target";
  const auto& p = s.runtime->profile == 'H' ? t.H : t.L;
  if (!same_target(s.slave.controller.target, {p.ms, p.bs, p.ks})) return "slave.controller.target";
  const auto& va = s.adaptation;
  if (!same(va.two_state.H, t.H.profile()) || !same(va.continuous.H, t.H.profile())) return "adaptation.H";
  if (!same(va.two_state.L, t.L.profile()) || !same(va.continuous.L, t.L.profile())) return "adaptation.L";
  if (va.two_state.E_bar != t.switching.energy_threshold) return "adaptation.energy_threshold";
  if (va.two_state.recover_fraction != t.switching.recover_fraction) return "adaptation.recover_fraction";
  if (va.two_state.dwell != t.switching.dwell) return "adaptation.dwell";
  const control::TwoStateImpedanceConfig runtime_defaults{};  // the file has no key for these
  if (va.two_state.require_contact != runtime_defaults.require_contact) return "adaptation.require_contact";
  if (va.two_state.restore_requires_no_contact != runtime_defaults.restore_requires_no_contact)
    return "adaptation.restore_requires_no_contact";
  if (va.continuous.E_dead != t.adaptation.e_dead) return "adaptation.e_dead";
  if (va.continuous.E_span != t.adaptation.e_span) return "adaptation.e_span";
  if (va.continuous.tau_to_L != t.adaptation.tau_to_l) return "adaptation.tau_to_l";
  if (va.continuous.tau_to_H != t.adaptation.tau_to_h) return "adaptation.tau_to_h";
  return {};
}

const char* to_string(PlantDevice d) noexcept {
  switch (d) {
    case PlantDevice::kNone: return "none";
    case PlantDevice::kMaster: return "master";
    case PlantDevice::kSlave: return "slave";
    case PlantDevice::kBoth: return "both";
  }
  return "?";
}
bool plant_device_from_string(const std::string& s, PlantDevice& d) noexcept {
  for (PlantDevice v : {PlantDevice::kNone, PlantDevice::kMaster, PlantDevice::kSlave, PlantDevice::kBoth})
    if (s == to_string(v)) {
      d = v;
      return true;
    }
  return false;
}

namespace {
std::string g6(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
std::string poly(const std::vector<double>& c) {
  // built by appending (GCC 12 -Wrestrict on operator+ with a temporary)
  std::string out;
  const std::size_t n = c.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t p = n - 1 - i;
    const double a = c[i];
    if (a == 0.0 && n > 1) continue;
    if (out.empty()) {
      if (a < 0) out += '-';
    } else {
      out += a < 0 ? " - " : " + ";
    }
    const bool unit = p >= 1 && std::fabs(a) == 1.0;
    if (!unit) out += g6(std::fabs(a));
    if (p >= 1) {
      if (!unit) out += ' ';
      out += 's';
      if (p > 1) {
        out += '^';
        out += std::to_string(p);
      }
    }
  }
  if (out.empty()) out = "0";
  return out;
}
bool on(PlantDevice d, bool slave) {
  return d == PlantDevice::kBoth || d == (slave ? PlantDevice::kSlave : PlantDevice::kMaster);
}
}  // namespace

std::vector<std::string> apply_identified_plant(TeleopScenario& s, const tuning_file::Tuning& t,
                                                const IdentifiedPlantMap& map) {
  std::vector<std::string> lines;
  if (map.actuator != PlantDevice::kNone) {
    if (t.actuator.empty()) throw std::invalid_argument("the tuning file has no \"actuator\" section to simulate");
    const auto& a = t.actuator.front();
    if (a.model == "fir" || a.denominator.empty())
      throw std::invalid_argument("actuator joint " + std::to_string(a.joint) +
                                  ": an FIR model has no continuous filter to simulate (identify with --model first "
                                  "or second)");
    // dead time in seconds: delay_samples are controller samples at the file's sample time
    const double dead = a.delay_samples * t.sample_time;
    for (bool slave : {false, true}) {
      if (!on(map.actuator, slave) || (slave && !s.slave_enabled)) continue;
      DeviceSpec& d = slave ? s.slave : s.master;
      d.actuator.numerator = a.numerator;
      d.actuator.denominator = a.denominator;
      d.actuator.bandwidth = kInf;
      d.actuator.gain = 1.0;
      d.actuator.delay = dead;
      lines.push_back(std::string(slave ? "slave" : "master") + " actuator: identified " + a.model + " F(s) = (" +
                      poly(a.numerator) + ")/(" + poly(a.denominator) + "), dead time " +
                      std::to_string(a.delay_samples) + " x " + g6(t.sample_time) + " s = " + g6(dead) + " s (joint " +
                      std::to_string(a.joint) + ")");
    }
  }
  if (map.friction != PlantDevice::kNone) {
    if (t.friction.empty()) throw std::invalid_argument("the tuning file has no \"friction\" section to simulate");
    if (map.friction_kind == FrictionKind::kRotary && !(map.friction_radius > 0))
      throw std::invalid_argument("a rotary friction model [N m, rad] on a linear device needs a transmission radius > 0");
    const auto& f = t.friction.front();
    for (bool slave : {false, true}) {
      if (!on(map.friction, slave) || (slave && !s.slave_enabled)) continue;
      DeviceSpec& d = slave ? s.slave : s.master;
      d.friction.enabled = true;
      d.friction.kind = map.friction_kind;
      d.friction.radius = map.friction_kind == FrictionKind::kRotary ? map.friction_radius : 0.0;
      d.friction.model = f.model;
      const auto& p = f.model.positive;
      const auto& n = f.model.negative;
      if (map.friction_kind == FrictionKind::kRotary) {
        const double r = map.friction_radius;
        lines.push_back(std::string(slave ? "slave" : "master") + " friction: identified (B.4)/(B.7) of joint " +
                        std::to_string(f.joint) + " [N m, rad], rotary through r = " + g6(r) +
                        " m: f = tau(x/r, x'/r)/r, Coulomb +" + g6(p.tau_c / r) + "/" + g6(n.tau_c / r) +
                        " N, viscous " + g6(p.kappa / (r * r)) + "/" + g6(n.kappa / (r * r)) + " N s/m");
      } else {
        lines.push_back(std::string(slave ? "slave" : "master") + " friction: identified (B.4)/(B.7) of joint " +
                        std::to_string(f.joint) + " [N, m] (linear), Coulomb +" + g6(p.tau_c) + "/" + g6(n.tau_c) +
                        " N, viscous " + g6(p.kappa) + "/" + g6(n.kappa) + " N s/m");
      }
    }
  }
  return lines;
}

}  // namespace teletune::sim
