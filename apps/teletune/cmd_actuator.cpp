// teletune identify actuator | synth actuator: the actuator input filter of thesis 6.3.1.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "commands.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/control_io/tuning_file.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/joints.hpp"
#include "teletune/core/json.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/frd.hpp"
#include "teletune/ident/synth_actuator.hpp"
#include "teletune/plot/plot.hpp"

namespace teletune::cli {
namespace {

// An unknown --plot extension is refused before any output is written, so that a failed run
// leaves no --curve or -o file behind (plot::save would only refuse it after them).

using namespace ident;
constexpr double kPi = std::numbers::pi;

constexpr const char* kMethod =
    "dead time: argmin over d of each order's output-error residual; F = Sxy/Sxx (Welch); "
    "FIR by least squares; K/(s+p), (b1 s + b0)/(s^2 + a1 s + a0) and (b2 s^2 + b1 s + b0)/"
    "(s^3 + a2 s^2 + a1 s + a0) by output error on the ZOH-discretised model (Ceres, "
    "Levenberg-Marquardt); order and dead time selected by AIC";

Window parse_window(const std::string& s) {
  if (s == "hann" || s == "hanning") return Window::kHann;
  if (s == "hamming") return Window::kHamming;
  if (s == "boxcar" || s == "rectangular" || s == "rect") return Window::kRectangular;
  throw UsageError(fmt::format("--window '{}': expected hann, hamming or boxcar", s));
}
const char* window_name(Window w) {
  switch (w) {
    case Window::kHann: return "hann";
    case Window::kHamming: return "hamming";
    case Window::kRectangular: return "boxcar";
  }
  return "?";
}

/// --model: a forced model, or nullopt for "auto" (the AIC selection).
std::optional<ActuatorModel> parse_model(const std::string& s) {
  if (s == "auto") return std::nullopt;
  if (s == "third" || s == "third_order" || s == "3") return ActuatorModel::kThirdOrder;
  if (s == "second" || s == "second_order" || s == "2") return ActuatorModel::kSecondOrder;
  if (s == "first" || s == "first_order" || s == "1") return ActuatorModel::kFirstOrder;
  if (s == "fir") return ActuatorModel::kFir;
  throw UsageError(fmt::format("--model '{}': expected auto, first, second, third (or 1, 2, 3) or fir", s));
}
ActuatorModel model_of_order(int m) {
  return m == 1 ? ActuatorModel::kFirstOrder : m == 3 ? ActuatorModel::kThirdOrder : ActuatorModel::kSecondOrder;
}
const char* model_key(ActuatorModel m) {
  switch (m) {
    case ActuatorModel::kFir: return "fir";
    case ActuatorModel::kFirstOrder: return "first_order";
    case ActuatorModel::kSecondOrder: return "second_order";
    case ActuatorModel::kThirdOrder: return "third_order";
  }
  return "?";
}

double parse_db(const std::string& s, const std::string& opt) {
  if (s == "inf" || s == "Inf" || s == "none") return std::numeric_limits<double>::infinity();
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos == s.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(fmt::format("{} '{}': expected a number of dB or inf", opt, s));
}

std::string fmt_w(double w) {
  return std::isfinite(w) ? fmt::format("{:.4g} rad/s ({:.3g} Hz)", w, w / (2 * kPi)) : "none";
}
std::string fmt_poly(const std::vector<double>& c) {
  std::string s;
  const int n = static_cast<int>(c.size()) - 1;
  for (int i = 0; i <= n; ++i) {
    const double v = c[static_cast<std::size_t>(i)];
    const int pw = n - i;
    if (pw > 0 && v == 1.0) {
      s += s.empty() ? "" : " + ";
    } else {
      s += s.empty() ? fmt::format("{:.5g}", v) : fmt::format(" {} {:.5g}", v < 0 ? '-' : '+', std::abs(v));
      if (pw > 0) s += " ";
    }
    if (pw == 1) s += "s";
    if (pw > 1) s += fmt::format("s^{}", pw);
  }
  return s;
}
std::string fmt_pole(std::complex<double> p) {
  return p.imag() == 0 ? fmt::format("{:.5g}", p.real())
                       : fmt::format("{:.5g} {} {:.5g}j", p.real(), p.imag() < 0 ? '-' : '+', std::abs(p.imag()));
}

Json poles_json(const std::vector<std::complex<double>>& p) {
  Json a = Json::array();
  for (auto z : p) a.push_back(Json::array({z.real(), z.imag()}));
  return a;
}
Json vec_json(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(json_number(x));
  return a;
}

Json residual_json(const ResidualAnalysis& a) {
  return Json{{"whiteness_pass", a.whiteness_pass},
              {"independence_pass", a.independence_pass},
              {"lags", a.lags},
              {"bound_99", json_number(a.bound_99)},
              {"cross_bound_99", json_number(a.cross_bound_99)},
              {"simultaneous_bound_99", json_number(a.simultaneous_bound_99)},
              {"cross_simultaneous_bound_99", json_number(a.cross_simultaneous_bound_99)},
              {"max_autocorrelation", json_number(a.max_autocorrelation)},
              {"max_cross_correlation", json_number(a.max_cross_correlation)},
              {"autocorrelation_outside_99", a.autocorrelation_outside},
              {"cross_correlation_outside_99", a.cross_correlation_outside},
              {"autocorrelation", vec_json(a.autocorrelation)},
              {"cross_correlation_lags", Json{{"from", -a.lags}, {"to", a.lags}}},
              {"cross_correlation", vec_json(a.cross_correlation)}};
}

// The taps-explode check (fir_gain_check): gain_ratio is the number tested against gain_ratio_limit.
Json gain_check_json(const FirSummary& f) {
  const FirGainCheck& g = f.gain_check;
  Json band = Json::array();
  for (auto [lo, hi] : g.excited_band) band.push_back(Json::array({lo, hi}));
  return Json{{"l1_norm", json_number(g.l1_norm)},
              {"l1_over_dc", json_number(g.l1_norm / std::abs(f.dc_gain))},
              {"peak_gain", json_number(g.peak_gain)},
              {"peak_omega", json_number(g.peak_omega)},
              {"excited_gain", json_number(g.excited_gain)},
              {"excited_omega", json_number(g.excited_omega)},
              {"excited_band", band},
              {"excited_power_fraction", json_number(g.power_fraction)},
              {"gain_ratio", json_number(g.ratio)}};
}

Json fir_json(const FirSummary& f, double Ts) {
  return Json{{"taps", vec_json(f.model.taps)}, {"dc_gain", json_number(f.dc_gain)},
              {"first_lag", f.model.delay},
              {"tap_std", vec_json(f.model.tap_std)},
              {"delay_samples", f.delay_samples},
              {"dead_time_s", f.delay_samples * Ts},
              {"fit_percent", json_number(f.fit_percent)}, {"residual_analysis", residual_json(f.residuals)},
              {"accepted", f.accepted}, {"reason", f.accepted ? Json(nullptr) : Json(f.reason)},
              {"gain_check", gain_check_json(f)}};
}
Json uncertainty_json(const ContinuousSummary& s) {
  Json pole_std = Json::array();
  for (auto z : s.pole_std) pole_std.push_back(Json::array({json_number(z.real()), json_number(z.imag())}));
  return Json{{"parameter_covariance", vec_json(s.covariance)},
              {"dc_gain_std", json_number(s.dc_gain_std)},
              {"bandwidth_3db_std", json_number(s.bandwidth_std)},
              {"pole_std", pole_std}};
}

Json bode_band_json(const BodeBand& b) {
  return Json{{"z", b.z},
              {"omega", vec_json(b.omega)},
              {"magnitude", vec_json(b.magnitude)},
              {"magnitude_std", vec_json(b.magnitude_std)},
              {"phase_deg", vec_json(b.phase_deg)},
              {"phase_std_deg", vec_json(b.phase_std_deg)}};
}

/// The keys every continuous model writes, in this order: `head` (the model's own leading keys),
/// numerator, denominator, `middle`, dc_gain, bandwidth_3db, fit_percent, converged,
/// residual_analysis, accepted, reason.
Json continuous_json(const ContinuousSummary& s, Json head, const Json& middle) {
  Json j = std::move(head);
  j["numerator"] = vec_json(s.tf.num);
  j["denominator"] = vec_json(s.tf.den);
  for (const auto& [k, v] : middle.items()) j[k] = v;
  j["dc_gain"] = json_number(s.dc_gain);
  j["bandwidth_3db"] = json_number(s.bandwidth_3db);
  j["fit_percent"] = json_number(s.fit_percent);
  j["converged"] = s.converged;
  j["residual_analysis"] = residual_json(s.residuals);
  j["accepted"] = s.accepted;
  j["reason"] = s.accepted ? Json(nullptr) : Json(s.reason);
  return j;
}
Json first_json(const ContinuousSummary& s) {
  return continuous_json(s,
                         Json{{"gain", s.tf.num[0]},
                              {"pole", -s.tf.den[1]},            // the pole of gain / (s + a): -a [rad/s] (issue 16)
                              {"pole_magnitude", s.tf.den[1]}},  // a [rad/s]: what "pole" held before issue 16
                         Json::object());
}
Json second_json(const ContinuousSummary& s) {
  return continuous_json(s, Json::object(), Json{{"poles", poles_json(s.poles)}});
}

/// Required column options `name` with deprecated hidden aliases `old` (one release, issue 16)
/// that print "teletune identify actuator: warning: --input is deprecated, use --input-col";
/// giving both names of one option is a usage error. One parse-complete callback checks every
/// pair (an app has one such callback).
struct ColumnOption {
  std::string name, old, help;
  std::string* value;
};
void add_column_options(CLI::App* app, const std::vector<ColumnOption>& cols) {
  std::vector<std::tuple<CLI::Option*, CLI::Option*, std::string, std::string>> pairs;
  for (const auto& c : cols) {
    CLI::Option* now = app->add_option(c.name, *c.value, c.help);
    CLI::Option* dep = app->add_option(c.old, *c.value, "Deprecated alias of " + c.name)->group("");
    dep->each([name = c.name, old = c.old](const std::string&) {
      std::cerr << "teletune identify actuator: warning: " << old << " is deprecated, use " << name << "\n";
    });
    pairs.emplace_back(now, dep, c.name, c.old);
  }
  app->parse_complete_callback([pairs] {
    for (const auto& [now, dep, name, old] : pairs) {
      if (now->count() + dep->count() == 0) throw CLI::RequiredError(name);
      if (now->count() > 0 && dep->count() > 0)
        throw CLI::ArgumentMismatch(fmt::format("give {} only ({} is its deprecated name)", name, old));
    }
  });
}

// ------------------------------------------------------------------------- identify actuator
struct IdentifyActuatorCmd {
  std::string log_file, input_col, output_col, time_col, joints_spec, validate_file;
  NonFinitePolicy nan = NonFinitePolicy::kError;
  std::optional<double> sample_time;
  double time_tolerance = 0.01;
  double holdout = 0.25;  // without --validate: the last quarter of the log validates
  std::string time_unit = "s";
  double resample = 0;  // s; > 0: linear interpolation onto this uniform grid
  ActuatorIdentOptions opt;
  std::string window = "hann";
  std::size_t segment = 256;
  bool json = false, spectrum_only = false;
  unsigned threads = 0;
  std::string curve_file, plot_file, model = "auto", tuning_in, out_file, frd_file;
  bool hz = false;  // --plot's frequency axis in Hz
  // The model written by -o (and marked "used" in the JSON): --model, or with --model auto the
  // AIC selection (select_common_order); set once the joints are identified.
  std::optional<ActuatorModel> forced;
  ActuatorModel used = ActuatorModel::kSecondOrder;
  std::size_t runs_ = 1;  // joints identified
  std::optional<double> T_ctrl;  // the --tuning file's controller sample time [s]

