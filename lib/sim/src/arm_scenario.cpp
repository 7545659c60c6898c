#include "teletune/sim/arm_scenario.hpp"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::sim {
namespace {

namespace fs = std::filesystem;


Eigen::VectorXd vec(const JsonView& v, const std::string& key, std::size_t n) {
  const std::vector<double> x = v.numbers(key);
  if (x.size() != n) v.fail(fmt::format("expected {} values (one per joint), got {}", n, x.size()), key);
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

// The model file's path relative to the scenario file; with the file system loader it must exist.
std::string resolve(const JsonView& v, const std::string& key, const std::string& file, bool on_disk) {
  fs::path p(v.string(key));
  if (p.is_relative()) p = fs::path(file).parent_path() / p;
  if (on_disk && !fs::is_regular_file(p)) v.fail(fmt::format("arm model file '{}' not found", p.string()), key);
  return p.lexically_normal().string();
}

ArmModel load_with(const ArmModelLoader& load, const JsonView& v, const std::string& key, const std::string& path) {
  if (!load) return load_arm_model(path);
  try {
    return load(path);
  } catch (const std::out_of_range&) {
    v.fail(fmt::format("arm model file '{}' not found", path), key);
  }
  return {};
}

}  // namespace

bool is_arm_scenario(const Json& doc) {
  return doc.is_object() && doc.contains("format") && doc["format"] == kArmScenarioFormat;
}

ArmScenario arm_scenario_from_json(const Json& doc, const std::string& file) { return arm_scenario_from_json(doc, file, {}); }

ArmScenario arm_scenario_from_json(const Json& doc, const std::string& file, const ArmModelLoader& load) {
  JsonView v(doc, file);
  v.expect_object();
  v.only_keys({"format", "version", "name", "description", "arm", "model", "duration", "sample_time", "substeps",
               "controller", "reference", "q0", "qd0", "verdict"});
  if (v.string("format") != kArmScenarioFormat) v.fail(fmt::format("expected \"{}\"", kArmScenarioFormat), "format");
  if (v.has("version") && v.integer("version") != 1) v.fail("unsupported version (this teletune reads version 1)", "version");
  ArmScenario s;
  s.file = file;
  if (v.has("name")) s.name = v.string("name");
  if (v.has("description")) s.description = v.string("description");
  const bool on_disk = !load;
  s.plant_file = resolve(v, "arm", file, on_disk);
  s.plant = load_with(load, v, "arm", s.plant_file);
  s.model_file = s.plant_file;
  if (v.has("model")) {
    const JsonView m = v.at("model");
    m.expect_object();
    m.only_keys({"file", "inertial_scale", "nonlinear_scale"});
    if (m.has("file")) s.model_file = resolve(m, "file", file, on_disk);
    s.inertial_scale = m.number_or("inertial_scale", 1.0);
    if (!(s.inertial_scale > 0)) m.fail("expected a number > 0", "inertial_scale");
    s.nonlinear_scale = m.number_or("nonlinear_scale", 1.0);
    if (!(s.nonlinear_scale >= 0) || !std::isfinite(s.nonlinear_scale)) m.fail("expected a number >= 0", "nonlinear_scale");
  }
  s.model = s.model_file == s.plant_file ? s.plant : load_with(load, v.at("model"), "file", s.model_file);
  if (s.model.links.size() != s.plant.links.size())
    v.fail(fmt::format("the controller's model has {} joints, the arm {}", s.model.links.size(), s.plant.links.size()),
           "model");
  if (s.inertial_scale != 1.0) s.model = scaled_inertial(s.model, s.inertial_scale);
  const std::size_t n = s.plant.links.size();
  ArmSimOptions& o = s.options;
  o.model_nonlinear_scale = s.nonlinear_scale;
  o.duration = v.number_or("duration", o.duration);
  o.T = v.number_or("sample_time", o.T);
  if (v.has("substeps")) o.substeps = v.integer("substeps");
  if (v.has("controller")) {
    const JsonView c = v.at("controller");
    c.expect_object();
    c.only_keys({"kind", "kp", "kd", "Bbar", "Cbar", "gbar", "K", "phi", "switching", "k1", "k2", "integral_sliding",
                 "compensate_friction", "torque_limit"});
    if (c.has("kind") && !arm_controller_from_string(c.string("kind"), o.controller))
      c.fail("expected computed_torque, joint_smc or joint_impedance", "kind");
    o.kp = c.number_or("kp", o.kp);
    o.kd = c.number_or("kd", o.kd);
    o.smc_Bbar = c.number_or("Bbar", o.smc_Bbar);
    o.smc_Cbar = c.number_or("Cbar", o.smc_Cbar);
    o.smc_gbar = c.number_or("gbar", o.smc_gbar);
    o.smc_K = c.number_or("K", o.smc_K);
    o.smc_phi = c.number_or("phi", o.smc_phi);
    if (c.has("switching")) {
      const std::string sw = c.string("switching");
      if (sw == "super_twisting") o.smc_law = ArmSlidingLaw::kSuperTwisting;
      else if (!switching_from_string(sw, o.smc_switching))
        c.fail("expected sign, saturation, sigmoid or super_twisting", "switching");
    }
    o.smc_k1 = c.number_or("k1", o.smc_k1);
    o.smc_k2 = c.number_or("k2", o.smc_k2);
    if (!(o.smc_k1 >= 0) || !std::isfinite(o.smc_k1)) c.fail("expected a number >= 0", "k1");
    if (!(o.smc_k2 >= 0) || !std::isfinite(o.smc_k2)) c.fail("expected a number >= 0", "k2");
    if (c.has("integral_sliding")) o.smc_integral_sliding = c.boolean("integral_sliding");
    if (c.has("compensate_friction")) o.compensate_friction = c.boolean("compensate_friction");
    o.torque_limit = c.number_or_inf("torque_limit", o.torque_limit);
  }
  const JsonView r = v.at("reference");
  r.expect_object();
  s.reference_shape = r.has("shape") ? r.string("shape") : "sine";
  if (s.reference_shape == "sine") {
    r.only_keys({"shape", "center", "amplitude", "frequency"});
    s.center = r.has("center") ? vec(r, "center", n) : Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    s.amplitude = vec(r, "amplitude", n);
    s.frequency = r.number_or("frequency", s.frequency);
    if (!(s.frequency >= 0)) r.fail("expected a number >= 0 [Hz]", "frequency");
  } else if (s.reference_shape == "quintic") {
    r.only_keys({"shape", "from", "to", "duration"});
    s.from = vec(r, "from", n);
    s.to = vec(r, "to", n);
    s.move_duration = r.number_or("duration", s.move_duration);
    if (!(s.move_duration > 0)) r.fail("expected a number > 0 [s]", "duration");
  } else {
    r.fail("expected \"sine\" or \"quintic\"", "shape");
  }
  if (v.has("q0")) o.q0 = vec(v, "q0", n);
  if (v.has("qd0")) o.qd0 = vec(v, "qd0", n);
  if (v.has("verdict")) {
    const JsonView vd = v.at("verdict");
    vd.expect_object();
    vd.only_keys({"max_error"});
    s.max_error = vd.number_or_inf("max_error", s.max_error);
    if (!(s.max_error > 0)) vd.fail("expected a number > 0 or null", "max_error");
  }
  try {
    validate(o);
  } catch (const std::invalid_argument& e) {
    throw InputError(InputLocation(file), std::string("invalid arm scenario: ") + e.what());
  }
  return s;
}

ExperimentResult run_arm_scenario(const ArmScenario& s, double duration_scale) {
  ArmSimOptions o = s.options;
  o.duration *= duration_scale;
  const KdlArm plant(s.plant), model(s.model);
  const JointReference ref = s.reference_shape == "quintic" ? quintic_reference(s.from, s.to, s.move_duration)
                                                            : sine_reference(s.center, s.amplitude, s.frequency);
  ArmSimResult a = simulate_arm(plant, model, ref, o);
  ExperimentResult r;
  r.name = s.name;
  r.title = s.description.empty() ? s.name : s.description;
  r.reference = "arm scenario file";
  Run run;
  run.name = s.name;
  run.metrics = {{"rms_error", a.rms_error},           {"max_error", a.max_error},
                 {"max_torque", a.max_torque},         {"saturated_steps", a.saturated_steps},
                 {"diverged", a.diverged},             {"controller", to_string(o.controller)},
                 {"joints", s.plant.links.size()},     {"inertial_scale", s.inertial_scale},
                 {"nonlinear_scale", s.nonlinear_scale}};
  if (o.controller == ArmControllerKind::kJointSmc)
    run.metrics["sliding_law"] = o.smc_law == ArmSlidingLaw::kSuperTwisting ? "super_twisting" : "first_order";
  if (a.diverged) {
    run.verdict = Verdict::kUnstable;
    run.verdict_reason = "the state became non-finite (diverged)";
  } else if (a.max_error > s.max_error) {
    run.verdict = Verdict::kUnstable;
    run.verdict_reason = fmt::format("max |q_ref - q| = {:.4g} exceeds verdict.max_error = {:.4g}", a.max_error, s.max_error);
  } else {
    run.verdict_reason = fmt::format("finite, max |q_ref - q| = {:.4g}", a.max_error);
  }
  run.trace = std::move(a.trace);
  r.verdict = run.verdict;
  r.verdict_reason = run.verdict_reason;
  PlotSpec pe{"joint tracking error", "t [s]", "q_ref - q [rad | m]", {}, {}};
  PlotSpec pt{"joint torques", "t [s]", "tau [N m | N]", {}, {}};
  for (std::size_t i = 1; i <= s.plant.links.size(); ++i) {
    pe.series.push_back({0, fmt::format("e{}", i), fmt::format("joint {}", i)});
    pt.series.push_back({0, fmt::format("tau{}", i), fmt::format("joint {}", i)});
  }
  r.plots = {pe, pt};
  r.runs.push_back(std::move(run));
  return r;
}

}  // namespace teletune::sim
