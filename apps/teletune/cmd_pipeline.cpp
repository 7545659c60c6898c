// teletune pipeline: from a folder of logs to a validated tuning file and a report, in one command.
//
// The pipeline is a sequence of ordinary teletune commands (tune, stability, identify actuator,
// identify friction, smc-gains, simulate), each run in-process through run_cli() exactly as if
// typed, with its options taken from the folder's manifest (pipeline.json, docs/pipeline.md).
// Each step extends the previous step's tuning file; every intermediate file, the step's JSON
// result and its plots are kept in the report folder, and report.md says what each step did.
// What the pipeline adds on its own is only the glue: the SMC design inputs it derives from the
// identification results (disturbance bound, perturbation rate, Levant Lipschitz constant,
// predictive delay), documented in the report with their sources.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "commands.hpp"
#include "system_options.hpp"
#include "teletune/control/friction_ff.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/json.hpp"
#include "teletune/core/provenance.hpp"
#include "teletune/sim/scenario.hpp"

namespace teletune::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kManifestFormat = "teletune-pipeline";
constexpr int kManifestVersion = 1;
constexpr const char* kReportMarker = ".teletune-pipeline-report";

/// Redirects file descriptor 1 (std::cout and stdout alike) into a temporary file while a step
/// runs, so the step's --json result can be read back and the pipeline's own stdout stays clean.
class StdoutCapture {
 public:
  StdoutCapture() {
    std::cout.flush();
    std::fflush(stdout);
    file_ = std::tmpfile();
    if (!file_) throw ComputationError("cannot create a temporary file to capture a step's output");
    saved_ = ::dup(1);
    if (saved_ < 0 || ::dup2(::fileno(file_), 1) < 0) {
      std::fclose(file_);
      throw ComputationError("cannot redirect standard output for a pipeline step");
    }
  }
  StdoutCapture(const StdoutCapture&) = delete;
  StdoutCapture& operator=(const StdoutCapture&) = delete;
  ~StdoutCapture() {
    restore();
    if (file_) std::fclose(file_);
  }
  std::string finish() {
    restore();
    std::string out;
    std::rewind(file_);
    char buf[65536];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, file_)) > 0;) out.append(buf, n);
    std::fclose(file_);
    file_ = nullptr;
    return out;
  }

 private:
  void restore() {
    if (saved_ < 0) return;
    std::cout.flush();
    std::fflush(stdout);
    ::dup2(saved_, 1);
    ::close(saved_);
    saved_ = -1;
  }
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