  struct JointRun {
    int joint = 0;  // 0: no --joints
    ActuatorChannel channel;
    ActuatorIdentResult result;
    std::optional<ValidationFits> validation;
    std::size_t validation_samples = 0;  // with --validate
    std::size_t holdout_first = 0;  // > 0: samples holdout_first.. of the log validated, not estimated
    std::optional<tuning_file::DeadTimeConversion> dead_time;  // to controller samples (with --tuning)
  };

  static constexpr std::size_t kProgressRows = 1000000;

  int run() {
    // Progress on stderr while reading a large log (>= 256 MiB), every 10 %.
    set_csv_progress_hook([last = std::string(), step = -1](const std::string& file, std::size_t done,
                                                            std::size_t total) mutable {
      if (total < (256u << 20)) return;
      if (file != last) last = file, step = -1;
      const int s = static_cast<int>(10.0 * static_cast<double>(done) / static_cast<double>(total));
      if (s <= step) return;
      step = s;
      std::cerr << fmt::format("teletune identify actuator: reading {}: {} % ({:.0f} of {:.0f} MB)\n", file,
                               10 * s, static_cast<double>(done) * 1e-6, static_cast<double>(total) * 1e-6);
    });
    check_plot_extension(plot_file);
    opt.welch.window = parse_window(window);
    opt.welch.segment_length = segment;
    opt.welch.threads = threads;
    opt.validate();
    forced = parse_model(model);
    if (!tuning_in.empty() && out_file.empty())
      throw UsageError("--tuning IN.json needs -o OUT.json (the input file is never overwritten)");
    if (sample_time && !(*sample_time > 0 && std::isfinite(*sample_time)))
      throw UsageError(fmt::format("--sample-time {} must be positive", *sample_time));
    if (!(time_tolerance > 0 && time_tolerance < 1))
      throw UsageError("--time-tolerance must be in (0, 1)");
    if (spectrum_only && (!tuning_in.empty() || !out_file.empty() || !validate_file.empty()))
      throw UsageError("--spectrum-only computes no model: it cannot be combined with -o, --tuning, --validate");

    std::vector<int> joints = {0};
    if (!joints_spec.empty()) {
      joints = parse_joint_list(joints_spec);
      if (input_col.find("{i}") == std::string::npos || output_col.find("{i}") == std::string::npos)
        throw UsageError("--joints needs '{i}' in --input-col and --output-col (e.g. --input-col tau_fw_{i})");
    }
    std::vector<std::pair<std::string, std::string>> cols;
    for (int j : joints)
      cols.emplace_back(j ? expand_joint(input_col, j) : input_col, j ? expand_joint(output_col, j) : output_col);
    TimeBase tb;
    tb.column = joints_spec.empty() ? time_col : expand_joint(time_col, joints.front());
    tb.sample_time = sample_time.value_or(0.0);
    tb.tolerance = time_tolerance;
    if (time_unit == "s") tb.unit = 1;
    else if (time_unit == "ms") tb.unit = 1e-3;
    else if (time_unit == "us") tb.unit = 1e-6;
    else if (time_unit == "ns") tb.unit = 1e-9;
    else throw UsageError(fmt::format("--time-unit '{}': expected s, ms, us or ns", time_unit));
    if (resample < 0 || (resample > 0 && sample_time))
      throw UsageError("--resample T needs a time column (not --sample-time) and T > 0");
    tb.resample = resample;

    ActuatorLog log = read_actuator_log(log_file, cols, tb, opt.welch.segment_length, threads, nan);
    // The tuning file's controller sample time T: the dead time is stored in controller samples.
    if (!tuning_in.empty()) {
      const Json doc = parse_json_file(tuning_in);
      tuning_file::check_format(doc, tuning_in);
      JsonView v(doc, tuning_in);
      if (!v.has("sample_time"))
        v.fail("missing required key (the controller sample time the dead time is converted to)", "sample_time");
      T_ctrl = v.number("sample_time");
      if (!(*T_ctrl > 0)) v.fail(fmt::format("expected a number > 0, got {}", *T_ctrl), "sample_time");
      if (forced == ActuatorModel::kFir &&
          std::abs(log.sample_time - *T_ctrl) > tuning_file::kSampleTimeRelTolerance * std::max(log.sample_time, *T_ctrl))
        throw InputError(InputLocation(log_file),
                         fmt::format("sample time {:.6g} s differs from {}'s sample_time {:.6g} s: FIR taps are per "
                                     "log sample and do not hold at the controller's sample time; use --model auto, "
                                     "first, second or third",
                                     log.sample_time, tuning_in, *T_ctrl));
    }
    std::optional<ActuatorLog> vlog;
    if (!validate_file.empty()) {
      vlog = read_actuator_log(validate_file, cols, tb, 2, threads, nan);
      if (std::abs(vlog->sample_time - log.sample_time) > time_tolerance * log.sample_time)
        throw InputError(InputLocation(validate_file, 0, 0, tb.column),
                         fmt::format("sample time {:.6g} s differs from the estimation log's {:.6g} s",
                                     vlog->sample_time, log.sample_time));
    }

    std::vector<JointRun> runs;
    runs_ = joints.size();
    const auto started = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < joints.size(); ++i) {
      JointRun r;
      r.joint = joints[i];
      // Progress of the fits on stderr for a long log (each step takes seconds from 1e6 samples).
      if (log.rows >= kProgressRows)
        opt.progress = [&, joint = r.joint](const std::string& step) {
          const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
          std::cerr << fmt::format("teletune identify actuator: {}{} ({:.1f} s)\n",
                                   joint ? fmt::format("joint {}: ", joint) : std::string(), step, t);
        };
      r.channel = std::move(log.channels[i]);
      if (spectrum_only) {
        r.result.sample_time = log.sample_time;
        r.result.samples = log.rows;
        r.result.spectrum = welch_cross_spectrum(r.channel.input, r.channel.output, log.sample_time, opt.welch);
      } else {
        // Held-out validation: --validate FILE, else the last --holdout of this log.
        const std::size_t split =
            vlog ? 0
                 : holdout_split(r.channel.input.size(), holdout, opt.welch.segment_length,
                                 std::max<std::size_t>(2 * static_cast<std::size_t>(opt.residuals.lags + 1), 64));
        if (split > 0) {
          const std::vector<double> ue(r.channel.input.begin(), r.channel.input.begin() + static_cast<long>(split));
          const std::vector<double> ye(r.channel.output.begin(), r.channel.output.begin() + static_cast<long>(split));
          r.result = identify_actuator(ue, ye, log.sample_time, opt);
          r.validation = validate_actuator_tail(r.result, r.channel.input, r.channel.output, split);
          r.holdout_first = split;
        } else {
          r.result = identify_actuator(r.channel.input, r.channel.output, log.sample_time, opt);
          if (vlog) {
            r.validation = validate_actuator(r.result, vlog->channels[i].input, vlog->channels[i].output);
            r.validation_samples = vlog->channels[i].input.size();
          } else if (holdout > 0)
            r.result.warnings.push_back(fmt::format(
                "the log ({} samples) is too short for a held-out split of {:g} %: every sample estimates, "
                "nothing validates (use --validate FILE)",
                r.channel.input.size(), 100 * holdout));
        }
        if (r.validation) reject_on_validation(r.result, *r.validation);
      }
      for (const auto& w : r.result.warnings)
        std::cerr << fmt::format("teletune identify actuator: warning: {}{}\n",
                                 r.joint ? fmt::format("joint {}: ", r.joint) : std::string(), w);
      runs.push_back(std::move(r));
    }

