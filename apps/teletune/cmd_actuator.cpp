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
    "dead time: argmin over d of the second-order output-error residual; F = Sxy/Sxx (Welch); "
    "FIR by least squares; K/(s+p) and (b1 s + b0)/(s^2 + a1 s + a0) by output error on the "
    "ZOH-discretised model (Ceres, Levenberg-Marquardt)";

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

ActuatorModel parse_model(const std::string& s) {
  if (s == "second" || s == "second_order" || s == "2") return ActuatorModel::kSecondOrder;
  if (s == "first" || s == "first_order" || s == "1") return ActuatorModel::kFirstOrder;
  if (s == "fir") return ActuatorModel::kFir;
  throw UsageError(fmt::format("--model '{}': expected first, second or fir", s));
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

Json fir_json(const FirSummary& f, double Ts) {
  return Json{{"taps", vec_json(f.model.taps)}, {"dc_gain", json_number(f.dc_gain)},
              {"first_lag", f.model.delay},
              {"tap_std", vec_json(f.model.tap_std)},
              {"delay_samples", f.delay_samples},
              {"dead_time_s", f.delay_samples * Ts},
              {"fit_percent", json_number(f.fit_percent)}, {"residual_analysis", residual_json(f.residuals)},
              {"accepted", f.accepted}, {"reason", f.accepted ? Json(nullptr) : Json(f.reason)}};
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

Json first_json(const ContinuousSummary& s) {
  return Json{{"gain", s.tf.num[0]},
              {"pole", -s.tf.den[1]},            // the pole of gain / (s + a): -a [rad/s] (issue 16)
              {"pole_magnitude", s.tf.den[1]},   // a [rad/s]: what "pole" held before issue 16
              {"numerator", vec_json(s.tf.num)},
              {"denominator", vec_json(s.tf.den)},
              {"dc_gain", json_number(s.dc_gain)},
              {"bandwidth_3db", json_number(s.bandwidth_3db)},
              {"fit_percent", json_number(s.fit_percent)},
              {"converged", s.converged},
              {"residual_analysis", residual_json(s.residuals)},
              {"accepted", s.accepted},
              {"reason", s.accepted ? Json(nullptr) : Json(s.reason)}};
}
Json second_json(const ContinuousSummary& s) {
  return Json{{"numerator", vec_json(s.tf.num)},
              {"denominator", vec_json(s.tf.den)},
              {"poles", poles_json(s.poles)},
              {"dc_gain", json_number(s.dc_gain)},
              {"bandwidth_3db", json_number(s.bandwidth_3db)},
              {"fit_percent", json_number(s.fit_percent)},
              {"converged", s.converged},
              {"residual_analysis", residual_json(s.residuals)},
              {"accepted", s.accepted},
              {"reason", s.accepted ? Json(nullptr) : Json(s.reason)}};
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
  std::string curve_file, plot_file, model = "second", tuning_in, out_file, frd_file;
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
    const ActuatorModel chosen = parse_model(model);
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
        throw UsageError("--joints needs '{i}' in --input and --output (e.g. --input tau_fw_{i})");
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
      if (chosen == ActuatorModel::kFir &&
          std::abs(log.sample_time - *T_ctrl) > tuning_file::kSampleTimeRelTolerance * std::max(log.sample_time, *T_ctrl))
        throw InputError(InputLocation(log_file),
                         fmt::format("sample time {:.6g} s differs from {}'s sample_time {:.6g} s: FIR taps are per "
                                     "log sample and do not hold at the controller's sample time; use --model first "
                                     "or second",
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

    if (T_ctrl && !spectrum_only)
      for (auto& r : runs) r.dead_time = tuning_file::convert_dead_time(r.result.delay_samples, log.sample_time, *T_ctrl);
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
          throw ComputationError(fmt::format("{}every model was rejected (FIR: {}; first order: {}; second order: {}); "
                                             "no file written",
                                             who, r.result.fir.reason, r.result.first.reason, r.result.second.reason));
        const auto& a = r.result;
        const bool ok = chosen == ActuatorModel::kFir ? a.fir.accepted
                        : chosen == ActuatorModel::kFirstOrder ? a.first.accepted
                                                               : a.second.accepted;
        if (!out_file.empty() && !ok)
          throw ComputationError(fmt::format("{}the --model {} chosen for -o was rejected ({}); not written to {}", who,
                                             model,
                                             chosen == ActuatorModel::kFir ? a.fir.reason
                                             : chosen == ActuatorModel::kFirstOrder ? a.first.reason
                                                                                   : a.second.reason,
                                             out_file));
      }
    std::vector<std::string> inputs;
    for (const auto& f : {log_file, validate_file, tuning_in})
      if (!f.empty()) inputs.push_back(f);
    if (!curve_file.empty()) write_curve(runs, inputs);
    if (!frd_file.empty()) write_frd(runs, inputs);
    if (!plot_file.empty()) write_plot(runs);
    if (!out_file.empty()) write_model(runs, log, chosen, inputs);
    return 0;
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
    j["delay_samples"] = a.delay_samples;  // log samples
    j["dead_time_s"] = a.delay_samples * a.sample_time;
    if (r.dead_time) {  // with --tuning: in controller samples at the file's sample time
      j["controller_sample_time"] = *T_ctrl;
      j["dead_time_samples"] = r.dead_time->ok ? Json(r.dead_time->samples) : Json(nullptr);
      j["dead_time_controller_samples_exact"] = r.dead_time->exact;
    }
    j["delay_search_sse"] = vec_json(a.delay_sse);
    j["delay_samples_counts"] =
        "whole log samples of dead time beyond the zero-order hold's one-sample step of the continuous models "
        "(a strictly proper ZOH model already lags one sample: a one-sample read delay is 1); dead_time_s = "
        "delay_samples * sample_time. fir.delay_samples: the FIR's own, the first lag (from 0, ZOH step "
        "included) whose tap differs from 0 at 99 %";
    j["fir"] = fir_json(a.fir, a.sample_time);
    j["first_order"] = first_json(a.first);
    j["second_order"] = second_json(a.second);
    // Standard deviations (delta method from the output-error covariance) and the 99 % Bode band.
    for (auto [key, cs] : {std::pair{"first_order", &a.first}, std::pair{"second_order", &a.second}}) {
      j[key]["uncertainty"] = uncertainty_json(*cs);
      if (!cs->covariance.empty())
        j[key]["bode_band"] = bode_band_json(bode_band(*cs, a.spectrum.omega, a.sample_time, a.delay_samples));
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
      j["order_selection"] = {{"criterion", "AIC = N ln(SSE/N) + 2k; FPE = SSE/N (1 + k/N)/(1 - k/N)"},
                              {"candidates", t},
                              {"best_fir", best(a.best_fir)},
                              {"best_continuous", best(a.best_continuous)}};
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
      fmt::print("  dead time     {} sample{} ({:.4g} s)", a.delay_samples, a.delay_samples == 1 ? "" : "s",
                 a.delay_samples * a.sample_time);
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
      fmt::print("  first order   {} / ({}): pole {} rad/s, DC gain {:.4g}, -3 dB {}, fit {:.2f} %{}\n",
                 fmt_poly(a.first.tf.num), fmt_poly(a.first.tf.den), fmt_pole(a.first.poles[0]),
                 a.first.dc_gain, fmt_w(a.first.bandwidth_3db), a.first.fit_percent,
                 vfit(r.validation ? r.validation->first : 0));
      std::string ps;
      for (auto p : a.second.poles) ps += (ps.empty() ? "" : ", ") + fmt_pole(p);
      fmt::print("  second order  ({}) / ({}): poles {} rad/s, DC gain {:.4g}, -3 dB {}, fit {:.2f} %{}\n",
                 fmt_poly(a.second.tf.num), fmt_poly(a.second.tf.den), ps, a.second.dc_gain,
                 fmt_w(a.second.bandwidth_3db), a.second.fit_percent,
                 vfit(r.validation ? r.validation->second : 0));
      fmt::print("  excitation    persistently exciting of order {}{} (tested up to {}); {:.0f} % of the bins with "
                 "coherence >= {:g}\n",
                 a.excitation.pe_order, a.excitation.pe_order == a.excitation.tested ? " or more" : "",
                 a.excitation.tested, 100 * a.coherent_fraction, opt.coherence_threshold);
      for (auto [name, ok, why] : {std::tuple{"FIR", a.fir.accepted, a.fir.reason},
                                   std::tuple{"first order", a.first.accepted, a.first.reason},
                                   std::tuple{"second order", a.second.accepted, a.second.reason}})
        if (!ok) fmt::print("  REJECTED      {}: {}\n", name, why);
      if (a.best_fir >= 0 && a.best_continuous >= 0) {
        const auto& bf = a.candidates[static_cast<std::size_t>(a.best_fir)];
        const auto& bc = a.candidates[static_cast<std::size_t>(a.best_continuous)];
        fmt::print("  AIC           best FIR {} taps (lags 0..{}); best continuous order {} at dead time {} "
                   "({} candidates, --json lists them)\n",
                   bf.order, bf.order - 1, bc.order, bc.delay, a.candidates.size());
      }
      auto rs = [](const ResidualAnalysis& q) {
        return fmt::format("{} (max |r_e| {:.3g}), {} (max |r_eu| {:.3g})", q.whiteness_pass ? "white" : "NOT white",
                           q.max_autocorrelation, q.independence_pass ? "independent" : "NOT independent",
                           q.max_cross_correlation);
      };
      fmt::print("  residuals     {} lags, simultaneous 99 % band {:.3g}: FIR {}; first order {}; second order {}\n",
                 a.second.residuals.lags, a.second.residuals.simultaneous_bound_99, rs(a.fir.residuals),
                 rs(a.first.residuals), rs(a.second.residuals));
    }
  }

  void write_curve(const std::vector<JointRun>& runs, const std::vector<std::string>& inputs) const {
    AtomicOutputFile f(curve_file, inputs);
    std::vector<std::string> head;
    if (!joints_spec.empty()) head.push_back("joint");
    for (const char* c : {"w", "freq_hz", "mag", "phase_deg", "coherence", "pxx", "pyy"}) head.push_back(c);
    if (!spectrum_only)
      for (const char* c : {"fir_mag", "fir_phase_deg", "first_mag", "first_phase_deg", "second_mag",
                            "second_phase_deg"})
        head.push_back(c);
    f.stream() << csv_row(head) << "\n";
    auto deg = [](std::complex<double> z) { return std::arg(z) * 180.0 / kPi; };
    for (const auto& r : runs) {
      const auto& a = r.result;
      const auto& S = a.spectrum;
      std::vector<std::complex<double>> hf, h1, h2;
      if (!spectrum_only) {
        hf = a.fir.model.response(S.omega, a.sample_time);
        h1 = a.first.tf.response_zoh(S.omega, a.sample_time, a.delay_samples);
        h2 = a.second.tf.response_zoh(S.omega, a.sample_time, a.delay_samples);
      }
      for (std::size_t k = 0; k < S.omega.size(); ++k) {
        std::vector<std::string> row;
        if (!joints_spec.empty()) row.push_back(std::to_string(r.joint));
        for (double v : {S.omega[k], S.omega[k] / (2 * kPi), std::abs(S.F[k]), deg(S.F[k]), S.coherence[k],
                         S.Sxx[k], S.Syy[k]})
          row.push_back(csv_number(v));
        if (!spectrum_only)
          for (double v : {std::abs(hf[k]), deg(hf[k]), std::abs(h1[k]), deg(h1[k]), std::abs(h2[k]), deg(h2[k])})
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
        const double delay = a.delay_samples * a.sample_time;
        if (a.first.accepted) c.models.push_back({"first_order", a.first.tf.num, a.first.tf.den, 0.0, delay});
        if (a.second.accepted) c.models.push_back({"second_order", a.second.tf.num, a.second.tf.den, 0.0, delay});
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

  void write_plot(const std::vector<JointRun>& runs) const {
    std::vector<plot::Panel> panels;
    auto db = [](std::complex<double> z) { return 20.0 * std::log10(std::abs(z)); };
    for (const auto& r : runs) {
      const auto& a = r.result;
      const auto& S = a.spectrum;
      plot::Panel p;
      p.title = fmt::format("{}actuator input filter {} -> {} (thesis Fig. 6.4)",
                            r.joint ? fmt::format("Joint {}: ", r.joint) : std::string(),
                            r.channel.input_column, r.channel.output_column);
      p.xlabel = "w [rad/s]";
      p.ylabel = "|F| [dB]";
      p.logx = true;
      std::vector<double> w(S.omega.begin() + 1, S.omega.end());
      auto mags = [&](const std::vector<std::complex<double>>& h) {
        std::vector<double> m;
        for (std::size_t k = 1; k < h.size(); ++k) m.push_back(db(h[k]));
        return m;
      };
      p.series.push_back({"data Sxy/Sxx (6.8)", w, mags(S.F), true});
      if (!spectrum_only) {
        p.series.push_back({fmt::format("FIR, {} taps", a.fir.model.taps.size()), w,
                            mags(a.fir.model.response(S.omega, a.sample_time)), false, true});
        p.series.push_back({"first order", w, mags(a.first.tf.response_zoh(S.omega, a.sample_time, a.delay_samples))});
        p.series.push_back({"second order", w, mags(a.second.tf.response_zoh(S.omega, a.sample_time, a.delay_samples))});
        if (!a.second.covariance.empty()) {  // the 99 % band of the second-order magnitude (delta method)
          const BodeBand b = bode_band(a.second, S.omega, a.sample_time, a.delay_samples);
          std::vector<double> lo, hi;
          for (std::size_t k = 1; k < b.omega.size(); ++k) {
            hi.push_back(20 * std::log10(b.magnitude[k] + b.z * b.magnitude_std[k]));
            lo.push_back(20 * std::log10(std::max(b.magnitude[k] - b.z * b.magnitude_std[k], 1e-300)));
          }
          const int c = 8;
          p.series.push_back({"second order 99 % band", w, hi, false, true, c});
          p.series.push_back({"", w, lo, false, true, c});
        }
        p.hlines.push_back(db(a.second.dc_gain) - 10 * std::log10(2.0));
        if (std::isfinite(a.second.bandwidth_3db)) p.vlines.push_back(a.second.bandwidth_3db);
      }
      panels.push_back(std::move(p));
    }
    plot::save(panels, plot_file);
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
      j["dead_time_s"] = r.dead_time ? r.dead_time->seconds : a.delay_samples * a.sample_time;
      if (r.dead_time) j["dead_time_samples"] = r.dead_time->samples;
      j["log_dead_time_samples"] = a.delay_samples;
    }
    Json body = m == ActuatorModel::kFir           ? fir_json(a.fir, a.sample_time)
                : m == ActuatorModel::kFirstOrder ? first_json(a.first)
                                                  : second_json(a.second);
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
    sec["model"] = m == ActuatorModel::kFir ? "fir" : m == ActuatorModel::kFirstOrder ? "first_order" : "second_order";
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
        "  teletune identify actuator --log data/actuator/f2_joint1.csv --input tau_fw --output tau\n"
        "  teletune identify actuator --log data/actuator/f2_7joints.csv --joints 1..7 \\\n"
        "      --input tau_fw_{i} --output tau_{i} --json\n"
        "  teletune identify actuator --log est.csv --input tau_fw --output tau --validate val.csv \\\n"
        "      --curve f.csv --plot f.png --tuning in.json -o out.json --model first");
    a->add_option("--log", cmd->log_file, "Input log: CSV with a header row of column names, or MATLAB .mat (see README)")->required();
    a->add_option("--input", cmd->input_col, "Input column (feed-forward torque tau_fw); may contain {i}")->required();
    a->add_option("--output", cmd->output_col, "Output column (applied torque tau); may contain {i}")->required();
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
    a->add_option("--plot", cmd->plot_file, "Bode magnitude plot of data and models (PNG or SVG, Fig. 6.4)");
    a->add_option("--model", cmd->model, "Model written by -o: first, second (default) or fir");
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