std::string quote_arg(const std::string& a) {
  if (!a.empty() && a.find_first_of(" \t\"'$\\*?;&|<>()") == std::string::npos) return a;
  std::string q = "'";
  for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
std::string join_command(const std::vector<std::string>& args) {
  std::string s;
  for (const auto& a : args) s += (s.empty() ? "" : " ") + quote_arg(a);
  return s;
}

std::string fmt_num(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string("none"); }
/// A computed number (a sum of delays, a sample time) as an option value or in text without float
/// noise: rounded to 12 significant digits, then written in shortest round-trip form
/// (0.1 + 0.004 is "0.104", not "0.10400000000000001").
std::string clean_num(double v) {
  if (!std::isfinite(v)) return fmt::format("{}", v);
  return fmt::format("{}", std::stod(fmt::format("{:.12g}", v)));
}

struct StepRecord {
  std::string name, title, command;
  int exit_code = 0;
  double seconds = 0;
  Json result;  ///< the step's --json output (null if it wrote none)
  // validation runs only
  std::string run_label;  ///< "fixed L", "fixed H", "switching"
  bool gated = true;      ///< an unstable verdict refuses the tuning (false: reported only)
  double delay = NAN;     ///< the run's network delay d [s]
  std::vector<std::string> plant;  ///< the identified models in the run's plant
};

/// Which device of the teleoperation system a log belongs to and in which units it was taken
/// (manifest keys "device", "kind", "radius" of the actuator and friction sections).
struct LogDevice {
  bool given = false;
  sim::PlantDevice device = sim::PlantDevice::kNone;
  sim::FrictionKind kind = sim::FrictionKind::kRotary;
  double radius = 0.0;  ///< [m], rotary logs only
  std::string path;     ///< manifest JSON path of the section
};

/// A manifest section (the options of one teletune command).
struct Section {
  const Json* json = nullptr;  ///< null when the manifest has no such section
  std::string path;            ///< JSON path, e.g. "/tune"
};

class Pipeline {
 public:
  std::string dir = "data", manifest_file, output = "tuning.json", report = "pipeline-report";
  std::optional<double> delay;
  double duration_scale = 1.0;
  bool quiet = false, json = false;

  int run() {
    const auto t0 = std::chrono::steady_clock::now();
    if (manifest_file.empty()) manifest_file = (fs::path(dir) / "pipeline.json").string();
    if (!fs::is_regular_file(manifest_file))
      throw UsageError(fmt::format("no pipeline manifest '{}' (a folder of logs needs a pipeline.json, see "
                                   "docs/pipeline.md; or give --manifest)",
                                   manifest_file));
    base_ = fs::path(manifest_file).parent_path();
    manifest_ = parse_json_file(manifest_file);
    check_manifest();
    inputs_.push_back(manifest_file);
    refuse_overwrite_of_inputs(output, inputs_, "-o");
    prepare_report_dir();
    try {
      int rc = 0;
      try {
        rc = run_steps();
      } catch (const Error& e) {
        // a refusal (bad manifest content, inconsistent units, a scenario that does not load):
        // the report says why, then the error ends the pipeline with its own exit code
        failure_ = fmt::format("refused: {}", e.what());
        finish_report(static_cast<int>(e.code()), t0, /*print=*/false);
        throw;
      }
      finish_report(rc, t0);
      return rc;
    } catch (...) {
      std::error_code ec;
      fs::remove_all(work_, ec);
      forget_temporary_output(work_);
      throw;
    }
  }

 private:
  // ---- manifest -------------------------------------------------------------------------------
  void check_manifest() {
    JsonView m(manifest_, manifest_file);
    m.expect_object();
    m.only_keys({"format", "version", "description", "tune", "actuator", "friction", "smc", "validate"});
    if (m.has("format") && m.string("format") != kManifestFormat)
      m.fail(fmt::format("expected \"{}\"", kManifestFormat), "format");
    if (m.has("version") && m.integer("version") != kManifestVersion)
      m.fail(fmt::format("unsupported version (this teletune reads version {})", kManifestVersion), "version");
    if (!m.has("tune")) m.fail("missing the \"tune\" section (the options of teletune tune)");
    for (const char* k : {"tune", "actuator", "friction", "smc", "validate"})
      if (m.has(k)) m.at(k).expect_object();
  }
  /// The device keys of a log section: "device" (master, slave or both), "kind" (rotary: a joint,
  /// torques in N m and angles in rad; linear: N and m) and, for a rotary friction log on the
  /// linear 1-DOF devices, the transmission "radius" [m] (x = r q, f = tau / r). Inconsistent or
  /// missing units are refused (InputError, exit 3, naming the manifest path).
  LogDevice log_device(const Section& sec, bool needs_radius) const {
    LogDevice d;
    d.path = sec.path;
    if (!sec.json) return d;
    JsonView v(*sec.json, manifest_file, sec.path);
    const char* what = needs_radius ? "friction" : "actuator";
    if (!v.has("device"))
      v.fail(fmt::format("missing \"device\": which device the {} log belongs to (\"master\", \"slave\" or \"both\"), "
                         "with its \"kind\" (\"rotary\" or \"linear\"){}; see docs/pipeline.md (manifests written before "
                         "these keys are refused rather than guessed)",
                         what, needs_radius ? " and, for a rotary log, the transmission \"radius\" [m]" : ""));
    const std::string dev = v.string("device");
    if (!sim::plant_device_from_string(dev, d.device) || d.device == sim::PlantDevice::kNone)
      v.fail(fmt::format("unknown device '{}' (expected master, slave or both)", dev), "device");
    if (!v.has("kind")) v.fail("missing \"kind\": \"rotary\" (a joint: N m, rad) or \"linear\" (N, m)");
    const std::string kind = v.string("kind");
    if (!sim::friction_kind_from_string(kind, d.kind))
      v.fail(fmt::format("unknown kind '{}' (expected rotary or linear)", kind), "kind");
    if (d.kind == sim::FrictionKind::kLinear && v.has("radius"))
      v.fail("a linear log [N, m] has no transmission radius: inconsistent units (give kind \"rotary\" for a joint "
             "log served through a radius)",
             "radius");
    if (d.kind == sim::FrictionKind::kRotary && v.has("radius")) {
      d.radius = v.number("radius");
      if (!(d.radius > 0)) v.fail("expected a transmission radius > 0 [m]", "radius");
    }
    if (needs_radius && d.kind == sim::FrictionKind::kRotary && !v.has("radius"))
      v.fail("a rotary friction log [N m, rad] on the linear devices of the teleoperation system [N, m, kg] needs the "
             "transmission \"radius\" [m] (f = tau / r, x = r q): without it N m would be divided by kg");
    d.given = true;
    return d;
  }
  static std::string device_label(const LogDevice& d) {
    std::string s = fmt::format("{} device, {} log", sim::to_string(d.device), sim::to_string(d.kind));
    if (d.kind == sim::FrictionKind::kRotary && d.radius > 0) s += fmt::format(", r = {} m", clean_num(d.radius));
    return s;
  }

  Section section(const std::string& key) const {
    auto it = manifest_.find(key);
    if (it == manifest_.end() || it->is_null()) return {nullptr, "/" + key};
    return {&*it, "/" + key};
  }

  /// Options of one command from a manifest section: "key": value becomes --key value (numbers in
  /// shortest round-trip form, arrays joined by commas, true a bare flag, false omitted). Keys in
  /// `path_keys` are files, resolved relative to the manifest's folder and recorded as inputs.
  /// Keys in `reserved` are set by the pipeline and rejected; keys in `own` are the pipeline's
  /// own (not passed on).
  std::vector<std::string> options_of(const Section& sec, const std::set<std::string>& path_keys,
                                      const std::set<std::string>& reserved,
                                      const std::set<std::string>& own = {}) {
    std::vector<std::string> args;
    if (!sec.json) return args;
    JsonView v(*sec.json, manifest_file, sec.path);
    for (const auto& [key, val] : sec.json->items()) {
      if (own.count(key)) continue;
      if (reserved.count(key) || key == "help" || key == "h")
        v.fail(fmt::format("'{}' is set by the pipeline itself and cannot be given here", key), key);
      if (key.empty() || key.front() == '-') v.fail("option names are written without leading dashes", key);
      const std::string opt = "--" + key;
      std::string value;
      if (val.is_boolean()) {
        if (val.get<bool>()) args.push_back(opt);
        continue;
      } else if (val.is_number()) {
        const double d = val.get<double>();
        if (!std::isfinite(d)) v.fail("expected a finite number", key);
        value = val.is_number_integer() ? val.dump() : fmt::format("{}", d);
      } else if (val.is_string()) {
        value = val.get<std::string>();
        if (path_keys.count(key)) {
          fs::path p(value);
          if (p.is_relative()) p = base_ / p;
          value = p.lexically_normal().string();
          if (!fs::is_regular_file(value)) v.fail(fmt::format("file '{}' not found", value), key);
          inputs_.push_back(value);
        }
      } else if (val.is_array()) {
        for (std::size_t i = 0; i < val.size(); ++i) {
          if (!val[i].is_number() && !val[i].is_string()) v.at(key).fail("expected numbers or strings", std::to_string(i));
          value += (i ? "," : "") + (val[i].is_string() ? val[i].get<std::string>() : fmt::format("{}", val[i].get<double>()));
        }
      } else {
        v.fail("expected a number, string, boolean or array", key);
      }
      args.push_back(opt);
      args.push_back(value);
    }
    return args;
  }

  // ---- report folder --------------------------------------------------------------------------
  void prepare_report_dir() {
    if (fs::exists(report) && !fs::exists(fs::path(report) / kReportMarker))
      throw UsageError(fmt::format("--report '{}' exists and is not a pipeline report folder (no {}): "
                                   "refusing to replace it",
                                   report, kReportMarker));
    work_ = fs::path(report).string() + fmt::format(".partial-{}", ::getpid());
    std::error_code ec;
    fs::remove_all(work_, ec);
    // Registered: an interrupt that does not unwind (the CLI's watchdog) removes the folder too.
    create_temporary_output(work_, [&] { fs::create_directories(fs::path(work_) / "steps", ec); });
    if (ec) forget_temporary_output(work_);
    if (ec) throw UsageError(fmt::format("cannot create the report folder '{}': {}", work_, ec.message()));
  }
  std::string in_work(const std::string& rel) const { return (fs::path(work_) / rel).string(); }

  // ---- running steps --------------------------------------------------------------------------
  /// Runs one command; returns its exit code. The step's JSON result is parsed from its stdout.
  int step(const std::string& name, const std::string& title, std::vector<std::string> args) {
    check_interrupted();
    ++step_no_;
    StepRecord r;
    r.name = name;
    r.title = title;
    args.insert(args.begin(), "teletune");
    r.command = join_command(args);
    // Intermediate paths are shown relative to the published report folder.
    const std::string work_prefix = work_ + "/";
    for (std::size_t p; (p = r.command.find(work_prefix)) != std::string::npos;)
      r.command.replace(p, work_prefix.size(), report + "/");
    if (!quiet) std::cerr << fmt::format("teletune pipeline: [{}] {}\n", step_no_, title);
    const auto t0 = std::chrono::steady_clock::now();
    std::string out;
    {
      StdoutCapture cap;
      r.exit_code = run_cli(args);
      out = cap.finish();
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r.exit_code >= 128) throw Interrupted(r.exit_code - 128);
    try {
      if (!out.empty()) r.result = Json::parse(out);
    } catch (const std::exception&) {
      r.result = Json();
    }
    write_file_atomically(in_work(fmt::format("steps/{}_{}.out.json", step_no_, name)),
                          r.result.is_null() ? out : r.result.dump(2) + "\n");
    steps_.push_back(r);
    return r.exit_code;
  }
  /// Maps a failed step to the pipeline's exit: a bad command line built from the manifest is a
  /// bad manifest (3); other codes pass through.
  int fail_step(const std::string& section_path) {
    const StepRecord& r = steps_.back();
    std::cerr << fmt::format("teletune pipeline: step '{}' failed with exit {} (options from {} {})\n", r.name,
                             r.exit_code, manifest_file, section_path);
    failure_ = fmt::format("step '{}' failed with exit {}", r.name, r.exit_code);
    return r.exit_code == static_cast<int>(ExitCode::kBadCommandLine) ? static_cast<int>(ExitCode::kBadInput)
                                                                       : r.exit_code;
  }

  int run_steps() {
    // which device each log belongs to, in which units (refused before any step runs)
    act_dev_ = log_device(section("actuator"), false);
    fr_dev_ = log_device(section("friction"), true);
    // 1. tune
    const Section tune = section("tune");
    std::vector<std::string> a = {"tune"};
    auto topts = options_of(tune, {}, {"o", "output", "json", "q", "quiet", "delays", "format", "threads"});
    if (delay) {
      for (std::size_t i = 0; i + 1 < topts.size(); ++i)
        if (topts[i] == "--delay") topts.erase(topts.begin() + static_cast<long>(i), topts.begin() + static_cast<long>(i) + 2);
      topts.insert(topts.end(), {"--delay", clean_num(*delay)});
    }
    a.insert(a.end(), topts.begin(), topts.end());
    std::string current = in_work("steps/1_tune.json");
    a.insert(a.end(), {"-o", current, "--json", "-q"});
    int rc = step("tune", "tune the stable band (4.23) and profiles L/H", a);
    if (rc == static_cast<int>(ExitCode::kNegativeVerdict)) {
      failure_ = "the tuning optimum is not absolutely stable at this delay (tune exit 4)";
      return rc;
    }
    if (rc != 0) return fail_step(tune.path);
    const tuning_file::Tuning t0 = tuning_file::load_tuning(current);

    // 2. stability curve of profile L (the Llewellyn plot of the report)
    {
      std::vector<std::string> s = {"stability", "--mm", fmt::format("{}", t0.master.mm), "--bm",
                                    fmt::format("{}", t0.master.bm), "--km", fmt::format("{}", t0.master.km),
                                    "--ms", fmt::format("{}", t0.L.ms), "--bs", fmt::format("{}", t0.L.bs),
                                    "--ks", fmt::format("{}", t0.L.ks), "--kp", fmt::format("{}", t0.kp),
                                    "--kf", fmt::format("{}", t0.kf), "--delay",
                                    clean_num(t0.design_delay + t0.sample_time), "--plot",
                                    in_work("stability_L.png"), "--json"};
      rc = step("stability", "Llewellyn curve of profile L at d + T", s);
      if (rc != 0 && rc != static_cast<int>(ExitCode::kNegativeVerdict)) return fail_step("/tune");
      figures_["stability"] = "stability_L.png";
    }
    // 2b. transparency of profile L in the tune step's environment (|Zt|, |Kt| and the Nyquist of Zt)
    {
      double be = 100, ke = 6e5;  // the tune defaults
      if (const Json& j = steps_.front().result; j.is_object() && j.contains("analysis") &&
                                                 j["analysis"].contains("environment")) {
        be = j["analysis"]["environment"].value("be", be);
        ke = j["analysis"]["environment"].value("ke", ke);
      }
      std::vector<std::string> s = {"transparency", "--mm", fmt::format("{}", t0.master.mm), "--bm",
                                    fmt::format("{}", t0.master.bm), "--km", fmt::format("{}", t0.master.km),
                                    "--ms", fmt::format("{}", t0.L.ms), "--bs", fmt::format("{}", t0.L.bs),
                                    "--ks", fmt::format("{}", t0.L.ks), "--kp", fmt::format("{}", t0.kp),
                                    "--kf", fmt::format("{}", t0.kf), "--be", clean_num(be), "--ke", clean_num(ke),
                                    "--plot", in_work("transparency_L.png"), "--json"};
      rc = step("transparency", "transmitted impedance and force fidelity of profile L", s);
      if (rc != 0) return fail_step("/tune");
      figures_["transparency"] = "transparency_L.png";
    }

    // 3. identify actuator
    const Section act = section("actuator");
    if (act.json) {
      std::vector<std::string> s = {"identify", "actuator"};
      auto o = options_of(act, {"log", "validate"}, {"tuning", "o", "out", "json", "plot", "curve"},
                          {"device", "kind", "radius"});
      s.insert(s.end(), o.begin(), o.end());
      const std::string next = in_work("steps/3_actuator.json");
      s.insert(s.end(), {"--tuning", current, "-o", next, "--json", "--plot", in_work("actuator.png")});
      rc = step("identify-actuator", "identify the actuator input filter (6.3.1)", s);
      if (rc != 0) return fail_step(act.path);
      current = next;
      figures_["actuator"] = "actuator.png";
    }

    // 4. identify friction
    const Section fr = section("friction");
    if (fr.json) {
      std::vector<std::string> s = {"identify", "friction"};
      auto o = options_of(fr, {"log", "elastic-log", "validate"}, {"tuning", "o", "out", "json", "plot", "curve"},
                          {"device", "kind", "radius"});
      s.insert(s.end(), o.begin(), o.end());
      const std::string next = in_work("steps/4_friction.json");
      s.insert(s.end(), {"--tuning", current, "-o", next, "--json", "--plot", in_work("friction.png")});
      rc = step("identify-friction", "identify the joint friction (appendix B)", s);
      if (rc != 0) return fail_step(fr.path);
      current = next;
      figures_["friction"] = "friction.png";
    }

    // 5. smc gains
    const Section smc = section("smc");
    if (smc.json) {
      std::vector<std::string> s = {"smc-gains"};
      auto o = options_of(smc, {}, {"tuning", "o", "output", "json", "q", "quiet"}, {"predictive"});
      s.insert(s.end(), o.begin(), o.end());
      derive_smc_inputs(smc, current, s);
      const std::string next = in_work("steps/5_smc.json");
      s.insert(s.end(), {"--tuning", current, "-o", next, "--json", "-q"});
      rc = step("smc-gains", "sliding-mode gains from the bounds (3.48), Levant's conditions", s);
      if (rc != 0) return fail_step(smc.path);
      current = next;
    }
    final_tuning_ = current;

    // 6. validation in closed loop
    const int verdict = validate_scenarios(current);
    if (verdict != 0) return verdict;
    // the validated tuning file
    write_file_atomically(output, read_text_file(current), inputs_);
    return 0;
  }

  // ---- closed-loop validation -----------------------------------------------------------------
  /// Every validation scenario runs with the design delay d of the tuning file as its network delay
  /// and the identified actuator and friction in its plant (a scenario file written into steps/),
  /// three times: fixed L, fixed H and switching (two-state adaptation between H and L). Fixed L
  /// and switching are gated (an unstable verdict, including a sustained oscillation, refuses the
  /// tuning); fixed H is by design not absolutely stable under delay, so its verdict is reported,
  /// not gated. Without a successful identification of both the actuator and the friction the
  /// result is "not validated" (exit 4): the plant would not be the robot the logs came from.
  int validate_scenarios(const std::string& current) {
    const Section val = section("validate");
    if (!val.json) {
      failure_ = fmt::format("the manifest has no \"validate\" section ({} /validate): nothing was simulated", manifest_file);
      return static_cast<int>(ExitCode::kNegativeVerdict);
    }
    JsonView v(*val.json, manifest_file, val.path);
    v.only_keys({"scenarios", "profiles", "duration-scale"});
    if (v.has("profiles")) {
      // deprecated: the pipeline always runs fixed L, fixed H and switching
      for (std::size_t i = 0; i < v.at("profiles").size(); ++i) {
        const Json& p = val.json->at("profiles").at(i);
        if (!p.is_string() || (p != "L" && p != "H" && p != "switching"))
          v.at("profiles").fail("expected \"L\", \"H\" or \"switching\"", std::to_string(i));
      }
      std::cerr << fmt::format("teletune pipeline: warning: {} {}/profiles is deprecated and ignored: every scenario "
                               "runs fixed L, fixed H and switching\n",
                               manifest_file, val.path);
    }
    double scale = duration_scale;
    if (auto ds = v.optional_number("duration-scale")) {
      if (!(*ds > 0 && *ds <= 1)) v.fail("expected a number in (0, 1]", "duration-scale");
      scale *= *ds;
    }
    const tuning_file::Tuning tun = tuning_file::load_tuning(current);
    validation_delay_ = tun.design_delay;
    // the identified plant, from the steps that succeeded
    sim::IdentifiedPlantMap map;
    std::vector<std::string> missing;
    if (act_dev_.given && !tun.actuator.empty())
      map.actuator = act_dev_.device;
    else
      missing.push_back("the actuator (manifest section /actuator)");
    if (fr_dev_.given && !tun.friction.empty()) {
      map.friction = fr_dev_.device;
      map.friction_kind = fr_dev_.kind;
      map.friction_radius = fr_dev_.radius;
    } else {
      missing.push_back("the friction (manifest section /friction)");
    }
    int verdict = 0;
    const JsonView sc = v.at("scenarios");
    for (std::size_t i = 0; i < sc.size(); ++i) {
      const Json& e = val.json->at("scenarios").at(i);
      if (!e.is_string()) sc.fail("expected a scenario file", std::to_string(i));
      fs::path p(e.get<std::string>());
      if (p.is_relative()) p = base_ / p;
      if (!fs::is_regular_file(p)) sc.fail(fmt::format("scenario file '{}' not found", p.string()), std::to_string(i));
      inputs_.push_back(p.string());
      // the scenario as validated: design delay, identified plant
      sim::TeleopScenario scen = sim::load_scenario(p.lexically_normal().string());
      const double file_delay = scen.channel.delay;
      scen.channel.delay = tun.design_delay;
      std::vector<std::string> plant;
      try {
        plant = sim::apply_identified_plant(scen, tun, map);
      } catch (const std::invalid_argument& ex) {
        throw InputError(InputLocation(manifest_file), fmt::format("{}: {}", val.path, ex.what()));
      }
      if (file_delay != tun.design_delay)
        plant.insert(plant.begin(), fmt::format("network delay d = {} s, the design delay (the scenario file has {} s)",
                                                clean_num(tun.design_delay), clean_num(file_delay)));
      // the identified friction and filter may be stiffer than the file's integrator grid
      scen.T = tun.sample_time;
      scen.substeps = std::max(scen.substeps, sim::min_substeps(scen));
      const std::string stem = p.stem().string();
      const std::string scen_file = in_work(fmt::format("steps/{}_{}.scenario.json", step_no_ + 1, stem));
      write_file_atomically(scen_file, sim::scenario_to_json(scen).dump(2) + "\n");
      struct RunKind {
        const char *profile, *label, *key;
        bool gated;
      };
      for (const RunKind& k : {RunKind{"L", "fixed L", "L", true}, RunKind{"H", "fixed H", "H", false},
                               RunKind{"switching", "switching", "switching", true}}) {
        const std::string fig = "sim_" + stem + "_" + k.key;
        std::vector<std::string> s = {"simulate", scen_file, "--tuning", current, "--profile", k.profile, "--json",
                                      "--plot", in_work(fig + ".png"), "--duration-scale", clean_num(scale)};
        const int rc = step("simulate", fmt::format("closed-loop validation: {}, {}, d = {} s", p.filename().string(),
                                                    k.label, clean_num(tun.design_delay)),
                            s);
        StepRecord& r = steps_.back();
        r.name = "simulate " + stem + "_" + k.key;
        r.run_label = k.label;
        r.gated = k.gated;
        r.delay = tun.design_delay;
        r.plant = plant;
        figures_[fig] = fig + ".png";
        if (rc == static_cast<int>(ExitCode::kNegativeVerdict)) {
          if (!k.gated) continue;  // fixed H: reported, not gated
          if (verdict == 0)
            failure_ = fmt::format("closed-loop validation found the tuning unstable ({}, {}, d = {} s)",
                                   p.filename().string(), k.label, clean_num(tun.design_delay));
          verdict = rc;
        } else if (rc != 0) {
          return fail_step(val.path);
        }
      }
    }
    if (verdict != 0) return verdict;
    if (!missing.empty()) {
      std::string m;
      for (const auto& x : missing) m += (m.empty() ? "" : " and ") + x;
      failure_ = fmt::format("{} {} not identified, so the validation plant is not the robot the logs came from",
                             m, missing.size() > 1 ? "were" : "was");
      return static_cast<int>(ExitCode::kNegativeVerdict);
    }
    return 0;
  }

  // ---- derived SMC design inputs --------------------------------------------------------------
  /// True if the smc section (or the command line being built) sets --NAME for `dev` (or for both).
  static bool sets(const Json& smc, const std::string& dev, const std::string& name) {
    return smc.contains(name) || smc.contains(dev + "-" + name);
  }
  static std::optional<double> number_for(const Json& smc, const std::string& dev, const std::string& name) {
    for (const std::string& k : {dev + "-" + name, name})
      if (smc.contains(k) && smc.at(k).is_number()) return smc.at(k).get<double>();
    return std::nullopt;
  }

  void derive_smc_inputs(const Section& smc, const std::string& tuning_path, std::vector<std::string>& args) {
    const Json& s = *smc.json;
    const tuning_file::Tuning t = tuning_file::load_tuning(tuning_path);
    const double safety = s.contains("safety-factor") && s.at("safety-factor").is_number()
                              ? s.at("safety-factor").get<double>()
                              : 1.5;
    // The friction residual after compensation: the largest |measured - model| on the
    // validation log (or the fit's when no validation log was given), over the joints.
    std::optional<double> residual;
    std::string residual_src;
    std::optional<double> rate_force, lipschitz;
    std::string signal_src;
    for (const auto& r : steps_) {
      if (r.name != "identify-friction" || !r.result.is_object()) continue;
      for (const auto& j : r.result.value("joints", Json::array())) {
        double v = NAN;
        if (j.contains("validation") && j["validation"].contains("max_abs")) {
          v = j["validation"]["max_abs"].get<double>();
          residual_src = "largest absolute friction residual (measured - model) on the validation log";
        }
        if (std::isfinite(v)) residual = std::max(residual.value_or(0.0), v);
      }
    }
    if (!t.friction.empty()) signal_bounds(t.friction.front().model, rate_force, lipschitz, signal_src);
    std::optional<int> dead_time;
    if (!t.actuator.empty()) dead_time = t.actuator.front().delay_samples;

    const std::string devices = s.contains("devices") && s.at("devices").is_string() ? s.at("devices").get<std::string>()
                                                                                     : "master,slave";
    // Units: the friction log is a joint [N m, rad] served through radius r (kind rotary) or a
    // linear axis [N, m]; the devices are linear [N, m, kg]: force = torque / r, x''' = r q'''.
    const bool rotary = fr_dev_.kind == sim::FrictionKind::kRotary;
    const double r = rotary ? fr_dev_.radius : 1.0;
    const std::string tq = rotary ? "N m" : "N";
    auto to_force = [&](double v, const std::string& unit) {
      const std::string per = unit.size() > 2 && unit.compare(unit.size() - 2, 2, "/s") == 0 ? "/s" : "";
      return rotary ? fmt::format("{} {} / r = {} m = {} N{}", fmt_num(v), unit, clean_num(r), fmt_num(v / r), per)
                    : fmt::format("{} N{}", fmt_num(v), per);
    };
    auto on = [](sim::PlantDevice d, const std::string& dev) {
      return d == sim::PlantDevice::kBoth ||
             (dev == "master" ? d == sim::PlantDevice::kMaster : d == sim::PlantDevice::kSlave);
    };
    for (const std::string dev : {"master", "slave"}) {
      if (devices.find(dev) == std::string::npos) continue;
      const auto m_hat = number_for(s, dev, "m-hat");
      if (!m_hat || !(*m_hat > 0)) continue;  // smc-gains reports the missing estimate
      auto add = [&](const std::string& name, double value, const std::string& why) {
        args.insert(args.end(), {"--" + dev + "-" + name, clean_num(value)});
        derived_.push_back({{"device", dev}, {"option", name}, {"value", value}, {"source", why}});
      };
      // friction-derived inputs only for the device the friction log belongs to
      const bool fr_here = fr_dev_.given && on(fr_dev_.device, dev);
      if (fr_here && residual && !sets(s, dev, "disturbance"))
        add("disturbance", *residual / r / *m_hat,
            fmt::format("{} = {} ({}), / m_hat = {} kg", residual_src, to_force(*residual, tq), device_label(fr_dev_),
                        fmt_num(*m_hat)));
      if (fr_here && rate_force && !sets(s, dev, "rho-rate"))
        add("rho-rate", *rate_force / r / *m_hat,
            fmt::format("largest rate of the identified friction feed-forward along {} = {}, / m_hat = {} kg",
                        signal_src, to_force(*rate_force, tq + "/s"), fmt_num(*m_hat)));
      if (fr_here && lipschitz && sets(s, dev, "diff-order") && !sets(s, dev, "diff-lipschitz"))
        add("diff-lipschitz", safety * *lipschitz * r,
            fmt::format("safety factor {} x sup |x'''| = {} {} of {}{} (order-2 differentiator bound)", fmt_num(safety),
                        fmt_num(*lipschitz), rotary ? "rad/s^3" : "m/s^3", signal_src,
                        rotary ? fmt::format(", x r = {} m", clean_num(r)) : std::string()));
      if (dev == "slave" && dead_time && act_dev_.given && on(act_dev_.device, dev) && s.value("predictive", false) &&
          !sets(s, dev, "delay-samples"))
        add("delay-samples", *dead_time, "actuator dead time identified by identify actuator [samples]");
    }
  }

  /// From the friction log the pipeline identified on (its validation log when given): the
  /// largest rate of the friction feed-forward (B.7) along the logged motion, and sup |q'''|
  /// from the logged acceleration (finite differences), when the log has those columns.
  void signal_bounds(const control::FrictionModel& model, std::optional<double>& rate, std::optional<double>& lip,
                     std::string& src) {
    const Section fr = section("friction");
    if (!fr.json) return;
    const Json& f = *fr.json;
    std::string log;
    for (const char* k : {"validate", "log"}) {
      if (f.contains(k) && f.at(k).is_string()) {
        fs::path p(f.at(k).get<std::string>());
        if (p.is_relative()) p = base_ / p;
        log = p.lexically_normal().string();
        break;
      }
    }
    if (log.empty()) return;
    auto col = [&](const char* key, const char* def) {
      std::string c = f.contains(key) && f.at(key).is_string() ? f.at(key).get<std::string>() : def;
      std::string out;  // {i} -> 1 (the first joint); built by appending (GCC 12 -Wrestrict on replace)
      for (std::size_t i = 0; i < c.size(); ++i) {
        if (c.compare(i, 3, "{i}") == 0) {
          out += '1';
          i += 2;
        } else {
          out += c[i];
        }
      }
      return out;
    };
    const std::string tc = col("time", "t"), qc = col("q", "q"), qdc = col("qd", "qd"), qddc = col("qdd", "qdd");
    CsvReader reader(log);
    if (!reader.has_column(tc) || !reader.has_column(qc) || !reader.has_column(qdc)) return;
    const bool has_qdd = reader.has_column(qddc);
    std::vector<std::string> names = {tc, qc, qdc};
    if (has_qdd) names.push_back(qddc);
    const CsvTable tab = reader.read(names);
    const auto& t = tab.column(tc);
    const auto& q = tab.column(qc);
    const auto& qd = tab.column(qdc);
    double r = 0, l = 0;
    for (std::size_t i = 1; i < t.size(); ++i) {
      const double dt = t[i] - t[i - 1];
      if (!(dt > 0)) continue;
      const double df = control::friction_torque(model, q[i], qd[i]) - control::friction_torque(model, q[i - 1], qd[i - 1]);
      r = std::max(r, std::fabs(df) / dt);
      if (has_qdd) {
        const auto& a = tab.column(qddc);
        l = std::max(l, std::fabs(a[i] - a[i - 1]) / dt);
      }
    }
    rate = r;
    if (has_qdd) lip = l;
    src = fmt::format("the friction log {}", log);
  }

  // ---- report ---------------------------------------------------------------------------------
  const StepRecord* find_step(const std::string& name) const {
    for (const auto& r : steps_)
      if (r.name == name) return &r;
    return nullptr;
  }

  std::string markdown(int rc, double seconds) const {
    std::string md;
    md += "# teletune pipeline report\n\n";
    md += fmt::format("Generated by `{}` ({}) on {} in {:.1f} s. Manifest: `{}`.\n\n", command_line(), version_line(),
                      utc_timestamp(), seconds, manifest_file);
    if (rc == 0) {
      md += fmt::format("**Result: validated.** The tuning file `{}` was written: the actuator and the friction were "
                        "identified and are in the validation plant, and every gated closed-loop validation run (fixed "
                        "L and switching, at d = {} s) was stable, without sustained oscillation.\n\n",
                        output, clean_num(validation_delay_));
    } else {
      md += fmt::format("**Result: NOT validated (exit {})**: {}. No tuning file was written; the intermediate "
                        "files of every step that ran are in `steps/`.\n\n",
                        rc, failure_);
    }
    md += validation_table();
    md += "Every step below is an ordinary teletune command, run with the options of the manifest; copy its "
          "command line to repeat it alone. Its full JSON result is in `steps/`.\n\n";
    int k = 0;
    for (const auto& r : steps_) {
      md += fmt::format("## {}. {}\n\n", ++k, r.title);
      md += fmt::format("```\n{}\n```\n\nexit {} after {:.2f} s.\n\n", r.command, r.exit_code, r.seconds);
      md += step_summary(r);
    }
    if (!derived_.empty()) {
      md += "## SMC design inputs derived from the identification\n\n| device | option | value | source |\n|---|---|---|---|\n";
      for (const auto& d : derived_)
        md += fmt::format("| {} | --{}-{} | {} | {} |\n", d["device"].get<std::string>(), d["device"].get<std::string>(),
                          d["option"].get<std::string>(), fmt_num(d["value"].get<double>()),
                          d["source"].get<std::string>());
      md += "\nThese are sufficient-condition inputs (Observation 3.1 of the thesis), derived only for the device the "
            "friction log belongs to (manifest /friction/device): the disturbance bound is the largest friction "
            "residual after feed-forward compensation, as a force on the linear device (a joint torque divided by the "
            "transmission radius), divided by the controller's mass estimate; "
            "the perturbation rate C bounds the rate of the compensated friction along the logged motion (an "
            "order-of-magnitude bound, not a guarantee: give `rho-rate` in the manifest to override it).\n\n";
    }
    return md;
  }

  std::string figure(const std::string& key, const std::string& caption) const {
    auto it = figures_.find(key);
    if (it == figures_.end() || !fs::exists(fs::path(work_) / it->second)) return "";
    return fmt::format("![{}]({})\n\n", caption, it->second);
  }

  std::string step_summary(const StepRecord& r) const {
    const Json& j = r.result;
    std::string md;
    if (!j.is_object()) return md;
    if (r.name == "tune") {
      md += fmt::format("Optimum: bm = {} N s/m, ms = {} kg, bs = {} N s/m, ks = {} N/m; w2 = {} rad/s ({}); "
                        "ks bound (4.19) {} N/m.\n\n",
                        fmt_num(j.value("bm", NAN)), fmt_num(j.value("ms", NAN)), fmt_num(j.value("bs", NAN)),
                        fmt_num(j.value("ks", NAN)), fmt_num(j.value("w2", NAN)),
                        j.contains("verdict") ? j["verdict"].value("message", "") : "", fmt_num(j.value("ks_bound", NAN)));
      if (j.contains("profiles")) {
        md += "| profile | scale | ms [kg] | bs [N s/m] | ks [N/m] | Zt deviation [dB] | Z-width [decades] |\n"
              "|---|---|---|---|---|---|---|\n";
        for (const char* p : {"L", "H"}) {
          if (!j["profiles"].contains(p)) continue;
          const Json& q = j["profiles"][p];
          md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", p, fmt_num(q.value("scale", NAN)),
                            fmt_num(q.value("ms", NAN)), fmt_num(q.value("bs", NAN)), fmt_num(q.value("ks", NAN)),
                            fmt_num(q.value("zt_deviation_db", NAN)), fmt_num(q.value("z_width", NAN)));
        }
        md += "\n";
      }
    } else if (r.name == "stability") {
      md += fmt::format("Profile L with the sample time counted (d + T): w1 = {} rad/s, w2 = {} rad/s, band {}, "
                        "early crossing {}.\n\n",
                        fmt_num(j.value("w1", NAN)), j["w2"].is_number() ? fmt_num(j["w2"].get<double>()) : "none",
                        j.value("band", ""), j.value("early_crossing", false) ? "yes" : "no");
      md += figure("stability", "Llewellyn curve of profile L, the absolutely stable band shaded");
    } else if (r.name == "transparency") {
      md += fmt::format("Profile L against Ze = {} + {}/s: Z-width {} decades, largest |Zt / (kp kf Ze)| {} dB, "
                        "largest |Kt / kf| {} dB.\n\n",
                        fmt_num(j.contains("environment") ? j["environment"].value("be", NAN) : NAN),
                        fmt_num(j.contains("environment") ? j["environment"].value("ke", NAN) : NAN),
                        fmt_num(j.value("z_width", NAN)), fmt_num(j.value("zt_deviation_db_max", NAN)),
                        fmt_num(j.value("kt_deviation_db_max", NAN)));
      md += figure("transparency", "Transmitted impedance, force fidelity and the Nyquist plot of Zt (profile L)");
    } else if (r.name == "identify-actuator") {
      for (const auto& jt : j.value("joints", Json::array())) {
        md += fmt::format("Joint {}: dead time {} samples;", jt["joint"].is_number() ? jt["joint"].dump() : std::string("1"),
                          jt.value("delay_samples", 0));
        for (const char* m : {"first_order", "second_order"}) {
          if (!jt.contains(m) || !jt[m].is_object()) continue;
          md += fmt::format(" {}: DC gain {}, bandwidth {} rad/s, fit {} %;", m, fmt_num(jt[m].value("dc_gain", NAN)),
                            fmt_num(jt[m].value("bandwidth_3db", NAN)), fmt_num(jt[m].value("fit_percent", NAN)));
        }
        md += "\n\n";
      }
      md += figure("actuator", "Actuator Bode magnitude, phase and coherence with the 99 % bands and -3 dB marks; "
                               "residual analysis of the chosen model");
    } else if (r.name == "identify-friction") {
      for (const auto& jt : j.value("joints", Json::array())) {
        md += "| side | kappa [N m s/rad] | tau_c [N m] | tau_s [N m] | alpha [s/rad] | eta [N m/rad] |\n"
              "|---|---|---|---|---|---|\n";
        for (const char* side : {"positive", "negative"}) {
          if (!jt.contains(side)) continue;
          const Json& p = jt[side];
          md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", side, fmt_num(p.value("kappa", NAN)),
                            fmt_num(p.value("tau_c", NAN)), fmt_num(p.value("tau_s", NAN)), fmt_num(p.value("alpha", NAN)),
                            fmt_num(p.value("eta", NAN)));
        }
        if (jt.contains("validation"))
          md += fmt::format("\nValidation: RMS {} N m, largest |error| {} N m (simplified model 6.13: RMS {}).\n\n",
                            fmt_num(jt["validation"].value("rms", NAN)), fmt_num(jt["validation"].value("max_abs", NAN)),
                            fmt_num(jt["validation"].value("rms_simplified", NAN)));
        else
          md += "\n";
      }
      md += figure("friction", "Friction-velocity map, zoom around qd = 0, residuals and friction-position map");
    } else if (r.name == "smc-gains") {
      if (j.contains("checks")) {
        md += "| device | condition | gain | value | bound | holds |\n|---|---|---|---|---|---|\n";
        for (const auto& c : j["checks"])
          md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", c.value("device", ""), c.value("id", ""),
                            c.value("gain", ""), fmt_num(c.value("value", NAN)),
                            c["bound"].is_number() ? fmt_num(c["bound"].get<double>()) : "undefined",
                            c.value("holds", false) ? "yes" : "no");
        md += "\n";
      }
    } else if (r.name.rfind("simulate", 0) == 0) {
      md += simulate_summary(r);
    }
    return md;
  }

  /// One validation run: its delay, plant, verdict (gated or reported) and metrics.
  std::string simulate_summary(const StepRecord& r) const {
    const Json& j = r.result;
    auto num = [](const Json& m, const char* k) {
      return m.contains(k) && m[k].is_number() ? fmt_num(m[k].get<double>()) : std::string("-");
    };
    std::string md;
    md += fmt::format("Run **{}** at d = {} s (network delay of the validation = the tuning's design delay).", r.run_label,
                      clean_num(r.delay));
    md += r.gated ? " Gated: an unstable verdict refuses the tuning.\n\n"
                  : " Not gated: profile H is by design not absolutely stable under delay; its verdict is reported.\n\n";
    if (!r.plant.empty()) {
      md += "Plant beyond the scenario file:\n\n";
      for (const auto& l : r.plant) md += "- " + l + "\n";
      md += "\n";
    }
    md += fmt::format("Verdict: **{}** ({}).\n\n", j.value("verdict", ""), j.value("verdict_reason", ""));
    for (const auto& run : j.value("runs", Json::array())) {
      const Json m = run.value("metrics", Json::object());
      if (m.contains("runtime_controllers") && m["runtime_controllers"].is_array()) {
        md += "Controllers (what a robot loading the tuning file runs):\n\n";
        for (const auto& l : m["runtime_controllers"])
          if (l.is_string()) md += "- " + l.get<std::string>() + "\n";
        md += "\n";
      }
      std::string over = "-";
      if (m.contains("contact_force_overshoot") && m["contact_force_overshoot"].is_number())
        over = fmt::format("{} (peak / settled - 1; {} %)", fmt_num(m["contact_force_overshoot"].get<double>()),
                           fmt_num(100.0 * m["contact_force_overshoot"].get<double>()));
      md += fmt::format(
          "Tracking RMS {} m, max wall penetration {} m, peak contact force {} N, settled {} N, contact-force "
          "overshoot {}, bounces {}; over the contact, std of the sample-to-sample change of the measured contact force "
          "{} N (true wall force {} N).\n\n",
          num(m, "tracking_rms"), num(m, "max_penetration"), num(m, "peak_contact_force"),
          num(m, "settled_contact_force"), over, m.contains("bounces") ? m["bounces"].dump() : "-",
          num(m, "contact_force_step_std"), num(m, "wall_force_step_std"));
      if (m.contains("oscillation") && m["oscillation"].is_object()) {
        const Json& o = m["oscillation"];
        md += fmt::format("Sustained oscillation of {}: {} Hz, amplitude {} {} (threshold {} {} peak-to-peak), from t = {} "
                          "s.\n\n",
                          o.value("signal", ""), fmt_num(o.value("frequency_hz", NAN)), fmt_num(o.value("amplitude", NAN)),
                          o.value("unit", ""), fmt_num(o.value("threshold_peak_to_peak", NAN)), o.value("unit", ""),
                          fmt_num(o.value("start", NAN)));
      }
    }
    md += figure(r.name.substr(std::string("simulate ").size()).insert(0, "sim_"), r.title);
    return md;
  }

  /// The validation runs as one table (run, delay, verdict, gated) for the top of the report.
  std::string validation_table() const {
    std::string md;
    for (const auto& r : steps_) {
      if (r.run_label.empty()) continue;
      if (md.empty()) md = "| validation run | d [s] | verdict | gated |\n|---|---|---|---|\n";
      md += fmt::format("| {} | {} | {} | {} |\n", r.title.substr(r.title.find(':') + 2), clean_num(r.delay),
                        r.result.is_object() ? r.result.value("verdict", "?") : fmt::format("exit {}", r.exit_code),
                        r.gated ? "yes" : "no (reported)");
    }
    return md.empty() ? md : md + "\n";
  }

  void finish_report(int rc, std::chrono::steady_clock::time_point t0, bool print = true) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_file_atomically(in_work("report.md"), markdown(rc, seconds));
    write_file_atomically(in_work(kReportMarker), "teletune pipeline report folder (replaced by the next run)\n");
    std::error_code ec;
    publish_temporary_output(work_, [&] {
      if (fs::exists(report)) fs::remove_all(report, ec);
      fs::rename(work_, report, ec);
    });
    if (ec) throw ComputationError(fmt::format("cannot move the report into '{}': {}", report, ec.message()));
    if (!print) return;
    if (json) {
      Json s{{"output", rc == 0 ? Json(output) : Json()}, {"report", (fs::path(report) / "report.md").string()},
             {"exit", rc}, {"seconds", seconds}, {"derived", derived_}};
      Json st = Json::array();
      for (const auto& r : steps_)
        st.push_back({{"step", r.name}, {"command", r.command}, {"exit", r.exit_code}, {"seconds", r.seconds}});
      s["steps"] = st;
      if (!failure_.empty()) s["failure"] = failure_;
      std::cout << s.dump(2) << "\n";
    } else {
      if (rc == 0)
        fmt::print("pipeline: validated; tuning file {} and report {}/report.md ({} steps, {:.1f} s)\n", output, report,
                   steps_.size(), seconds);
      else
        fmt::print("pipeline: NOT validated (exit {}): {}; report {}/report.md\n", rc, failure_, report);
    }
  }

  fs::path base_;
  Json manifest_;
  LogDevice act_dev_, fr_dev_;
  double validation_delay_ = NAN;
  std::string work_, final_tuning_, failure_;
  std::vector<std::string> inputs_;
  std::vector<StepRecord> steps_;
  std::map<std::string, std::string> figures_;
  Json derived_ = Json::array();
  int step_no_ = 0;
};

}  // namespace