    if (!spectrum_only) {
      std::vector<const ActuatorIdentResult*> results;
      for (const auto& r : runs) results.push_back(&r.result);
      const int m = select_common_order(results);
      used = forced ? *forced : model_of_order(m == 0 ? 2 : m);
    }
    if (T_ctrl && !spectrum_only)
      for (auto& r : runs) r.dead_time = tuning_file::convert_dead_time(used_delay(r), log.sample_time, *T_ctrl);
    if (json)
      print_json(runs, log);
    else
      print_summary(runs, log);
    for (const auto& r : runs)  // refused before any file is written
      if (r.dead_time && !r.dead_time->ok)
        throw InputError(InputLocation(log_file),
                         fmt::format("{}dead time {}; refused: not written to {} (the dead time must be a whole "
                                     "number of the tuning file's samples: identify from a log at the controller's "
                                     "sample time, or set the dead time with --delay)",
                                     r.joint ? fmt::format("joint {}: ", r.joint) : std::string(), r.dead_time->message,
                                     out_file));
    // Rejections: exit 1 (numerical failure) before any file is written when every model of a
    // joint is rejected, or when the model chosen for -o is.
    if (!spectrum_only)
      for (const auto& r : runs) {
        const std::string who = r.joint ? fmt::format("joint {}: ", r.joint) : std::string();
        if (!r.result.any_accepted())
          throw ComputationError(fmt::format("{}every model was rejected (FIR: {}; first order: {}; second order: {}; "
                                             "third order: {}); no file written",
                                             who, r.result.fir.reason, r.result.first.reason, r.result.second.reason,
                                             r.result.third.reason));
        const auto& a = r.result;
        const bool ok = used == ActuatorModel::kFir ? a.fir.accepted : a.continuous(order_of(used)).accepted;
        if (!out_file.empty() && !ok)
          throw ComputationError(fmt::format("{}the {} model {} for -o was rejected ({}); not written to {}", who,
                                             model_key(used), forced ? "chosen by --model" : "selected by AIC",
                                             used == ActuatorModel::kFir ? a.fir.reason
                                                                         : a.continuous(order_of(used)).reason,
                                             out_file));
      }
    std::vector<std::string> inputs;
    for (const auto& f : {log_file, validate_file, tuning_in})
      if (!f.empty()) inputs.push_back(f);
    if (!curve_file.empty()) write_curve(runs, inputs);
    if (!frd_file.empty()) write_frd(runs, inputs);
    if (!plot_file.empty()) write_plot(runs);
    if (!out_file.empty()) write_model(runs, log, used, inputs);
    return 0;
  }

  static int order_of(ActuatorModel m) {
    return m == ActuatorModel::kFirstOrder ? 1 : m == ActuatorModel::kThirdOrder ? 3 : m == ActuatorModel::kFir ? 0 : 2;
  }
  /// Dead time (log samples) of the model written by -o: the continuous model's own d_m; the FIR
  /// has none (its taps start at lag 0).
  int used_delay(const JointRun& r) const {
    return used == ActuatorModel::kFir ? 0 : r.result.continuous(order_of(used)).delay;
  }

  Json joint_json(const JointRun& r) const {
    const auto& a = r.result;
    Json j;
    j["joint"] = r.joint ? Json(r.joint) : Json(nullptr);
    j["input"] = r.channel.input_column;
    j["output"] = r.channel.output_column;
    j["samples"] = r.channel.input.empty() ? a.samples : r.channel.input.size();
    j["sample_time"] = a.sample_time;
    j["welch"] = {{"window", window_name(opt.welch.window)},
                  {"segment_length", opt.welch.segment_length},
                  {"overlap_samples", opt.welch.overlap_samples()},
                  {"segments", a.spectrum.segments}};
    if (spectrum_only) return j;
    // The dead time of the continuous model used (written by -o): each order has its own (its
    // "delay_samples" below); with --model fir that of the AIC-selected continuous model.
    const int dly = used == ActuatorModel::kFir ? a.delay_samples : used_delay(r);
    j["delay_samples"] = dly;  // log samples
    j["dead_time_s"] = dly * a.sample_time;
    if (r.dead_time) {  // with --tuning: in controller samples at the file's sample time
      j["controller_sample_time"] = *T_ctrl;
      j["dead_time_samples"] = r.dead_time->ok ? Json(r.dead_time->samples) : Json(nullptr);
      j["dead_time_controller_samples_exact"] = r.dead_time->exact;
    }
    j["delay_search_sse"] = vec_json(a.delay_sse);
    j["delay_samples_counts"] =
        "whole log samples of dead time beyond the zero-order hold's one-sample step of the continuous models "
        "(a strictly proper ZOH model already lags one sample: a one-sample read delay is 1); dead_time_s = "
        "delay_samples * sample_time. The top-level delay_samples is the dead time of the model used (-o); "
        "first_order/second_order/third_order.delay_samples: each order's own (the argmin of its residual). "
        "fir.delay_samples: the FIR's own, the first lag (from 0, ZOH step included) whose tap differs from 0 "
        "at 99 %";
    j["fir"] = fir_json(a.fir, a.sample_time);
    j["fir"]["gain_check"]["band_power"] = opt.fir_band_power;
    j["fir"]["gain_check"]["gain_ratio_limit"] = opt.fir_gain_ratio_limit;
    j["first_order"] = first_json(a.first);
    j["second_order"] = second_json(a.second);
    j["third_order"] = second_json(a.third);
    // Standard deviations (delta method from the output-error covariance) and the 99 % Bode band.
    for (auto [key, cs] : {std::pair{"first_order", &a.first}, std::pair{"second_order", &a.second},
                           std::pair{"third_order", &a.third}}) {
      j[key]["pole_zero_cancellation"] = cs->pole_zero_cancellation.empty() ? Json(nullptr) : Json(cs->pole_zero_cancellation);
      j[key]["pole_beyond_nyquist"] = cs->pole_beyond_nyquist.empty() ? Json(nullptr) : Json(cs->pole_beyond_nyquist);
      j[key]["delay_samples"] = cs->delay;
      j[key]["dead_time_s"] = cs->delay * a.sample_time;
      j[key]["uncertainty"] = uncertainty_json(*cs);
      if (!cs->covariance.empty())
        j[key]["bode_band"] = bode_band_json(bode_band(*cs, a.spectrum.omega, a.sample_time, cs->delay));
    }
    j["estimation_samples"] = a.samples;
    if (r.validation)
      j["validation"] = {{"source", r.holdout_first > 0 ? "holdout" : "file"},
                         {"file", r.holdout_first > 0 ? Json(nullptr) : Json(validate_file)},  // holdout: "log"
                         {"first_sample", r.holdout_first},
                         {"samples", r.holdout_first > 0 ? r.channel.input.size() - r.holdout_first
                                                         : r.validation_samples},
                         {"holdout_fraction", r.holdout_first > 0 ? Json(holdout) : Json(nullptr)}};
    else
      j["validation"] = {{"source", "none"}};
    if (r.validation) {
      j["fir"]["validation_fit_percent"] = json_number(r.validation->fir);
      j["first_order"]["validation_fit_percent"] = json_number(r.validation->first);
      j["second_order"]["validation_fit_percent"] = json_number(r.validation->second);
      j["third_order"]["validation_fit_percent"] = json_number(r.validation->third);
    }
    j["excitation"] = {{"pe_order", a.excitation.pe_order},
                       {"pe_order_tested", a.excitation.tested},
                       {"eigenvalue_ratios", vec_json(a.excitation.eigenvalue_ratios)},
                       {"rank_tolerance", opt.pe_rank_tolerance},
                       {"coherent_fraction", json_number(a.coherent_fraction)},
                       {"coherence_threshold", opt.coherence_threshold}};
    j["any_accepted"] = a.any_accepted();
    {
      Json t = Json::array();
      for (const auto& c : a.candidates)
        t.push_back({{"family", c.family}, {"order", c.order}, {"delay_samples", c.delay}, {"parameters", c.parameters},
                     {"sse", json_number(c.sse)}, {"aic", json_number(c.aic)}, {"fpe", json_number(c.fpe)}});
      auto best = [&](int i) -> Json {
        if (i < 0) return nullptr;
        const auto& c = a.candidates[static_cast<std::size_t>(i)];
        return {{"order", c.order}, {"delay_samples", c.delay}, {"aic", json_number(c.aic)}};
      };
      Json sel = best(a.best_continuous);
      if (!sel.is_null()) {
        sel["model"] = model_key(model_of_order(a.selected_order()));
        sel["criterion"] = "aic";
        sel["accepted"] = a.continuous(a.selected_order()).accepted;
      }
      j["order_selection"] = {
          {"criterion", "AIC = N ln(SSE/N) + 2k; FPE = SSE/N (1 + k/N)/(1 - k/N)"},
          {"selection", "the continuous (order, dead time) with the least AIC (MATLAB selstruc 'aic') among the orders "
                        "without a pole-zero cancellation (<model>.pole_zero_cancellation) or a pole faster than the "
                        "Nyquist frequency (<model>.pole_beyond_nyquist); FIR lengths compete in the "
                        "table (best_fir) but a model file needs a continuous filter"},
          {"candidates", t},
          {"best_fir", best(a.best_fir)},
          {"best_continuous", best(a.best_continuous)},
          {"selected", sel},
          {"used", {{"model", model_key(used)},
                    {"by", forced ? "--model" : runs_ > 1 ? "auto: least AIC summed over the joints" : "auto"}}}};
      // Each model says whether it is the selected one and whether -o writes it.
      for (int m = 1; m <= 3; ++m) {
        const char* key = model_key(model_of_order(m));
        j[key]["selected"] = a.selected_order() == m;
        j[key]["used"] = used == model_of_order(m);
      }
      j["fir"]["used"] = used == ActuatorModel::kFir;
    }
    Json bands = Json::array();
    for (auto [lo, hi] : a.low_coherence_bands) bands.push_back(Json::array({lo, hi}));
    j["low_coherence_bands"] = bands;
    j["warnings"] = a.warnings;
    return j;
  }

  void print_json(const std::vector<JointRun>& runs, const ActuatorLog& log) const {
    Json j;
    j["command"] = "identify actuator";
    j["log"] = log_file;
    if (!validate_file.empty()) j["validation_log"] = validate_file;
    j["method"] = spectrum_only ? "F = Sxy/Sxx (Welch) only" : kMethod;
    j["units"] = "s, rad/s; gains in output unit per input unit";
    j["sample_time"] = log.sample_time;
    if (!sample_time)
      j["sampling"] = {{"time_column_unit", time_unit},
                       {"logged_rows", log.logged_rows},
                       {"median_step", log.median_step},
                       {"max_step_deviation", log.max_step_deviation},
                       {"resampled", log.resampled},
                       {"resample_method", log.resampled ? Json("linear interpolation between the two logged "
                                                                "neighbours of each grid time")
                                                         : Json(nullptr)}};
    Json arr = Json::array();
    for (const auto& r : runs) arr.push_back(joint_json(r));
    j["joints"] = arr;
    std::cout << j.dump(2) << "\n";
  }