void register_pipeline_commands(CLI::App& root, Registry& reg) {
  auto cmd = std::make_shared<Pipeline>();
  CLI::App* a = root.add_subcommand(
      "pipeline", "From a folder of logs to a validated tuning file: identify, tune, SMC gains, simulate, report");
  a->footer(
      "DIR holds pipeline.json (the manifest, docs/pipeline.md): one section per step with that command's\n"
      "options by their long names (\"delay\": 0.1 is --delay 0.1), log paths relative to DIR. Steps, each an\n"
      "ordinary teletune command run in-process: tune -> stability (profile L at d + T, plotted) -> transparency\n"
      "(profile L, plotted) -> identify\n"
      "actuator -> identify friction -> smc-gains -> simulate every validation scenario as fixed L, fixed H and\n"
      "switching (two-state adaptation), each at the design delay d (--delay or tune.delay) with the identified\n"
      "actuator (filter and dead time) and friction in the plant of the device the manifest names (\"device\",\n"
      "\"kind\": rotary|linear, \"radius\" [m] for a rotary friction log on the linear devices).\n"
      "Each step extends the previous step's tuning file. SMC inputs the manifest leaves out are derived from\n"
      "the identification: disturbance = largest friction residual / m_hat, rho-rate = largest rate of the\n"
      "friction feed-forward along the logged motion / m_hat, diff-lipschitz = safety x sup|q'''| (when a\n"
      "diff-order is set), slave delay-samples = actuator dead time (with \"predictive\": true).\n"
      "Outputs: -o the tuning file (written only when the actuator and the friction were identified and every\n"
      "gated run, fixed L and switching, is stable without sustained oscillation; fixed H is reported, not gated),\n"
      "--report a folder with\n"
      "report.md, its plots and steps/ (every intermediate tuning file and each step's JSON result); an\n"
      "existing report folder is replaced only if an earlier pipeline made it.\n"
      "Exit 4 when the tuning is not absolutely stable, a gated validation run is unstable, or an identification\n"
      "is missing (report written, no tuning file); a step's failure ends the pipeline with that step's exit\n"
      "code (a bad option in the manifest is exit 3); inconsistent units or a missing device in the manifest\n"
      "are exit 3 naming its JSON path (report written).\n"
      "Example (the README's main job):\n"
      "  teletune pipeline data -o tuning.json --report pipeline-report");
  a->add_option("dir", cmd->dir, "Folder of logs with pipeline.json (default: data)");
  a->add_option("--manifest", cmd->manifest_file, "Manifest file (default: DIR/pipeline.json)");
  add_out_option(a, cmd->output, "Validated tuning file to write (default: tuning.json)", "--output");
  a->add_option("--report", cmd->report, "Report folder (default: pipeline-report)");
  a->add_option("--delay", cmd->delay, "Design one-way delay d [s], overriding the manifest's tune.delay")
      ->check(CLI::PositiveNumber);
  a->add_option("--duration-scale", cmd->duration_scale, "Shorten every validation run by this factor in (0, 1]")
      ->check(CLI::Range(1e-3, 1.0));
  a->add_flag("--json", cmd->json, "Write a summary (steps, derived inputs, exit) as JSON on stdout");
  a->add_flag("-q,--quiet", cmd->quiet, "No progress on stderr");
  reg.push_back({a, [cmd] { return cmd->run(); }});
}

}  // namespace teletune::cli