  void print_summary(const std::vector<JointRun>& runs, const ActuatorLog& log) const {
    fmt::print("Actuator input-filter identification (thesis 6.3.1) of {}: {} samples, T = {:.6g} s\n",
               log_file, log.rows, log.sample_time);
    if (!sample_time)
      fmt::print("Sampling: median time step {:.6g} s, max |dt - median| {:.3g} s{}\n", log.median_step,
                 log.max_step_deviation,
                 log.resampled ? fmt::format("; resampled to T = {:.6g} s by linear interpolation ({} logged rows, {} "
                                             "on the grid)",
                                             log.sample_time, log.logged_rows, log.rows)
                               : std::string());
    for (const auto& r : runs) {
      const auto& a = r.result;
      fmt::print("{}{} -> {}\n", r.joint ? fmt::format("joint {}: ", r.joint) : std::string(),
                 r.channel.input_column, r.channel.output_column);
      fmt::print("  Welch         {} window, {} samples per segment, {} overlap, {} segments\n",
                 window_name(opt.welch.window), opt.welch.segment_length, opt.welch.overlap_samples(),
                 a.spectrum.segments);
      if (spectrum_only) continue;
      const int dly = used == ActuatorModel::kFir ? a.delay_samples : used_delay(r);
      fmt::print("  dead time     {} sample{} ({:.4g} s)", dly, dly == 1 ? "" : "s", dly * a.sample_time);
      if (r.dead_time && r.dead_time->ok)
        fmt::print(" = {} controller sample{} at T = {:.6g} s", r.dead_time->samples,
                   r.dead_time->samples == 1 ? "" : "s", *T_ctrl);
      else if (r.dead_time)
        fmt::print(" = {:.6g} controller samples at T = {:.6g} s: not a whole number", r.dead_time->exact, *T_ctrl);
      fmt::print("\n");
      if (r.holdout_first > 0)
        fmt::print("  validation    held out: the last {:g} % of the log ({} samples from sample {}); estimated on the "
                   "first {} samples\n",
                   100 * holdout, r.channel.input.size() - r.holdout_first, r.holdout_first, a.samples);
      else if (r.validation)
        fmt::print("  validation    {} ({} samples)\n", validate_file, r.validation_samples);
      std::string taps;
      for (double h : a.fir.model.taps) taps += fmt::format("{}{:.4g}", taps.empty() ? "" : ", ", h);
      auto vfit = [&](double v) { return r.validation ? fmt::format(", validation {:.2f} %", v) : std::string(); };
      fmt::print("  FIR ({} taps, lags 0..{}, first significant lag {}) [{}], DC gain {:.4g}, fit {:.2f} %{}\n",
                 a.fir.model.taps.size(), a.fir.model.taps.size() - 1, a.fir.delay_samples, taps,
                 a.fir.dc_gain, a.fir.fit_percent, vfit(r.validation ? r.validation->fir : 0));
      // A model's dead time is printed where it differs from the one reported above.
      const int shown = used == ActuatorModel::kFir ? a.delay_samples : used_delay(r);
      auto own_delay = [&](const ContinuousSummary& cs) {
        return cs.delay == shown ? std::string() : fmt::format(" (dead time {} samples)", cs.delay);
      };
      fmt::print("  first order   {} / ({}): pole {} rad/s, DC gain {:.4g}, -3 dB {}, fit {:.2f} %{}{}\n",
                 fmt_poly(a.first.tf.num), fmt_poly(a.first.tf.den), fmt_pole(a.first.poles[0]),
                 a.first.dc_gain, fmt_w(a.first.bandwidth_3db), a.first.fit_percent,
                 vfit(r.validation ? r.validation->first : 0), own_delay(a.first));
      for (auto [label, cs, v] : {std::tuple{"second order ", &a.second, r.validation ? r.validation->second : 0},
                                  std::tuple{"third order  ", &a.third, r.validation ? r.validation->third : 0}}) {
        std::string ps;
        for (auto p : cs->poles) ps += (ps.empty() ? "" : ", ") + fmt_pole(p);
        fmt::print("  {} ({}) / ({}): poles {} rad/s, DC gain {:.4g}, -3 dB {}, fit {:.2f} %{}{}\n", label,
                   fmt_poly(cs->tf.num), fmt_poly(cs->tf.den), ps, cs->dc_gain, fmt_w(cs->bandwidth_3db),
                   cs->fit_percent, vfit(v), own_delay(*cs));
      }
      fmt::print("  excitation    persistently exciting of order {}{} (tested up to {}); {:.0f} % of the bins with "
                 "coherence >= {:g}\n",
                 a.excitation.pe_order, a.excitation.pe_order == a.excitation.tested ? " or more" : "",
                 a.excitation.tested, 100 * a.coherent_fraction, opt.coherence_threshold);
      for (auto [name, ok, why] : {std::tuple{"FIR", a.fir.accepted, a.fir.reason},
                                   std::tuple{"first order", a.first.accepted, a.first.reason},
                                   std::tuple{"second order", a.second.accepted, a.second.reason},
                                   std::tuple{"third order", a.third.accepted, a.third.reason}})
        if (!ok) fmt::print("  REJECTED      {}: {}\n", name, why);
      if (a.best_fir >= 0 && a.best_continuous >= 0) {
        const auto& bf = a.candidates[static_cast<std::size_t>(a.best_fir)];
        const auto& bc = a.candidates[static_cast<std::size_t>(a.best_continuous)];
        fmt::print("  AIC           best FIR {} taps (lags 0..{}); selected: continuous order {} at dead time {} "
                   "({} candidates, --json lists them); -o writes the {} model ({})\n",
                   bf.order, bf.order - 1, bc.order, bc.delay, a.candidates.size(), model_key(used),
                   forced ? "--model" : runs_ > 1 ? "auto, AIC summed over the joints" : "auto");
      }
      auto rs = [](const ResidualAnalysis& q) {
        return fmt::format("{} (max |r_e| {:.3g}), {} (max |r_eu| {:.3g})", q.whiteness_pass ? "white" : "NOT white",
                           q.max_autocorrelation, q.independence_pass ? "independent" : "NOT independent",
                           q.max_cross_correlation);
      };
      fmt::print("  residuals     {} lags, simultaneous 99 % band {:.3g}: FIR {}; first order {}; second order {}; "
                 "third order {}\n",
                 a.second.residuals.lags, a.second.residuals.simultaneous_bound_99, rs(a.fir.residuals),
                 rs(a.first.residuals), rs(a.second.residuals), rs(a.third.residuals));
    }
  }

  void write_curve(const std::vector<JointRun>& runs, const std::vector<std::string>& inputs) const {
    AtomicOutputFile f(curve_file, inputs);
    std::vector<std::string> head;
    if (!joints_spec.empty()) head.push_back("joint");
    for (const char* c : {"w", "freq_hz", "mag", "phase_deg", "coherence", "pxx", "pyy"}) head.push_back(c);
    if (!spectrum_only)
      for (const char* c : {"fir_mag", "fir_phase_deg", "first_mag", "first_phase_deg", "second_mag",
                            "second_phase_deg", "third_mag", "third_phase_deg"})
        head.push_back(c);
    f.stream() << csv_row(head) << "\n";
    auto deg = [](std::complex<double> z) { return std::arg(z) * 180.0 / kPi; };
    for (const auto& r : runs) {
      const auto& a = r.result;
      const auto& S = a.spectrum;
      std::vector<std::complex<double>> hf, h1, h2, h3;
      if (!spectrum_only) {  // each continuous model with its own dead time
        hf = a.fir.model.response(S.omega, a.sample_time);
        h1 = a.first.tf.response_zoh(S.omega, a.sample_time, a.first.delay);
        h2 = a.second.tf.response_zoh(S.omega, a.sample_time, a.second.delay);
        h3 = a.third.tf.response_zoh(S.omega, a.sample_time, a.third.delay);
      }
      for (std::size_t k = 0; k < S.omega.size(); ++k) {
        std::vector<std::string> row;
        if (!joints_spec.empty()) row.push_back(std::to_string(r.joint));
        for (double v : {S.omega[k], S.omega[k] / (2 * kPi), std::abs(S.F[k]), deg(S.F[k]), S.coherence[k],
                         S.Sxx[k], S.Syy[k]})
          row.push_back(csv_number(v));
        if (!spectrum_only)
          for (double v : {std::abs(hf[k]), deg(hf[k]), std::abs(h1[k]), deg(h1[k]), std::abs(h2[k]), deg(h2[k]),
                           std::abs(h3[k]), deg(h3[k])})
            row.push_back(csv_number(v));
        f.stream() << csv_row(row) << "\n";
      }
    }
    f.commit();
  }

  void write_frd(const std::vector<JointRun>& runs, const std::vector<std::string>& inputs) const {
    std::vector<FrdData> chans;
    for (const auto& r : runs) {
      const auto& a = r.result;
      FrdData c;
      c.joint = joints_spec.empty() ? 0 : r.joint;
      c.sample_time = a.sample_time;
      c.omega = a.spectrum.omega;
      c.response = a.spectrum.F;
      c.coherence = a.spectrum.coherence;
      if (!spectrum_only) {  // accepted models only; continuous ones as c2d(tf(num, den, 'InputDelay', d T), T, 'zoh')
        if (a.fir.accepted) {
          FrdModel m{"fir", a.fir.model.taps, std::vector<double>(a.fir.model.taps.size(), 0.0), a.sample_time, 0.0};
          m.den[0] = 1.0;
          c.models.push_back(m);
        }
        const double Ts = a.sample_time;
        if (a.first.accepted)
          c.models.push_back({"first_order", a.first.tf.num, a.first.tf.den, 0.0, a.first.delay * Ts});
        if (a.second.accepted)
          c.models.push_back({"second_order", a.second.tf.num, a.second.tf.den, 0.0, a.second.delay * Ts});
        if (a.third.accepted)
          c.models.push_back({"third_order", a.third.tf.num, a.third.tf.den, 0.0, a.third.delay * Ts});
      }
      chans.push_back(std::move(c));
    }
    AtomicOutputFile f(frd_file, inputs);
    const bool mat = frd_file.size() >= 4 && (frd_file.substr(frd_file.size() - 4) == ".mat" ||
                                              frd_file.substr(frd_file.size() - 4) == ".MAT");
    if (mat)
      write_frd_mat(f.temp_path(), chans);  // matio writes the temporary file; commit() renames it
    else
      write_frd_csv(f.stream(), chans);
    f.commit();
  }

  // Per joint (a column each): Bode magnitude with the 99 % band and the -3 dB marks, phase with its
  // band, coherence, and the residual analysis of the --model chosen (autocorrelation and input
  // cross-correlation over -M..M with the 99 % bands).
  void write_plot(const std::vector<JointRun>& runs) const {
    using plot::format_number;
    const double fscale = hz ? 1.0 / (2 * kPi) : 1.0;
    const std::string xlabel = hz ? "f [Hz]" : "w [rad/s]";
    const ActuatorModel chosen = used;  // the model -o writes (--model, or the AIC selection)
    constexpr int kRows = 5;
    const std::size_t ncol = runs.size();
    std::vector<plot::Panel> panels(kRows * ncol);
    for (std::size_t j = 0; j < ncol; ++j) {
      const auto& r = runs[j];
      const auto& a = r.result;
      const auto& S = a.spectrum;
      const std::string who = r.joint ? fmt::format("joint {}: ", r.joint) : std::string();
      const std::string params = fmt::format("{} -> {}, T = {} s, dead time {} T", r.channel.input_column,
                                             r.channel.output_column, format_number(a.sample_time),
                                             a.delay_samples);
      std::vector<double> w;
      for (std::size_t k = 1; k < S.omega.size(); ++k) w.push_back(S.omega[k] * fscale);
      auto mags = [&](const std::vector<std::complex<double>>& h) {
        std::vector<double> m;
        for (std::size_t k = 1; k < h.size(); ++k) m.push_back(20.0 * std::log10(std::abs(h[k])));
        return m;
      };
      auto phases = [&](const std::vector<std::complex<double>>& h) {  // unwrapped, degrees
        std::vector<double> ph;
        double prev = 0, offset = 0;
        for (std::size_t k = 1; k < h.size(); ++k) {
          double v = std::arg(h[k]) * 180 / kPi;
          if (!std::isfinite(v)) {
            ph.push_back(v);
            continue;
          }
          if (!ph.empty()) {
            while (v + offset - prev > 180) offset -= 360;
            while (v + offset - prev < -180) offset += 360;
          }
          prev = v + offset;
          ph.push_back(prev);
        }
        return ph;
      };
      plot::Panel& pm = panels[0 * ncol + j];
      plot::Panel& pp = panels[1 * ncol + j];
      plot::Panel& pc = panels[2 * ncol + j];
      pm.title = fmt::format("{}|F| (Fig. 6.4): {}", who, params);
      pm.ylabel = "|F| [dB]";
      pp.title = who + "phase of F";
      pp.ylabel = "phase [deg]";
      pc.title = fmt::format("{}coherence (Welch, {} window, {} segments of {})", who, window, S.segments, segment);
      pc.ylabel = "coherence [-]";
      pc.ylim = std::make_pair(0.0, 1.05);
      pc.legend = plot::LegendPosition::kBottomLeft;
      pm.legend = pp.legend = plot::LegendPosition::kBottomLeft;
      for (plot::Panel* p : {&pm, &pp, &pc}) {
        p->xlabel = xlabel;
        p->logx = true;
      }
      // Models first (thin lines), the data over them as points, so the data stays visible.
      struct Model {
        const char* name;
        const ContinuousSummary* s;
        int color;
      };
      if (!spectrum_only) {
        const auto fir = a.fir.model.response(S.omega, a.sample_time);
        const std::string firname = fmt::format("FIR, {} taps", a.fir.model.taps.size());
        pm.series.push_back({firname, w, mags(fir), false, true, 5, 1.2});
        pp.series.push_back({firname, w, phases(fir), false, true, 5, 1.2});
        for (const Model& m : {Model{"first order", &a.first, 4}, Model{"second order", &a.second, 3},
                               Model{"third order", &a.third, 9}}) {
          if (m.s->tf.den.empty()) continue;  // not fitted
          const auto h = m.s->tf.response_zoh(S.omega, a.sample_time, m.s->delay);  // each order's own dead time
          const bool is_used = chosen == model_of_order(m.s == &a.first ? 1 : m.s == &a.second ? 2 : 3);
          const std::string name =
              fmt::format("{}{}{}", m.name, m.s->accepted ? "" : " (rejected)", is_used ? " (written by -o)" : "");
          if (!m.s->covariance.empty()) {  // the 99 % band (delta method)
            const BodeBand b = bode_band(*m.s, S.omega, a.sample_time, m.s->delay);
            plot::Band bm{fmt::format("{} 99 % band", m.name), w, {}, {}, m.color};
            plot::Band bp{"", w, {}, {}, m.color};
            const auto ph = phases(h);
            for (std::size_t i = 1; i < b.omega.size(); ++i) {
              bm.hi.push_back(20 * std::log10(b.magnitude[i] + b.z * b.magnitude_std[i]));
              bm.lo.push_back(20 * std::log10(std::max(b.magnitude[i] - b.z * b.magnitude_std[i], 1e-300)));
              bp.lo.push_back(ph[i - 1] - b.z * b.phase_std_deg[i]);
              bp.hi.push_back(ph[i - 1] + b.z * b.phase_std_deg[i]);
            }
            pm.bands.push_back(std::move(bm));
            pp.bands.push_back(std::move(bp));
          }
          pm.series.push_back({name, w, mags(h), false, false, m.color, 1.2});
          pp.series.push_back({name, w, phases(h), false, false, m.color, 1.2});
          if (std::isfinite(m.s->bandwidth_3db) && m.s->bandwidth_3db > 0) {
            const double f3 = m.s->bandwidth_3db * fscale;
            pm.markers.push_back({f3, 20 * std::log10(std::abs(m.s->dc_gain)) - 10 * std::log10(2.0),
                                  fmt::format("{} -3 dB: {} {}", m.name, format_number(f3, 4), hz ? "Hz" : "rad/s"),
                                  true});
          }
        }
      }
      pm.series.push_back({"data Sxy/Sxx (6.8)", w, mags(S.F), true, false, 1, 1.0, 0.6});
      pp.series.push_back({"data", w, phases(S.F), true, false, 1, 1.0, 0.6});
      pc.series.push_back({"coherence", w, std::vector<double>(S.coherence.begin() + 1, S.coherence.end()), true,
                           false, 1, 1.0, 0.6});
      pc.hlines.push_back(opt.coherence_threshold);

      // Residual analysis of the chosen model (FIR, first or second order).
      const ResidualAnalysis& ra =
          chosen == ActuatorModel::kFir ? a.fir.residuals : a.continuous(order_of(chosen)).residuals;
      const char* mname = chosen == ActuatorModel::kFir          ? "FIR"
                          : chosen == ActuatorModel::kFirstOrder ? "first order"
                          : chosen == ActuatorModel::kThirdOrder ? "third order"
                                                                 : "second order";
      plot::Panel& pa = panels[3 * ncol + j];
      plot::Panel& px = panels[4 * ncol + j];
      pa.xlabel = px.xlabel = "lag tau [samples]";
      pa.ylabel = "r_e(tau) [-]";
      px.ylabel = "r_eu(tau) [-]";
      if (spectrum_only || ra.lags == 0) {
        pa.title = who + "residual autocorrelation: no model (--spectrum-only)";
        px.title = who + "residual-input cross-correlation: no model";
      } else {
        pa.title = fmt::format("{}{} residual autocorrelation, {} lags: whiteness {}", who, mname, ra.lags,
                               ra.whiteness_pass ? "pass" : "FAIL");
        px.title = fmt::format("{}{} residual-input cross-correlation (tau < 0: feedback): independence {}", who,
                               mname, ra.independence_pass ? "pass" : "FAIL");
        plot::Series ac{"r_e", {}, {}, true, false, 2};
        for (int t = 1; t <= ra.lags && t < static_cast<int>(ra.autocorrelation.size()); ++t) {
          ac.x.push_back(t);
          ac.y.push_back(ra.autocorrelation[static_cast<std::size_t>(t)]);
        }
        plot::Series xc{"r_eu", {}, {}, true, false, 2};
        for (std::size_t i = 0; i < ra.cross_correlation.size(); ++i) {
          xc.x.push_back(static_cast<double>(i) - ra.lags);
          xc.y.push_back(ra.cross_correlation[i]);
        }
        auto bands = [](plot::Panel& p, const plot::Series& s, double b99, double sim) {
          p.bands.push_back({fmt::format("99 % per lag (+-{})", format_number(b99, 3)), {s.x.front(), s.x.back()},
                             {-b99, -b99}, {b99, b99}, -1});
          p.series.push_back({fmt::format("99 % simultaneous (+-{})", format_number(sim, 3)), {s.x.front(), s.x.back()},
                              {sim, sim}, false, true, 1, 1.0});
          p.series.push_back({"", {s.x.front(), s.x.back()}, {-sim, -sim}, false, true, 1, 1.0});
          p.series.push_back(s);
          p.hlines.push_back(0);
        };
        if (!ac.x.empty()) bands(pa, ac, ra.bound_99, ra.simultaneous_bound_99);
        if (!xc.x.empty()) bands(px, xc, ra.cross_bound_99, ra.cross_simultaneous_bound_99);
        px.vlines.push_back(0);
      }
    }
    plot::Figure f;
    f.title = fmt::format("identify actuator: {}{}", log_file, hz ? " (frequency in Hz)" : "");
    f.panels = std::move(panels);
    f.columns = static_cast<int>(ncol);
    f.width_px = static_cast<int>(std::min<std::size_t>(ncol, 4)) * 700 + (ncol == 1 ? 300 : 0);
    f.panel_height_px = 330;
    plot::save(f, plot_file);
  }

  Json model_json(const JointRun& r, ActuatorModel m) const {
    const auto& a = r.result;
    Json j;
    if (r.joint) j["joint"] = r.joint;
    j["input"] = r.channel.input_column;
    j["output"] = r.channel.output_column;
    // The dead time with its units: seconds, controller samples at the tuning file's sample_time
    // (only with --tuning: a model file has no controller), and log samples at log_sample_time.
    if (m == ActuatorModel::kFir) {  // the taps start at lag 0: no separate dead time
      j["dead_time_s"] = 0.0;
      if (r.dead_time) j["dead_time_samples"] = 0;
      j["log_dead_time_samples"] = 0;
    } else {
      const int d = a.continuous(order_of(m)).delay;
      j["dead_time_s"] = r.dead_time ? r.dead_time->seconds : d * a.sample_time;
      if (r.dead_time) j["dead_time_samples"] = r.dead_time->samples;
      j["log_dead_time_samples"] = d;
    }
    Json body = m == ActuatorModel::kFir           ? fir_json(a.fir, a.sample_time)
                : m == ActuatorModel::kFirstOrder ? first_json(a.first)
                                                  : second_json(a.continuous(order_of(m)));
    // Only the keys the tuning-file reader knows (control_io read_actuator): the diagnostics
    // (residual_analysis, accepted, ...) stay in the --json report.
    for (const char* k : {"taps", "gain", "pole", "numerator", "denominator", "poles", "dc_gain", "bandwidth_3db",
                          "fit_percent", "converged"})
      if (body.contains(k)) j[k] = body[k];
    return j;
  }

  void write_model(const std::vector<JointRun>& runs, const ActuatorLog& log, ActuatorModel m,
                   const std::vector<std::string>& inputs) const {
    Json sec;
    sec["model"] = model_key(m);
    sec["description"] =
        m == ActuatorModel::kFir
            ? "tau[k] = sum_i taps[i] tau_fw[k - log_dead_time_samples - i] at log_sample_time"
            : "tau = G(s) tau_fw delayed by dead_time_s (dead_time_samples controller samples at the file's "
              "sample_time), G = numerator/denominator (descending powers of s), ZOH at the sample time";
    sec["log_sample_time"] = log.sample_time;
    sec["method"] = kMethod;
    Json arr = Json::array();
    for (const auto& r : runs) arr.push_back(model_json(r, m));
    sec["joints"] = arr;
    if (!tuning_in.empty()) {
      std::vector<std::string> extra;
      for (const auto& f : inputs)
        if (f != tuning_in) extra.push_back(f);
      tuning_file::add_section(tuning_in, out_file, "actuator", sec, command_line(), extra);
    } else {
      Json doc;
      doc["format"] = "teletune-actuator-model";
      doc["version"] = 1;
      doc["actuator"] = sec;
      tuning_file::write_standalone(out_file, doc, command_line(), inputs);
    }
  }
};

// ---------------------------------------------------------------------------- synth actuator
struct SynthActuatorCmd {
  SynthActuatorOptions opt;
  std::string filter = "f2", snr = "30", joints_spec, out_file, input_name = "tau_fw", output_name = "tau";
  int digits = 0;

  int run() {
    if (filter == "f1" || filter == "F1")
      opt.filter = ThesisFilter::kF1;
    else if (filter == "f2" || filter == "F2")
      opt.filter = ThesisFilter::kF2;
    else
      throw UsageError(fmt::format("--filter '{}': expected f1 or f2", filter));
    opt.snr_db = parse_db(snr, "--snr");
    if (digits < 0 || digits > 17) throw UsageError("--digits must be in 0..17");
    std::vector<std::string> in_names, out_names;
    if (joints_spec.empty()) {
      opt.joints = {1};
      in_names = {input_name};
      out_names = {output_name};
    } else {
      opt.joints = parse_joint_list(joints_spec);
      for (int j : opt.joints) {
        in_names.push_back(input_name + "_" + std::to_string(j));
        out_names.push_back(output_name + "_" + std::to_string(j));
      }
    }
    const SynthActuatorLog log = synth_actuator(opt);
    auto num = [&](double v) { return digits ? fmt::format("{:.{}g}", v, digits) : csv_number(v); };
    AtomicOutputFile f(out_file);
    auto& os = f.stream();
    const ContinuousTf F = thesis_filter(opt.filter);
    os << fmt::format("# teletune synth actuator: tau = F(s) tau_fw delayed by {} sample(s), ZOH at T = {} s\n",
                      opt.delay, opt.sample_time);
    os << fmt::format("# F = {} = ({}) / ({}); excitation white Gaussian, std {} N m; output noise SNR {} dB\n",
                      filter, fmt_poly(F.num), fmt_poly(F.den), opt.amplitude, snr);
    os << fmt::format("# seed {}, duration {} s, joints {}, digits {}\n", opt.seed, opt.duration,
                      joints_spec.empty() ? "1 (unnamed)" : joints_spec, digits);
    std::vector<std::string> head = {"time"};
    for (std::size_t i = 0; i < in_names.size(); ++i) {
      head.push_back(in_names[i]);
      head.push_back(out_names[i]);
    }
    os << csv_row(head) << "\n";
    std::string line;
    for (std::size_t k = 0; k < log.time.size(); ++k) {
      line = csv_number(log.time[k]);
      for (std::size_t i = 0; i < log.input.size(); ++i) {
        line += ',';
        line += num(log.input[i][k]);
        line += ',';
        line += num(log.output[i][k]);
      }
      os << line << '\n';
    }
    f.commit();
    return 0;
  }
};

}  // namespace

void register_actuator_commands(CLI::App& root, Registry& reg) {
  {
    auto cmd = std::make_shared<IdentifyActuatorCmd>();
    CLI::App* g = command_group(root, "identify", "Identify models from logs");
    CLI::App* a = g->add_subcommand("actuator", "Actuator input filter tau_fw -> tau from a logged CSV (thesis 6.3.1)");
    a->footer(
        "Reports the dead time (whole samples), the empirical response F = Sxy/Sxx (6.8) with coherence\n"
        "(Welch), an FIR model (6.10) and continuous K/(s+p) (6.12) and (b1 s + b0)/(s^2 + a1 s + a0)\n"
        "(6.11) models with poles, DC gain, -3 dB bandwidth (relative to the DC gain) and fit\n"
        "100 (1 - |y - yhat| / |y - mean y|) %.\n"
        "Fit method: output error in the time domain on the ZOH-discretised model (Ceres), because the\n"
        "torque reference is held over each sample (ZOH is exact), white output noise leaves it\n"
        "consistent, it minimises the very residual the fit % reports, and Welch leakage/resolution\n"
        "do not bias it. The dead time is the d that minimises the second-order output-error residual\n"
        "(the ZOH model already lags one sample: a one-sample read delay is reported as 1).\n"
        "Coherence below --coherence-threshold is reported as a warning (the result stays usable).\n"
        "Examples:\n"
        "  teletune identify actuator --log data/actuator/f2_joint1.csv --input-col tau_fw --output-col tau\n"
        "  teletune identify actuator --log data/actuator/f2_7joints.csv --joints 1..7 \\\n"
        "      --input-col tau_fw_{i} --output-col tau_{i} --json\n"
        "  teletune identify actuator --log est.csv --input-col tau_fw --output-col tau --validate val.csv \\\n"
        "      --curve f.csv --plot f.png --tuning in.json -o out.json --model first");
    a->add_option("--log", cmd->log_file, "Input log: CSV with a header row of column names, or MATLAB .mat (see README)")->required();
    // --input/--output: the column options' names before 0.x (they read like files, issue 16):
    // deprecated aliases for one release, with a warning.
    add_column_options(a, {{"--input-col", "--input", "Input column (feed-forward torque tau_fw); may contain {i}",
                            &cmd->input_col},
                           {"--output-col", "--output", "Output column (applied torque tau); may contain {i}",
                            &cmd->output_col}});
    auto* t = a->add_option("--time", cmd->time_col,
                            "Time column in s (default 'time', else 't'); must increase regularly");
    add_nan_option(a, cmd->nan);
    a->add_option("--time-unit", cmd->time_unit, "Unit of the time column: s (default), ms, us or ns");
    a->add_option("--resample", cmd->resample,
                  "Put a log with jittered time stamps on a uniform grid of step T s (linear interpolation) "
                  "before the spectral and output-error methods");
    a->add_option("--sample-time", cmd->sample_time, "Sample time T in s (then no time column is read)")->excludes(t);
    a->add_option("--time-tolerance", cmd->time_tolerance,
                  "Allowed relative deviation of a time step from the median step (default 0.01)");
    a->add_option("--joints", cmd->joints_spec, "Joints to identify, e.g. 1..7 or 1,3: expands {i} in the column options");
    a->add_option("--validate", cmd->validate_file, "Second log: report each model's fit on it");
    a->add_option("--holdout", cmd->holdout,
                  "Without --validate: estimate on the first 1 - F of the log, validate on its last F "
                  "(default 0.25; 0: estimate on every sample, no validation)")
        ->check(CLI::Range(0.0, 0.9));
    a->add_option("--fir-taps", cmd->opt.fir_taps, "FIR taps after the dead time d (default 4, as (6.10)); the FIR covers lags 0 .. d + N - 1");
    a->add_option("--max-delay", cmd->opt.max_delay, "Largest dead time tried, samples (default 10)");
    a->add_option("--delay", cmd->opt.fixed_delay, "Use this dead time (samples) instead of searching")
        ->check(CLI::NonNegativeNumber);
    a->add_option("--resid-lags", cmd->opt.residuals.lags,
                  "Lags of the residual analysis (whiteness, input cross-correlation at -M..M; default 25, "
                  "as MATLAB resid)");
    a->add_option("--window", cmd->window, "Welch window: hann (default), hamming, boxcar");
    a->add_option("--segment", cmd->segment, "Welch segment length in samples (default 256)");
    a->add_option("--overlap", cmd->opt.welch.overlap, "Welch segment overlap fraction in [0, 1) (default 0.5)");
    a->add_option("--coherence-threshold", cmd->opt.coherence_threshold,
                  "Warn about bins with coherence below this (default 0.5)");
    a->add_flag("--spectrum-only", cmd->spectrum_only, "Only the Welch estimate (no delay search, no models)");
    a->add_option("--threads", cmd->threads,
                  "Threads for reading the log and for the Welch sums (default: all cores; the "
                  "results are identical for any count)")
        ->check(CLI::Range(1, 1024));
    a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
    a->add_option("--curve", cmd->curve_file,
                  "CSV: w, freq_hz, |F|, phase_deg, coherence, pxx, pyy and each model's ZOH response (with delay)");
    a->add_option("--frd", cmd->frd_file,
                  "Empirical frequency response and the accepted models (numerator/denominator) for MATLAB frd/tf "
                  "and python-control: .mat (MATLAB 5) by extension, else CSV with columns omega_rad_s, real, imag, "
                  "magnitude, phase_deg, coherence (see README)");
    a->add_option("--plot", cmd->plot_file,
                  "Bode magnitude, phase and coherence of data and models with the 99 % bands and -3 dB marks, and "
                  "the residual analysis of the model written by -o (PNG, SVG or PDF by the extension; Fig. 6.4)");
    a->add_flag("--hz", cmd->hz, "--plot: frequency axis in Hz (default rad/s)");
    a->add_option("--model", cmd->model,
                  "Model written by -o: auto (default: the continuous order and dead time with the least AIC; "
                  "over several joints the order with the least summed AIC), first, second, third (or 1, 2, 3) "
                  "or fir");
    a->add_option("--tuning", cmd->tuning_in, "Tuning file to extend with section \"actuator\" (needs -o)");
    a->add_option("-o,--out", cmd->out_file, "Output: the extended tuning file, or (without --tuning) a model file");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
  {
    auto cmd = std::make_shared<SynthActuatorCmd>();
    CLI::App* g = command_group(root, "synth", "Generate seeded synthetic example logs");
    CLI::App* a = g->add_subcommand("actuator", "Seeded synthetic actuator log: tau = F(s) tau_fw (thesis F1 or F2)");
    a->footer(
        "tau[k] = F_zoh(q) tau_fw[k - delay] + noise, with F1 = 74.93/(s + 72.9) (6.12) or\n"
        "F2 = (-24.42 s + 2.486e4)/(s^2 + 304.3 s + 2.486e4) (6.11), ZOH at --sample-time, white Gaussian\n"
        "excitation and white Gaussian output noise at --snr dB (10 log10 of the variance ratio).\n"
        "Columns: time, tau_fw, tau (or time, tau_fw_1, tau_1, ... with --joints). Example:\n"
        "  teletune synth actuator --filter f2 --seed 1 --duration 60 --snr 30 -o f2_joint1.csv");
    a->add_option("-o,--out", cmd->out_file, "Output CSV")->required();
    a->add_option("--filter", cmd->filter, "f1 or f2 (default f2)");
    a->add_option("--seed", cmd->opt.seed, "Random seed (default 1)");
    a->add_option("--duration", cmd->opt.duration, "Duration in s (default 60)");
    a->add_option("--sample-time", cmd->opt.sample_time, "Sample time in s (default 0.004)");
    a->add_option("--delay", cmd->opt.delay, "Read delay in samples (default 1)");
    a->add_option("--snr", cmd->snr, "Output SNR in dB, or inf for no noise (default 30)");
    a->add_option("--amplitude", cmd->opt.amplitude, "Excitation standard deviation, N m (default 1)");
    a->add_option("--joints", cmd->joints_spec, "Joints, e.g. 1..7: columns tau_fw_<i>, tau_<i>, independent streams");
    a->add_option("--input-name", cmd->input_name, "Input column name (default tau_fw)");
    a->add_option("--output-name", cmd->output_name, "Output column name (default tau)");
    a->add_option("--digits", cmd->digits, "Significant digits of the torques (default 0 = exact round trip)");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
}

}  // namespace teletune::cli
