// teletune identify friction | synth friction: joint friction of thesis appendix B and 6.3.2.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "teletune/control_io/tuning_file.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/joints.hpp"
#include "teletune/core/json.hpp"
#include "teletune/core/memory.hpp"
#include "teletune/ident/actuator.hpp"  // kMinSampleTime, kMaxSampleTime
#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/friction_joint.hpp"
#include "teletune/ident/friction_position.hpp"
#include "teletune/ident/friction_select.hpp"
#include "teletune/ident/lugre.hpp"
#include "teletune/ident/presliding.hpp"
#include "teletune/ident/synth_friction.hpp"
#include "teletune/plot/plot.hpp"

namespace teletune::cli {
namespace {

// An unknown --plot extension is refused before any output is written, so that a failed run
// leaves no --curve or -o file behind (plot::save would only refuse it after them).

using namespace ident;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double parse_number(const std::string& s, const std::string& opt) {
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos == s.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(fmt::format("{} '{}': expected a finite number", opt, s));
}

// "0.01" or "0.01,0.02,..." (one per joint).
std::vector<double> parse_per_joint(const std::string& s, std::size_t n, const std::string& opt) {
  std::vector<double> v;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == ',') {
      v.push_back(parse_number(s.substr(start, i - start), opt));
      start = i + 1;
    }
  if (v.size() == 1) v.assign(n, v.front());
  if (v.size() != n)
    throw UsageError(fmt::format("{} '{}': expected one value or {} comma-separated values (one per joint)", opt, s, n));
  return v;
}

Json side_json(const control::FrictionSide& s, const FrictionFitResult* r, int base) {
  auto val = [&](double model_value, int k) -> Json {
    if (r && r->params[static_cast<std::size_t>(base + k)].status == Identifiability::kNoData) return nullptr;
    return json_number(model_value);
  };
  return Json{{"kappa", val(s.kappa, 0)}, {"tau_c", val(s.tau_c, 1)}, {"tau_s", val(s.tau_s, 2)},
              {"alpha", val(s.alpha, 3)}, {"eta", val(s.eta, 4)}};
}
Json model_json(const control::FrictionModel& m) {
  return Json{{"positive", side_json(m.positive, nullptr, 0)},
              {"negative", side_json(m.negative, nullptr, 5)},
              {"q_o", m.q_o},
              {"qd_threshold", m.qd_threshold}};
}
Json simple_json(const control::FrictionModel& s) {
  return Json{{"positive", {{"kappa", json_number(s.positive.kappa)}, {"tau_c", json_number(s.positive.tau_c)}}},
              {"negative", {{"kappa", json_number(s.negative.kappa)}, {"tau_c", json_number(s.negative.tau_c)}}},
              {"qd_threshold", s.qd_threshold}};
}

std::string fmt_val(const ParameterReport& p) {
  if (std::isnan(p.value)) return "n/a";
  if (std::isfinite(p.std)) return fmt::format("{:.5g} +- {:.2g}", p.value, p.std);
  return fmt::format("{:.5g}", p.value);
}

plot::Series make_series(std::string label, bool points, bool dashed = false) {
  plot::Series s;
  s.label = std::move(label);
  s.points = points;
  s.dashed = dashed;
  return s;
}
plot::Panel make_panel(std::string title, std::string xlabel, std::string ylabel) {
  plot::Panel p;
  p.title = std::move(title);
  p.xlabel = std::move(xlabel);
  p.ylabel = std::move(ylabel);
  return p;
}

// Every k-th index so that at most `max_points` remain.
std::vector<std::size_t> decimate(std::size_t n, std::size_t max_points) {
  std::vector<std::size_t> idx;
  const std::size_t step = std::max<std::size_t>(1, (n + max_points - 1) / max_points);
  for (std::size_t i = 0; i < n; i += step) idx.push_back(i);
  return idx;
}

// ------------------------------------------------------------------------- identify friction
// |dq/dt over the logged qd - 1| above this: a warning (a unit or stamp error).
constexpr double kVelocityScaleTolerance = 0.1;

struct IdentifyFrictionCmd {
  std::string log_file, q_col = "q", qd_col = "qd", qdd_col = "qdd", tau_col = "tau", time_col;
  NonFinitePolicy nan = NonFinitePolicy::kError;
  std::string gravity_col, model_torque_col, inertia_spec, joints_spec, elastic_file, validate_file;
  std::string differentiate = "levant", loss = "huber";
  std::optional<double> sample_time;
  std::string time_unit = "s";  // --time-unit: of the time column
  unsigned threads = 0;
  DifferentiationOptions diff;
  FrictionFitOptions opt;
  bool no_refine = false, json = false, fit_lugre = false, fit_gms = false, fit_dynamic = false, fit_memory = false;
  bool no_joint = false;
  double holdout = 0.25;  // without --validate: a tail of about this fraction validates
  LugreParams lugre_start;
  MaxwellSlipFitOptions gms_opt;
  std::string curve_file, plot_file, tuning_in, out_file;
  std::string feed_forward = "auto";  // --feed-forward: the runtime model the model/tuning file carries
  std::string position_model = "off";  // --position-model: a rigid-body-model error term (opt-in)
  PositionModelSpec position;
  CLI::App* app = nullptr;

  struct Log {
    std::string file;
    std::vector<FrictionData> data;           // per joint
    std::vector<bool> differentiated;
    double dt = 0;
    // Sampling of the time column (when read): median step T and max |dt - T|.
    std::string time_column;
    std::size_t steps = 0;
    double max_jitter = 0, min_step = 0, max_step = 0;
    bool resampled_for_derivatives = false;
    // Per joint, where qd is logged beside time stamps: dq/dt over the logged qd (least squares,
    // about 1 when the columns agree; NaN where not computed).
    std::vector<double> velocity_scale;
  };
  struct JointRun {
    int joint = 0;
    FrictionFitResult fit;
    std::optional<FrictionValidation> validation;
    std::optional<LugreFitResult> lugre;
    std::optional<MaxwellSlipFitResult> gms;
    std::optional<FrictionModelSelection> selection;
    std::optional<FrictionConsistency> consistency;
    std::optional<JointFrictionFit> lugre_joint, gms_joint, memory_joint;
    std::vector<PositionFrictionFit> position;       // --position-model: the models with the term
    std::optional<FrictionHoldout> split;             // automatic held-out split (no --validate)
    std::optional<FrictionModelSelection> estimation;  // the models scored on the estimation samples
    std::size_t estimation_samples = 0;
    double qdd_q_corr = 0;
    std::string inertia_note;
  };

  // "a +10 % error in J moves eta+ by +19 %, ..." (the three largest relative shifts).
  static std::string inertia_note(const FrictionFitResult& f, double J) {
    std::vector<std::pair<double, int>> rel;
    for (int k = 0; k < 2 * 5; ++k) {
      const auto& p = f.params[static_cast<std::size_t>(k)];
      const double d = f.dparam_dinertia[static_cast<std::size_t>(k)];
      if (std::isfinite(d) && std::isfinite(p.value) && p.value != 0) rel.emplace_back(0.1 * J * d / std::abs(p.value), k);
    }
    if (rel.empty() || !(J > 0)) return {};
    std::sort(rel.begin(), rel.end(), [](auto a, auto b) { return std::abs(a.first) > std::abs(b.first); });
    std::string s = "a +10 % error in J moves";
    for (std::size_t i = 0; i < std::min<std::size_t>(3, rel.size()); ++i)
      s += fmt::format("{} {} by {:+.1f} %", i ? "," : "", param_name(rel[i].second), 100 * rel[i].first);
    return s;
  }

  std::vector<int> joints;

  std::string col(const std::string& pattern, int j) const { return j ? expand_joint(pattern, j) : pattern; }

  Log read_log(const std::string& file, const std::vector<double>& inertia) const {
    CsvReadOptions ro;
    ro.threads = threads;
    ro.nonfinite = nan;
    CsvReader reader(file, ro);
    // One default time column for every command: 'time', else 't' (a {i} pattern is used as given).
    const std::string tcol = !time_col.empty() ? time_col : reader.has_column("time") ? "time" : "t";
    if (!sample_time) reader.set_interpolate_by(col(tcol, joints.front()));
    Log L;
    L.file = file;
    const bool explicit_qd = app->count("--qd") > 0, explicit_qdd = app->count("--qdd") > 0;
    // A velocity/acceleration column that is absent (and not named explicitly) is estimated.
    auto have_qd_of = [&](int j) { return reader.has_column(col(qd_col, j)) || explicit_qd; };
    auto have_qdd_of = [&](int j) { return reader.has_column(col(qdd_col, j)) || explicit_qdd; };
    // One pass over the file for every joint's columns (a 7-joint log is read once, not 7 times).
    std::vector<std::string> names;
    for (int j : joints) {
      const bool have_qd = have_qd_of(j), have_qdd = have_qdd_of(j);
      names.insert(names.end(), {col(q_col, j), col(tau_col, j)});
      if (have_qd) names.push_back(col(qd_col, j));
      if (have_qdd) names.push_back(col(qdd_col, j));
      if (!gravity_col.empty()) names.push_back(col(gravity_col, j));
      if (!model_torque_col.empty()) names.push_back(col(model_torque_col, j));
      if ((!have_qd || !have_qdd || dynamic() || reader.has_column(col(tcol, j))) && !sample_time)
        names.push_back(col(tcol, j));
    }
    std::sort(names.begin(), names.end());
    names.erase(std::unique(names.begin(), names.end()), names.end());
    CsvTable t = reader.read(names);
    if (t.rows() < 10) throw InputError({file}, fmt::format("{} data rows: at least 10 needed", t.rows()));
    // A column that only one joint reads as q, qd or qdd is moved out of the table, not copied.
    std::map<std::string, int> uses;
    for (int j : joints)
      for (const std::string* c : {&q_col, &qd_col, &qdd_col, &tau_col, &gravity_col, &model_torque_col, &tcol})
        ++uses[col(*c, j)];
    auto take = [&](const std::string& name) -> std::vector<double> {
      (void)t.column(name);  // throws if it was not read
      const auto k = static_cast<std::size_t>(std::find(t.names.begin(), t.names.end(), name) - t.names.begin());
      if (uses[name] > 1) return t.columns[k];
      return std::move(t.columns[k]);
    };
    for (std::size_t ji = 0; ji < joints.size(); ++ji) {
      const int j = joints[ji];
      const std::string cq = col(q_col, j), cqd = col(qd_col, j), cqdd = col(qdd_col, j), ctau = col(tau_col, j);
      const bool have_qd = have_qd_of(j), have_qdd = have_qdd_of(j);
      const bool need_dt = !have_qd || !have_qdd;
      const double unit = time_unit_seconds();
      FrictionData d;
      d.q = take(cq);
      std::vector<double> qdd;
      double dt = sample_time.value_or(0.0);
      bool have_t = !sample_time && std::find(t.names.begin(), t.names.end(), col(tcol, j)) != t.names.end();
      if (have_t) {
        // One pass: the steps for the sampling report (median, jitter), stopped where time does not
        // increase; the column itself is then moved into d.t where only this joint reads it.
        const auto& tc = t.column(col(tcol, j));
        std::vector<double> steps;
        reserve_huge(steps, tc.size());
        for (std::size_t i = 1; i < tc.size(); ++i) {
          if (!(tc[i] > tc[i - 1])) {
            if (need_dt || dynamic())
              throw InputError(InputLocation(file, t.line_of_row[i], 0, col(tcol, j)),
                               "time does not increase (needed to differentiate position and by the dynamic friction models)");
            // Only for the sampling report: qd and qdd are logged, so the fit does not need it.
            std::cerr << fmt::format("teletune identify friction: note: {}: time column '{}' does not increase at line {}; "
                                     "sampling not reported (qd and qdd are logged, the fit does not use it)\n",
                                     file, col(tcol, j), t.line_of_row[i]);
            have_t = false;
            break;
          }
          steps.push_back((tc[i] - tc[i - 1]) * unit);
        }
        if (have_t) {
          const auto [mn, mx] = std::minmax_element(steps.begin(), steps.end());
          L.min_step = *mn;
          L.max_step = *mx;
          L.steps = steps.size();
          std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
          dt = steps[steps.size() / 2];
          L.max_jitter = std::max(L.max_step - dt, dt - L.min_step);
          L.time_column = col(tcol, j);
          if (!(dt >= kMinSampleTime && dt <= kMaxSampleTime)) {
            const std::string what = fmt::format(
                "implausible sample time: the median time step is {:.6g} s (outside {:g}..{:g} s); is the time "
                "column in another unit (--time-unit ms|us|ns)?",
                dt, kMinSampleTime, kMaxSampleTime);
            if (need_dt || dynamic()) throw InputError(InputLocation(file, t.line_of_row[1], 0, col(tcol, j)), what);
            // qd and qdd are logged and the static fit reads no time: only the report is wrong.
            std::cerr << fmt::format("teletune identify friction: warning: {}: {}\n", file, what);
          }
          d.t = take(col(tcol, j));
          if (unit != 1)
            for (double& v : d.t) v *= unit;
        }
      } else if (need_dt || dynamic()) {
        if (!sample_time)
          throw InputError({file}, fmt::format("no time column '{}' (give --time COL or --sample-time T)", col(tcol, j)));
      }
      if (!(dt > 0)) dt = 0;
      if (need_dt) {
        DifferentiationOptions o = diff;
        o.method = diff_method_from_string(differentiate);
        o.dt = dt;
        // Jittered stamps: differentiate on the uniform grid of the median step, back on the stamps.
        const bool jittered = have_t && L.max_jitter > 0.01 * dt;
        L.resampled_for_derivatives = L.resampled_for_derivatives || jittered;
        Derivatives der = jittered ? differentiate_position_stamped(d.q, d.t, o) : differentiate_position(d.q, o);
        d.qd = have_qd ? take(cqd) : std::move(der.qd);
        qdd = have_qdd ? take(cqdd) : std::move(der.qdd);
        std::cerr << fmt::format("teletune identify friction: {}{}: {} estimated from {} by the {} "
                                 "differentiator (dt = {:.6g} s{})\n",
                                 file, j ? fmt::format(" joint {}", j) : std::string(),
                                 !have_qd && !have_qdd ? "qd and qdd" : (!have_qd ? "qd" : "qdd"), cq,
                                 differentiate, dt,
                                 o.method == DiffMethod::kLevant ? fmt::format(", L = {:.4g}", der.lipschitz_used) : "");
      } else {
        d.qd = take(cqd);
        qdd = take(cqdd);
      }
      // Plausibility of the time stamps against the logged velocity: dq ~ k qd dt by least squares
      // (qd averaged over each step). k far from 1 is a unit error in the time or velocity column,
      // or stamps that are not the sampling instants.
      double k = std::numeric_limits<double>::quiet_NaN();
      if (have_t && have_qd) {
        double num = 0, den = 0;
        for (std::size_t i = 1; i < d.q.size(); ++i) {
          const double vdt = 0.5 * (d.qd[i] + d.qd[i - 1]) * (d.t[i] - d.t[i - 1]);
          num += (d.q[i] - d.q[i - 1]) * vdt, den += vdt * vdt;
        }
        if (den > 0) k = num / den;
        if (std::isfinite(k) && std::abs(k - 1) > kVelocityScaleTolerance) {
          const std::string what = fmt::format(
              "the logged velocity '{}' disagrees with the time stamps '{}': dq/dt = {:.3g} x qd (least squares over "
              "the log); a unit error in one of them (--time-unit), or stamps that are not the sampling instants",
              cqd, col(tcol, j), k);
          if (dynamic() && !(k >= 0.2 && k <= 5))
            throw InputError(InputLocation(file, t.line_of_row[1], 0, col(tcol, j)),
                             what + " (the dynamic models step on these stamps)");
          std::cerr << fmt::format("teletune identify friction: warning: {}: {}\n", file, what);
        }
      }
      L.velocity_scale.push_back(k);
      static const std::vector<double> none;
      d.tau_f = friction_from_log(t.column(ctau), qdd, inertia[ji],
                                  gravity_col.empty() ? none : t.column(col(gravity_col, j)),
                                  model_torque_col.empty() ? none : t.column(col(model_torque_col, j)));
      d.qdd = std::move(qdd);  // one copy of the column: FrictionData::qdd
      L.data.push_back(std::move(d));
      L.differentiated.push_back(need_dt);
      L.dt = dt;
    }
    return L;
  }

  int run() {
    check_plot_extension(plot_file);
    if (!tuning_in.empty() && out_file.empty())
      throw UsageError("--tuning IN.json needs -o OUT.json (the input file is never overwritten)");
    try {
      opt.loss = robust_loss_from_string(loss);
      diff.method = diff_method_from_string(differentiate);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--loss/--differentiate: ") + e.what());
    }
    try {
      position = parse_position_model(position_model);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--position-model: ") + e.what());
    }
    if (sample_time && !(*sample_time > 0 && std::isfinite(*sample_time)))
      throw UsageError(fmt::format("--sample-time {} must be positive", *sample_time));
    if (sample_time && !(*sample_time >= kMinSampleTime && *sample_time <= kMaxSampleTime))
      throw UsageError(fmt::format("--sample-time {} s is implausible (outside {:g}..{:g} s): it is in seconds",
                                   *sample_time, kMinSampleTime, kMaxSampleTime));
    // 0 means "derive from the data" for both; a negative or non-finite value is an error.
    if (!(diff.lipschitz >= 0 && std::isfinite(diff.lipschitz)))
      throw UsageError(fmt::format("--lipschitz {} must be > 0 [rad/s^3] (or omitted: derived from the data)", diff.lipschitz));
    if (!(diff.bandwidth >= 0 && std::isfinite(diff.bandwidth)))
      throw UsageError(fmt::format("--diff-bandwidth {} must be > 0 [rad/s] (or omitted: 0.1 pi/dt)", diff.bandwidth));
    opt.refine = !no_refine;
    if (fit_dynamic) fit_lugre = fit_gms = fit_memory = true;
    if (feed_forward != "auto" && feed_forward != "static" && feed_forward != "simplified" && feed_forward != "memory" &&
        feed_forward != "lugre")
      throw UsageError(fmt::format("--feed-forward {}: expected auto, static, simplified, memory or lugre", feed_forward));
    if (feed_forward == "lugre" && !fit_lugre)
      throw UsageError("--feed-forward lugre needs the LuGre fit (--lugre or --dynamic)");
    if (feed_forward == "memory" && !(fit_memory && opt.refine))
      throw UsageError("--feed-forward memory needs the frictional-memory fit (--memory or --dynamic, without --no-refine)");
    if (const std::string why = gms_opt.validate(); !why.empty()) throw UsageError("--gms-elements: " + why);
    if (fit_lugre && !(lugre_start.sigma0 > 0 && lugre_start.sigma1 > 0))
      throw UsageError("--lugre-sigma0 and --lugre-sigma1 (start values) must be > 0");
    if (const std::string why = opt.validate(); !why.empty()) throw UsageError("invalid option: " + why);
    joints = {0};
    if (!joints_spec.empty()) {
      joints = parse_joint_list(joints_spec);
      for (const std::string* c : {&q_col, &tau_col})
        if (c->find("{i}") == std::string::npos)
          throw UsageError(fmt::format("--joints needs '{{i}}' in the column options (e.g. --q q_{{i}}), got '{}'", *c));
    }
    if (inertia_spec.empty() && model_torque_col.empty())
      throw UsageError("give --inertia J [kg m^2] (tau_f = tau - J qdd, B.1) or --model-torque COL");
    const std::vector<double> inertia =
        inertia_spec.empty() ? std::vector<double>(joints.size(), 0.0)
                             : parse_per_joint(inertia_spec, joints.size(), "--inertia");
    for (double J : inertia)
      if (J < 0) throw UsageError(fmt::format("--inertia {}: must be >= 0", J));

    const Log log = read_log(log_file, inertia);
    std::optional<Log> elog, vlog;
    if (!elastic_file.empty()) elog = read_log(elastic_file, inertia);
    if (!validate_file.empty()) vlog = read_log(validate_file, inertia);

    std::vector<JointRun> runs;
    for (std::size_t ji = 0; ji < joints.size(); ++ji) {
      JointRun r;
      r.joint = joints[ji];
      const std::string who = r.joint ? fmt::format("joint {}: ", r.joint) : std::string();
      // Held-out validation: --validate FILE, else a tail of this log split at the start of a
      // motion run so that both parts move in every direction (friction_holdout_split).
      std::optional<FrictionData> est_part, val_part;
      if (!vlog && holdout > 0) {
        r.split = friction_holdout_split(log.data[ji], holdout, opt.min_speed, opt.min_samples);
        if (r.split->first > 0) {
          est_part = friction_slice(log.data[ji], 0, r.split->first);
          val_part = friction_slice(log.data[ji], r.split->first, log.data[ji].size());
        }
      }
      const FrictionData& est = est_part ? *est_part : log.data[ji];
      const FrictionData* val = val_part ? &*val_part : (vlog ? &vlog->data[ji] : nullptr);
      const double val_dt = vlog ? vlog->dt : log.dt;
      r.estimation_samples = est.size();
      r.fit = fit_friction(est, elog ? &elog->data[ji] : nullptr, opt);
      if (r.split && r.split->first == 0)
        r.fit.warnings.push_back(fmt::format("{}; every sample estimates, nothing validates (use --validate FILE)",
                                             r.split->how));
      r.qdd_q_corr = qdd_q_correlation(log.data[ji].q, log.data[ji].qdd);
      r.inertia_note = inertia_note(r.fit, inertia[ji]);
      if (r.fit.inertia_r2 > 0.9)
        r.fit.warnings.push_back(fmt::format(
            "qdd is almost a combination of the model's regressors (R^2 = {:.3f}; corr(qdd, q) = {:.3f}, e.g. a "
            "pure-sine excitation): the inertia J and the friction parameters (eta first) cannot be told apart "
            "on this log, and an error in J is absorbed without a misfit ({}); add a constant-speed sweep "
            "(--elastic-log) or excite with several frequencies",
            r.fit.inertia_r2, r.qdd_q_corr, r.inertia_note));
      if (val) r.validation = validate_friction(r.fit.model, r.fit.simple, *val);
      JointFrictionFitOptions jo;
      jo.min_speed = opt.min_speed;
      if (fit_lugre) {
        LugreFitOptions lo;
        lo.start = lugre_start;
        r.lugre = fit_lugre_sigmas(r.fit.model, est, log.dt, lo);
        if (r.lugre->at_bound) r.fit.warnings.push_back("LuGre: " + r.lugre->message);
        if (!no_joint && opt.refine) {
          r.lugre_joint = refit_lugre_joint(r.fit, *r.lugre, est, log.dt, jo);
          if (r.lugre_joint->at_bound) r.fit.warnings.push_back("LuGre, joint refit: " + r.lugre_joint->message);
        }
      }
      if (fit_gms) {
        MaxwellSlipFitOptions go = gms_opt;
        go.min_speed = opt.min_speed;
        r.gms = fit_maxwell_slip(r.fit.model, est, go);
        if (r.gms->at_bound) r.fit.warnings.push_back("Maxwell-slip: " + r.gms->message);
        if (!no_joint && opt.refine) {
          r.gms_joint = refit_maxwell_slip_joint(r.fit, *r.gms, go.ratio, est, jo);
          if (r.gms_joint->at_bound) r.fit.warnings.push_back("Maxwell-slip, joint refit: " + r.gms_joint->message);
        }
      }
      if (fit_memory && opt.refine) {
        r.memory_joint = refit_memory_joint(r.fit, est, log.dt, opt, jo);
        if (r.memory_joint->at_bound) r.fit.warnings.push_back("frictional memory: " + r.memory_joint->message);
      }
      DynamicFrictionFits dyn;
      dyn.dt = log.dt;
      if (r.lugre) dyn.lugre = &r.lugre->params;
      if (r.gms) dyn.maxwell_slip = &r.gms->model;
      if (r.lugre_joint) dyn.lugre_joint = &*r.lugre_joint;
      if (r.gms_joint) dyn.maxwell_slip_joint = &*r.gms_joint;
      if (r.memory_joint) dyn.memory_joint = &*r.memory_joint;
      if (position.enabled()) {
        PositionFitOptions po;
        po.spec = position, po.friction = opt, po.dt = log.dt, po.joint_options = jo;
        po.lugre_options.start = lugre_start, po.maxwell_slip_options = gms_opt;
        po.static_fit = &r.fit;  // the models without the term are the starts (not refitted)
        po.lugre_joint = r.lugre_joint ? &*r.lugre_joint : nullptr;
        po.maxwell_slip_joint = r.gms_joint ? &*r.gms_joint : nullptr;
        po.memory_joint = r.memory_joint ? &*r.memory_joint : nullptr;
        po.lugre_staged = r.lugre ? &*r.lugre : nullptr;
        r.position = fit_friction_with_position(est, po);
        r.fit.warnings.push_back(std::string("--position-model ") + position.name() + ": " + kPositionTermNote);
        for (const auto& f : r.position)
          if (f.term.cancellation() > kCancellingRatio)
            r.fit.warnings.push_back(fmt::format(
                "{}: coefficients up to {:.3g} N m cancel to a term within [{:.3g}, {:.3g}] N m over q in [{:.4g}, {:.4g}] rad "
                "(collinear basis over this short range): judge p(q), not the coefficients; poly:N is the "
                "well-conditioned basis",
                f.name(), f.term.largest_coefficient(),
                f.term.p_min, f.term.p_max, f.term.q_min, f.term.q_max));
      }
      if (val) {
        // In-sample scores too (fit % and RMS on the estimation samples), beside the held-out ones.
        r.estimation = select_friction_model(r.fit, est, dyn);
        add_position_scores(*r.estimation, r.position, est, log.dt, r.fit.model.qd_threshold);
        dyn.dt = val_dt;
        // A held-out tail of the log: the dynamic models' states run through the head first.
        if (val_part && est_part) dyn.history = &*est_part;
        r.selection = select_friction_model(r.fit, *val, dyn);
        dyn.history = nullptr;
        add_position_scores(*r.selection, r.position, *val, val_dt, r.fit.model.qd_threshold);
        if (val_part || validate_file != log_file) {
          // Cross-log consistency: the same fit on the validation log (or the held-out part),
          // parameter by parameter.
          try {
            r.consistency = friction_consistency(r.fit, fit_friction(*val, nullptr, opt));
            if (r.consistency->position_term_suspect) r.fit.warnings.push_back("position term: " + r.consistency->reason);
          } catch (const ComputationError& e) {
            r.fit.warnings.push_back(std::string("cross-log consistency not computed: ") + e.what());
          }
        }
      }
      for (int k = 0; k < kNumFrictionParams; ++k) {
        const auto& p = r.fit.params[static_cast<std::size_t>(k)];
        if (p.status != Identifiability::kIdentified && p.status != Identifiability::kFixed)
          std::cerr << fmt::format("teletune identify friction: {}{} not identifiable from this log: {}\n", who,
                                   param_name(k), p.reason);
      }
      for (const auto& w : r.fit.warnings) std::cerr << "teletune identify friction: warning: " << who << w << "\n";
      runs.push_back(std::move(r));
    }

    if (json)
      print_json(runs, log);
    else
      print_table(runs);
    std::vector<std::string> inputs;
    for (const auto& f : {log_file, elastic_file, validate_file, tuning_in})
      if (!f.empty()) inputs.push_back(f);
    if (!curve_file.empty()) write_curve(runs, log, inputs);
    if (!plot_file.empty()) write_plot(runs, log, inputs);
    if (!out_file.empty()) write_model(runs, inputs);
    return 0;
  }

  Json joint_json(const JointRun& r) const {
    const auto& f = r.fit;
    Json j;
    j["joint"] = r.joint ? Json(r.joint) : Json(nullptr);
    j["positive"] = side_json(f.model.positive, &f, 0);
    j["negative"] = side_json(f.model.negative, &f, 5);
    j["q_o"] = f.model.q_o;
    j["qd_threshold"] = f.model.qd_threshold;
    Json sd, st;
    for (int s = 0; s < 2; ++s) {
      Json side, sst;
      for (int k = 0; k < 5; ++k) {
        static const char* const names[5] = {"kappa", "tau_c", "tau_s", "alpha", "eta"};
        const auto& p = f.params[static_cast<std::size_t>(5 * s + k)];
        side[names[k]] = json_number(p.std);
        sst[names[k]] = p.reason.empty() ? Json{{"status", to_string(p.status)}}
                                         : Json{{"status", to_string(p.status)}, {"reason", p.reason}};
      }
      sd[s == 0 ? "positive" : "negative"] = side;
      st[s == 0 ? "positive" : "negative"] = sst;
    }
    const auto& pq = f.params[kQo];
    sd["q_o"] = json_number(pq.std);
    st["q_o"] = Json{{"status", to_string(pq.status)}, {"reason", pq.reason}};
    j["std"] = sd;
    j["identifiability"] = st;
    j["validation_rms"] = r.validation ? json_number(r.validation->rms) : Json(nullptr);
    j["simplified"] = simple_json(f.simple);
    j["initial_guess"] = model_json(f.initial);
    j["fit"] = {{"status", to_string(f.status)},
                {"message", f.message},
                {"iterations", f.iterations},
                {"fallback_iterations", f.fallback_iterations},
                {"initial_cost", json_number(f.initial_cost)},
                {"final_cost", json_number(f.final_cost)},
                {"rms_residual", json_number(f.rms_residual)},
                {"residual_sigma", json_number(f.residual_sigma)},
                {"loss", to_string(opt.loss)},
                {"loss_scale", json_number(f.loss_scale)},
                {"samples_positive", f.samples_pos},
                {"samples_negative", f.samples_neg},
                {"samples_stuck", f.samples_stuck},
                {"qdd_q_correlation", json_number(r.qdd_q_corr)}};
    {
      Json dj;
      for (int k = 0; k < 2 * 5; ++k) dj[param_name(k)] = json_number(f.dparam_dinertia[static_cast<std::size_t>(k)]);
      j["inertia"] = {{"r2_qdd_on_regressors", json_number(f.inertia_r2)}, {"dparam_dinertia", dj},
                      {"note", r.inertia_note}};
    }
    if (r.validation) {
      const auto& v = *r.validation;
      Json bins = Json::array();
      for (const auto& b : v.bins)
        bins.push_back({{"qd_lo", json_number(b.lo)}, {"qd_hi", json_number(b.hi)}, {"count", b.count},
                        {"rms", json_number(b.rms)}, {"mean", json_number(b.mean)}, {"max_abs", json_number(b.max_abs)}});
      j["validation"] = {{"source", r.split && r.split->first > 0 ? "holdout" : "file"},
                         {"samples", v.samples},          {"rms", json_number(v.rms)},
                         {"max_abs", json_number(v.max_abs)}, {"rms_moving", json_number(v.rms_moving)},
                         {"rms_simplified", json_number(v.rms_simple)},
                         {"max_abs_simplified", json_number(v.max_abs_simple)}, {"speed_bins", bins}};
      if (r.split && r.split->first > 0) {
        const auto& h = *r.split;
        j["validation"]["split"] = {{"first_sample", h.first},
                                    {"fraction", json_number(h.fraction)},
                                    {"holdout_target", json_number(holdout)},
                                    {"estimation_moving", {{"positive", h.estimation_pos}, {"negative", h.estimation_neg}}},
                                    {"validation_moving", {{"positive", h.validation_pos}, {"negative", h.validation_neg}}},
                                    {"how", h.how}};
      }
      auto models_json = [&](const FrictionModelSelection& sel, bool bins) {
        Json models = Json::array();
        for (const auto& m : sel.models) {
          Json mj = {{"name", m.name}, {"parameters", m.parameters}, {"rms", json_number(m.rms)},
                     {"fit_percent", json_number(m.fit_percent)}, {"rms_moving", json_number(m.rms_moving)},
                     {"max_abs", json_number(m.max_abs)}, {"aic", json_number(m.aic)}, {"bic", json_number(m.bic)}};
          if (bins) {
            Json mb = Json::array();
            for (const auto& b : m.bins)
              mb.push_back({{"qd_lo", json_number(b.lo)}, {"qd_hi", json_number(b.hi)}, {"count", b.count},
                            {"rms", json_number(b.rms)}, {"mean", json_number(b.mean)}});
            mj["speed_bins"] = mb;
          }
          models.push_back(mj);
        }
        return models;
      };
      if (r.selection) {
        j["validation"]["models"] = models_json(*r.selection, true);
        j["validation"]["best"] = r.selection->best;
        j["validation"]["best_aic"] = r.selection->best_aic;
        j["validation"]["best_bic"] = r.selection->best_bic;
        j["validation"]["held_out"] = (r.split && r.split->first > 0) || validate_file != log_file;
        for (const auto& m : r.selection->models)
          if (m.name == "static_b4") j["validation"]["fit_percent"] = json_number(m.fit_percent);
      }
      if (r.estimation) {
        Json e = {{"samples", r.estimation_samples}, {"models", models_json(*r.estimation, false)},
                  {"best", r.estimation->best}};
        for (const auto& m : r.estimation->models)
          if (m.name == "static_b4") e["rms"] = json_number(m.rms), e["fit_percent"] = json_number(m.fit_percent);
        j["estimation"] = e;
      }
    } else if (r.split) {
      j["validation"] = {{"source", nullptr}, {"reason", r.split->how}};
    }
    auto joint_fit_json = [&](const JointFrictionFit& jf) {
      Json jj = {{"positive", side_json(jf.model.positive, &f, 0)},
                 {"negative", side_json(jf.model.negative, &f, 5)},
                 {"rms", json_number(jf.rms)}, {"rms_staged", json_number(jf.rms_staged)},
                 {"improved", jf.improved}, {"converged", jf.converged}, {"at_bound", jf.at_bound},
                 {"free_static", jf.free_static}, {"parameters", jf.parameters}, {"message", jf.message}};
      return jj;
    };
    if (r.lugre) {
      const auto& l = *r.lugre;
      j["lugre"] = {{"sigma0", json_number(l.params.sigma0)}, {"sigma1", json_number(l.params.sigma1)},
                    {"std_sigma0", json_number(l.std_sigma0)}, {"std_sigma1", json_number(l.std_sigma1)},
                    {"rms_static", json_number(l.rms_static)}, {"rms_lugre", json_number(l.rms)},
                    {"converged", l.converged}, {"euler_dt_max", json_number(l.stability.dt_max_euler)},
                    {"euler_stable_at_log_dt", l.stability.euler_stable}, {"message", l.message},
                    {"drive", to_string(l.drive)}, {"at_bound", l.at_bound},
                    {"sigma0_initial", json_number(l.sigma0_initial)},
                    {"sigma0_transitions", json_number(l.sigma0_transitions)},
                    {"sigma0_bounds", {json_number(l.sigma0_min), json_number(l.sigma0_max)}}};
      if (r.lugre_joint) {
        Json jj = joint_fit_json(*r.lugre_joint);
        jj["sigma0"] = json_number(r.lugre_joint->lugre.sigma0);
        jj["sigma1"] = json_number(r.lugre_joint->lugre.sigma1);
        j["lugre"]["joint"] = jj;
      }
    }
    if (r.consistency) {
      Json ps = Json::object();
      for (const auto& p : r.consistency->params)
        ps[p.name] = {{"fit_log", json_number(p.a)}, {"validation_log", json_number(p.b)},
                      {"difference", json_number(p.difference)}, {"z", json_number(p.z)}};
      j["consistency"] = {{"parameters", ps}, {"position_term_suspect", r.consistency->position_term_suspect},
                          {"reason", r.consistency->reason}};
    }
    if (r.gms) {
      const auto& g = *r.gms;
      j["maxwell_slip"] = {{"delta", g.model.delta}, {"weight", g.model.weight}, {"rms", json_number(g.rms)},
                           {"rms_static", json_number(g.rms_static)}, {"stiffness", json_number(g.stiffness)},
                           {"weight_sum", json_number(g.weight_sum)}, {"at_bound", g.at_bound},
                           {"message", g.message}};
      if (r.gms_joint) {
        Json jj = joint_fit_json(*r.gms_joint);
        jj["delta"] = r.gms_joint->maxwell_slip.delta;
        jj["weight"] = r.gms_joint->maxwell_slip.weight;
        j["maxwell_slip"]["joint"] = jj;
      }
    }
    if (r.memory_joint) {
      j["frictional_memory"] = joint_fit_json(*r.memory_joint);
      j["frictional_memory"]["time_constant"] = json_number(r.memory_joint->memory_time);
    }
    j["feed_forward"] = runtime_choice_json(runtime_choice(r), r);
    if (!r.position.empty()) j["position_model"] = position_json(r);
    j["warnings"] = f.warnings;
    return j;
  }

  // --position-model: per model with the term, its coefficients and, on the validation data, the
  // RMS with and without it (helps_validation: lower with; held out when validation.held_out).
  Json position_json(const JointRun& r) const {
    Json fits = Json::array();
    auto rms_of = [&](const std::string& name) {
      if (r.selection)
        for (const auto& m : r.selection->models)
          if (m.name == name) return json_number(m.rms);
      return Json(nullptr);
    };
    for (const auto& p : r.position) {
      Json c = Json::object(), sd = Json::object();
      for (std::size_t k = 0; k < p.term.coef.size(); ++k)
        c[p.term.names[k]] = json_number(p.term.coef[k]), sd[p.term.names[k]] = json_number(p.term.std[k]);
      Json fj = {{"name", p.name()}, {"base", p.base}, {"coefficients", c}, {"std", sd},
                 {"iterations", p.iterations}, {"parameters", p.parameters}, {"rms_fit", json_number(p.rms)},
                 {"rms_fit_samples", p.base == "static_b4" ? "moving" : "all"},
                 {"validation_rms", rms_of(p.name())}, {"validation_rms_without", rms_of(p.base)},
                 // What the term amounts to where it was fitted (the coefficients of a collinear
                 // basis can be far larger: coefficients_cancel).
                 {"q_fitted", {json_number(p.term.q_min), json_number(p.term.q_max)}},
                 {"term_range", {json_number(p.term.p_min), json_number(p.term.p_max)}},
                 {"coefficients_cancel", p.term.cancellation() > kCancellingRatio}};
      if (p.term.spec.kind == PositionModelKind::kLegendre)
        fj["q_range"] = {json_number(p.term.spec.q_lo), json_number(p.term.spec.q_hi)};
      // The friction model fitted with the term (informational: it holds only with the term, and
      // no model with a term is written to the tuning file).
      fj["model"] = model_json(p.joint ? p.joint->model : p.fit.model);
      if (p.joint && p.base == "frictional_memory") fj["model"]["time_constant"] = json_number(p.joint->memory_time);
      if (p.joint && p.base == "lugre_joint")
        fj["model"]["sigma0"] = json_number(p.joint->lugre.sigma0), fj["model"]["sigma1"] = json_number(p.joint->lugre.sigma1);
      if (p.joint && p.base == "maxwell_slip_joint")
        fj["model"]["delta"] = p.joint->maxwell_slip.delta, fj["model"]["weight"] = p.joint->maxwell_slip.weight;
      const Json a = fj["validation_rms"], b = fj["validation_rms_without"];
      fj["helps_validation"] = a.is_number() && b.is_number() ? Json(a.get<double>() < b.get<double>()) : Json(nullptr);
      fits.push_back(fj);
    }
    return {{"model", position.name()},
            {"basis", position.basis()},
            {"units", "N m"}, {"note", kPositionTermNote}, {"fits", fits}};
  }

  bool dynamic() const { return fit_lugre || fit_gms || fit_dynamic || fit_memory; }
  /// Seconds per unit of the time column (--time-unit; CLI11 checks the value).
  double time_unit_seconds() const {
    return time_unit == "ms" ? 1e-3 : time_unit == "us" ? 1e-6 : time_unit == "ns" ? 1e-9 : 1.0;
  }

  static Json sampling_json(const Log& L) {
    if (L.time_column.empty()) return Json{{"time_column", nullptr}, {"dt", json_number(L.dt)}};
    return Json{{"time_column", L.time_column}, {"median_dt", json_number(L.dt)},
                {"max_jitter", json_number(L.max_jitter)}, {"min_dt", json_number(L.min_step)},
                {"max_dt", json_number(L.max_step)},
                {"derivatives_from_stamps", L.resampled_for_derivatives},
                {"velocity_scale", [&] {
                   Json a = Json::array();
                   for (double k : L.velocity_scale) a.push_back(json_number(k));
                   return a;
                 }()}};
  }

  void print_json(const std::vector<JointRun>& runs, const Log& log) const {
    Json j;
    j["command"] = "identify friction";
    j["log"] = log_file;
    if (!elastic_file.empty()) j["elastic_log"] = elastic_file;
    if (!validate_file.empty()) j["validation_log"] = validate_file;
    j["sampling"] = sampling_json(log);
    j["model"] =
        "(B.4) per speed sign: tau_c + (tau_s - tau_c) exp(-alpha |qd|) + kappa qd + eta (q + q_o), "
        "negative-side tau_c, tau_s negative; smoothed by (B.7) inside +-qd_threshold; simplified (6.13)";
    j["units"] = "kappa N m s/rad, tau_c/tau_s N m, alpha s/rad, eta N m/rad, q_o rad, qd_threshold rad/s";
    Json arr = Json::array();
    for (const auto& r : runs) arr.push_back(joint_json(r));
    j["joints"] = arr;
    std::cout << j.dump(2) << "\n";
  }

  void print_table(const std::vector<JointRun>& runs) const {
    fmt::print("Joint friction identification (thesis appendix B) of {}\n", log_file);
    for (const auto& r : runs) {
      const auto& f = r.fit;
      fmt::print("\n{}{} positive, {} negative, {} stuck samples; {} ({} iterations), RMS residual {:.4g} N m, "
                 "{} loss scale {:.3g} N m\n",
                 r.joint ? fmt::format("Joint {}: ", r.joint) : std::string(), f.samples_pos, f.samples_neg,
                 f.samples_stuck, to_string(f.status), f.iterations, f.rms_residual, to_string(opt.loss), f.loss_scale);
      fmt::print("  {:<8} {:>24} {:>24}  {}\n", "(B.4)", "positive speed", "negative speed", "unit");
      static const char* const names[5] = {"kappa", "tau_c", "tau_s", "alpha", "eta"};
      static const char* const units[5] = {"N m s/rad", "N m", "N m", "s/rad", "N m/rad"};
      for (int k = 0; k < 5; ++k)
        fmt::print("  {:<8} {:>24} {:>24}  {}\n", names[k], fmt_val(f.params[static_cast<std::size_t>(k)]),
                   fmt_val(f.params[static_cast<std::size_t>(5 + k)]), units[k]);
      fmt::print("  {:<8} {:>24} {:>24}  rad/s (B.7)\n", "qd_th", fmt::format("{:g}", f.model.qd_threshold),
                 fmt::format("{:g}", -f.model.qd_threshold));
      fmt::print("  q_o = {:g} rad ({})\n", f.model.q_o, to_string(f.params[kQo].status));
      if (std::isfinite(f.inertia_r2))
        fmt::print("  inertia: R^2 of qdd on the regressors {:.3f} (1 = J inseparable); {}\n", f.inertia_r2,
                   r.inertia_note);
      for (int k = 0; k < kNumFrictionParams; ++k) {
        const auto& p = f.params[static_cast<std::size_t>(k)];
        if (p.status != Identifiability::kIdentified && p.status != Identifiability::kFixed)
          fmt::print("  ! {}: {}\n", param_name(k), p.reason);
      }
      const std::string vname = r.split && r.split->first > 0
                                    ? fmt::format("the held-out {:.1f} % tail of the log (from sample {})",
                                                  100 * r.split->fraction, r.split->first)
                                    : validate_file;
      if (r.validation)
        fmt::print("  validation on {}: RMS {:.4g} N m (moving {:.4g}), max {:.4g} N m; simplified (6.13) RMS {:.4g} N m\n",
                   vname, r.validation->rms, r.validation->rms_moving, r.validation->max_abs,
                   r.validation->rms_simple);
      if (r.validation) {
        fmt::print("    {:>22} {:>8} {:>10} {:>10} {:>10}\n", "qd bin [rad/s]", "samples", "RMS", "mean", "max");
        for (const auto& b : r.validation->bins)
          fmt::print("    {:>22} {:>8} {:>10.4g} {:>10.4g} {:>10.4g}\n", fmt::format("[{:g}, {:g})", b.lo, b.hi),
                     b.count, b.rms, b.mean, b.max_abs);
      }
      if (r.gms)
        fmt::print("  Maxwell-slip ({} elements), static part fixed: delta_1 = {:.4g} rad, weights {}, stiffness "
                   "{:.4g} N m/rad; RMS {:.4g} N m (static {:.4g})\n",
                   r.gms->model.delta.size(), r.gms->model.delta.front(), [&] {
                     std::string w;
                     for (double x : r.gms->model.weight) w += fmt::format("{}{:.3g}", w.empty() ? "" : " ", x);
                     return w;
                   }(),
                   r.gms->stiffness, r.gms->rms, r.gms->rms_static);
      if (r.memory_joint) fmt::print("  {}\n", r.memory_joint->message);
      if (!out_file.empty()) {
        const RuntimeChoice c = runtime_choice(r);
        fmt::print("  feed-forward in {}: {}{} ({}){}\n", out_file, c.name,
                   c.memory() ? fmt::format(", T_L = {:.4g} s", r.memory_joint->memory_time)
                   : c.name == "lugre_joint"
                       ? fmt::format(", sigma0 = {:.4g} N m/rad, sigma1 = {:.4g} N m s/rad", r.lugre_joint->lugre.sigma0,
                                     r.lugre_joint->lugre.sigma1)
                   : c.name == "lugre" ? fmt::format(", sigma0 = {:.4g} N m/rad, sigma1 = {:.4g} N m s/rad",
                                                     r.lugre->params.sigma0, r.lugre->params.sigma1)
                                       : std::string(),
                   c.by,
                   !c.best.empty() && c.best != c.name
                       ? fmt::format("; the best model, {} ({:.4g} N m vs {:.4g}), is not run by the feed-forward",
                                     c.best, c.best_rms, c.rms)
                       : std::string());
      }
      if (r.selection) {
        fmt::print("  models on {} (best first by RMS; best AIC {}, best BIC {}):\n", vname,
                   r.selection->best_aic, r.selection->best_bic);
        for (const auto& m : r.selection->models)
          fmt::print("    {:<18} RMS {:.4g} N m (moving {:.4g}), fit {:.1f} %, AIC {:.6g}, BIC {:.6g}, k = {}\n", m.name,
                     m.rms, m.rms_moving, m.fit_percent, m.aic, m.bic, m.parameters);
      }
      if (r.lugre)
        fmt::print("  LuGre (B.3), static part fixed: sigma0 = {:.5g} +- {:.2g} N m/rad, sigma1 = {:.5g} +- {:.2g} "
                   "N m s/rad; RMS {:.4g} N m (static {:.4g}); explicit Euler stable for dt < {:.3g} s\n",
                   r.lugre->params.sigma0, r.lugre->std_sigma0, r.lugre->params.sigma1, r.lugre->std_sigma1,
                   r.lugre->rms, r.lugre->rms_static, r.lugre->stability.dt_max_euler);
    }
    fmt::print("\nSimplified model (6.13), qd_th = {:g} rad/s (Table 6.1 layout)\n", opt.qd_threshold_simple);
    fmt::print("  {:>8} {:>10} {:>10} {:>10} {:>10}\n", "joint", "tau_c+", "tau_c-", "kappa+", "kappa-");
    for (const auto& r : runs) {
      auto cell = [&](double v, bool has) { return has ? fmt::format("{:.4g}", v) : std::string("n/a"); };
      const bool hp = r.fit.samples_pos > 0, hn = r.fit.samples_neg > 0;
      fmt::print("  {:>8} {:>10} {:>10} {:>10} {:>10}\n", r.joint ? std::to_string(r.joint) : "-",
                 cell(r.fit.simple.positive.tau_c, hp), cell(r.fit.simple.negative.tau_c, hn),
                 cell(r.fit.simple.positive.kappa, hp), cell(r.fit.simple.negative.kappa, hn));
    }
  }

  void write_curve(const std::vector<JointRun>& runs, const Log& log, const std::vector<std::string>& inputs) const {
    AtomicOutputFile f(curve_file, inputs);
    std::vector<std::string> head;
    if (!joints_spec.empty()) head.push_back("joint");
    for (const char* c : {"qd", "q", "tau_f_measured", "tau_f_model", "tau_f_simplified"}) head.push_back(c);
    f.stream() << csv_row(head) << "\n";
    for (std::size_t ji = 0; ji < runs.size(); ++ji) {
      const auto& d = log.data[ji];
      for (std::size_t i = 0; i < d.size(); ++i) {
        std::vector<std::string> row;
        if (!joints_spec.empty()) row.push_back(std::to_string(runs[ji].joint));
        row.push_back(csv_number(d.qd[i]));
        row.push_back(csv_number(d.q[i]));
        row.push_back(csv_number(d.tau_f[i]));
        row.push_back(csv_number(control::friction_torque(runs[ji].fit.model, d.q[i], d.qd[i])));
        row.push_back(csv_number(control::friction_torque_simplified(runs[ji].fit.simple, d.qd[i])));
        f.stream() << csv_row(row) << "\n";
      }
    }
    f.commit();
  }

  // Per joint (a column each): the friction-velocity map, a zoom on |qd| <= a few qd_threshold
  // (the Stribeck and smoothing region), the residual measured - model against qd, and the
  // friction-position map. The models are thin lines drawn under the data points.
  void write_plot(const std::vector<JointRun>& runs, const Log& log, const std::vector<std::string>& inputs) const {
    using plot::format_number;
    refuse_overwrite_of_inputs(plot_file, inputs, "--plot");
    constexpr int kRows = 4;
    const std::size_t ncol = runs.size();
    std::vector<plot::Panel> panels(kRows * ncol);
    for (std::size_t ji = 0; ji < ncol; ++ji) {
      const auto& d = log.data[ji];
      const auto& fit = runs[ji].fit;
      const auto& m = fit.model;
      const std::string who = runs[ji].joint ? fmt::format("joint {}: ", runs[ji].joint) : std::string();
      const auto idx = decimate(d.size(), 4000);
      plot::Series meas = make_series("measured (B.1)", true), mod = make_series("model (B.7) at the logged q", true);
      plot::Series measq = make_series("measured (B.1)", true), modq = make_series("model (B.7)", true);
      plot::Series res = make_series("measured - model (B.7)", true);
      meas.color = measq.color = res.color = 1;
      mod.color = modq.color = 3;
      meas.marker_size = measq.marker_size = res.marker_size = 0.5;
      mod.marker_size = modq.marker_size = 0.35;
      double qmean = 0, vmax = 0;
      for (std::size_t i = 0; i < d.size(); ++i) qmean += d.q[i], vmax = std::max(vmax, std::abs(d.qd[i]));
      qmean /= static_cast<double>(std::max<std::size_t>(1, d.size()));
      for (auto i : idx) {
        const double fm = control::friction_torque(m, d.q[i], d.qd[i]);
        meas.x.push_back(d.qd[i]), meas.y.push_back(d.tau_f[i]);
        mod.x.push_back(d.qd[i]), mod.y.push_back(fm);
        measq.x.push_back(d.q[i]), measq.y.push_back(d.tau_f[i]);
        modq.x.push_back(d.q[i]), modq.y.push_back(fm);
        res.x.push_back(d.qd[i]), res.y.push_back(d.tau_f[i] - fm);
      }
      // The zoom: +-max(10 qd_threshold, 5 % of the largest speed), at most the whole range.
      const double vz = std::min(vmax, std::max(10 * m.qd_threshold, 0.05 * vmax));
      plot::Series curve = make_series(fmt::format("model at q = {} rad", format_number(qmean, 3)), false);
      plot::Series simple = make_series("simplified (6.13)", false, true);
      plot::Series curvez = curve, simplez = simple;
      curve.color = curvez.color = 2;
      simple.color = simplez.color = 4;
      curve.width = simple.width = curvez.width = simplez.width = 1.2;
      for (int k = -1000; k <= 1000; ++k) {
        for (auto [v, c, sm] : {std::tuple{vmax * k / 1000.0, &curve, &simple}, std::tuple{vz * k / 1000.0, &curvez, &simplez}}) {
          c->x.push_back(v), c->y.push_back(control::friction_torque(m, qmean, v));
          sm->x.push_back(v), sm->y.push_back(control::friction_torque_simplified(fit.simple, v));
        }
      }
      const std::string params = fmt::format("tau_c = {}/{} N m, tau_s = {}/{} N m (qd > 0 / qd < 0)",
                                             format_number(m.positive.tau_c, 3), format_number(m.negative.tau_c, 3),
                                             format_number(m.positive.tau_s, 3), format_number(m.negative.tau_s, 3));
      const std::string params_zoom = fmt::format("kappa = {}/{} N m s/rad, qd_th = {} rad/s (dotted)",
                                                  format_number(m.positive.kappa, 3), format_number(m.negative.kappa, 3),
                                                  format_number(m.qd_threshold, 3));
      plot::Panel& pv = panels[0 * ncol + ji];
      pv = make_panel(who + "friction - velocity map (Fig. B.11): " + params, "qd [rad/s]", "tau_f [N m]");
      pv.series = {simple, curve, mod, meas};  // models first, the data on top
      pv.legend = plot::LegendPosition::kTopLeft;
      plot::Panel& pz = panels[1 * ncol + ji];
      pz = make_panel(fmt::format("{}zoom around qd = 0 (|qd| <= {} rad/s): {}", who, format_number(vz, 3), params_zoom),
                      "qd [rad/s]", "tau_f [N m]");
      pz.series = {simplez, curvez, mod, meas};
      pz.xlim = std::make_pair(-vz, vz);
      {  // y limits from what lies inside the zoom
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (const auto* s : {&curvez, &simplez, &meas})
          for (std::size_t i = 0; i < s->x.size(); ++i)
            if (std::abs(s->x[i]) <= vz && std::isfinite(s->y[i])) lo = std::min(lo, s->y[i]), hi = std::max(hi, s->y[i]);
        if (hi > lo) pz.ylim = std::make_pair(lo - 0.08 * (hi - lo), hi + 0.08 * (hi - lo));
      }
      pz.vlines = {-m.qd_threshold, m.qd_threshold};
      pz.legend = plot::LegendPosition::kTopLeft;
      plot::Panel& pr = panels[2 * ncol + ji];
      pr = make_panel(fmt::format("{}residual: RMS {} N m", who, format_number(fit.rms_residual, 3)), "qd [rad/s]",
                      "measured - model [N m]");
      pr.series = {res};
      pr.hlines = {0.0};
      plot::Panel& pq = panels[3 * ncol + ji];
      pq = make_panel(fmt::format("{}friction - position map (q_o = {} rad)", who, format_number(m.q_o, 3)), "q [rad]",
                      "tau_f [N m]");
      pq.series = {modq, measq};
    }
    plot::Figure f;
    f.title = fmt::format("identify friction: {}", log_file);
    f.panels = std::move(panels);
    f.columns = static_cast<int>(ncol);
    f.width_px = static_cast<int>(std::min<std::size_t>(ncol, 4)) * 700 + (ncol == 1 ? 300 : 0);
    f.panel_height_px = 380;
    f.shared_legend = ncol > 1;
    plot::save(f, plot_file);
  }

  // The model a model/tuning file carries for the runtime feed-forward, among those it runs
  // (control::FrictionCompensator: static_b4, simplified_613, frictional_memory, lugre,
  // lugre_joint). auto: the one with the lowest RMS on the validation data (held out: the automatic
  // split or --validate), a dynamic model only where it was fitted and its parameter (T_L, sigma0)
  // did not end on a bound (a lag on the lower one is no lag: a static model refitted, not a
  // memory); without validation data, the static model.
  struct RuntimeChoice {
    std::string name = "static_b4", by;
    double rms = kNaN, static_rms = kNaN;  // on the validation data [N m]
    std::string best;                      // the best model of all there
    double best_rms = kNaN;
    bool held_out = false;
    bool memory() const { return name == "frictional_memory"; }
  };
  RuntimeChoice runtime_choice(const JointRun& r) const {
    RuntimeChoice c;
    auto score = [&](const char* name) -> const FrictionModelScore* {
      if (r.selection)
        for (const auto& m : r.selection->models)
          if (m.name == name) return &m;
      return nullptr;
    };
    if (r.selection) {
      c.best = r.selection->best;
      c.best_rms = r.selection->models.empty() ? kNaN : r.selection->models.front().rms;
      c.held_out = (r.split && r.split->first > 0) || validate_file != log_file;
    }
    const char* how = c.held_out ? "held-out" : "in-sample";
    if (const auto* st = score("static_b4")) c.static_rms = st->rms;
    if (feed_forward == "memory" && r.memory_joint) {
      c.name = "frictional_memory", c.by = "--feed-forward memory";
    } else if (feed_forward == "lugre" && (r.lugre_joint || r.lugre)) {
      c.name = r.lugre_joint ? "lugre_joint" : "lugre", c.by = "--feed-forward lugre";
    } else if (feed_forward == "static" || feed_forward == "simplified") {
      c.name = feed_forward == "static" ? "static_b4" : "simplified_613";
      c.by = "--feed-forward " + feed_forward;
    } else if (!r.selection) {
      c.by = "static model (no validation data to choose on)";
    } else {
      std::vector<std::string> candidates = {"static_b4", "simplified_613"};
      std::string left_out;
      if (!r.memory_joint)
        left_out = "; frictional memory not fitted (--memory or --dynamic)";
      else if (r.memory_joint->at_bound)
        left_out = fmt::format("; frictional memory left out: its lag T_L = {:.3g} s ended on a bound", r.memory_joint->memory_time);
      else
        candidates.push_back("frictional_memory");
      if (r.lugre && r.lugre->at_bound)
        left_out += fmt::format("; lugre left out: sigma0 = {:.3g} N m/rad ended on a bound", r.lugre->params.sigma0);
      else if (r.lugre)
        candidates.push_back("lugre");
      if (r.lugre_joint && r.lugre_joint->at_bound)
        left_out += fmt::format("; lugre_joint left out: sigma0 = {:.3g} N m/rad ended on a bound", r.lugre_joint->lugre.sigma0);
      else if (r.lugre_joint)
        candidates.push_back("lugre_joint");
      double best = kNaN;
      for (const auto& n : candidates)
        if (const auto* m = score(n.c_str()); m && !(m->rms >= best)) best = m->rms, c.name = n;
      c.by = fmt::format("lowest {} RMS of the runtime models ({}){}", how, fmt::join(candidates, ", "), left_out);
    }
    const auto* chosen = score(c.name.c_str());
    c.rms = chosen ? chosen->rms : kNaN;
    return c;
  }
  Json runtime_choice_json(const RuntimeChoice& c, const JointRun& r) const {
    Json j{{"runtime_model", c.name}, {"by", c.by}, {"rms", json_number(c.rms)}, {"static_b4_rms", json_number(c.static_rms)},
           {"held_out", c.held_out}};
    if (c.memory() && r.memory_joint) j["time_constant"] = json_number(r.memory_joint->memory_time);
    if (c.name == "lugre_joint") j["sigma0"] = json_number(r.lugre_joint->lugre.sigma0), j["sigma1"] = json_number(r.lugre_joint->lugre.sigma1);
    if (c.name == "lugre") j["sigma0"] = json_number(r.lugre->params.sigma0), j["sigma1"] = json_number(r.lugre->params.sigma1);
    if (!c.best.empty()) {
      j["best"] = c.best, j["best_rms"] = json_number(c.best_rms);
      j["best_runs_at_runtime"] = c.best == c.name;
    }
    return j;
  }

  Json section_json(const std::vector<JointRun>& runs) const {
    Json sec;
    sec["model"] = "B.7";
    sec["units"] = "kappa N m s/rad, tau_c/tau_s N m, alpha s/rad, eta N m/rad, q_o rad, qd_threshold rad/s";
    Json arr = Json::array();
    for (const auto& r : runs) {
      Json j;
      j["joint"] = r.joint ? Json(r.joint) : Json(nullptr);
      const RuntimeChoice c = runtime_choice(r);
      // The static part of the runtime model: the joint refit's, with its lag, for the memory.
      const bool lj = c.name == "lugre_joint", lg = c.name == "lugre";
      Json m = model_json(c.memory() ? r.memory_joint->model : (lj ? r.lugre_joint->model : r.fit.model));
      for (auto& [k, v] : m.items()) j[k] = v;
      if (c.memory()) j["velocity_lag"] = {{"time_constant", json_number(r.memory_joint->memory_time)}, {"units", "s"}};
      if (lj || lg) {
        const LugreParams& p = lj ? r.lugre_joint->lugre : r.lugre->params;
        j["lugre"] = {{"sigma0", json_number(p.sigma0)}, {"sigma1", json_number(p.sigma1)},
                      {"units", "sigma0 N m/rad, sigma1 N m s/rad"}};
      }
      j["runtime_model"] = c.name;
      j["simplified"] = simple_json(r.fit.simple);
      // [N m] of the runtime model on the validation data (the static model's without a selection)
      j["validation_rms"] = std::isfinite(c.rms) ? json_number(c.rms)
                                                 : (r.validation ? json_number(r.validation->rms) : Json(nullptr));
      j["selection"] = runtime_choice_json(c, r);
      Json notes = Json::array();
      for (int k = 0; k < kNumFrictionParams; ++k) {
        const auto& p = r.fit.params[static_cast<std::size_t>(k)];
        if (p.status != Identifiability::kIdentified && p.status != Identifiability::kFixed)
          notes.push_back(fmt::format("{}: {}", param_name(k), p.reason));
      }
      j["not_identified"] = notes;
      arr.push_back(j);
    }
    sec["joints"] = arr;
    return sec;
  }

  void write_model(const std::vector<JointRun>& runs, const std::vector<std::string>& inputs) const {
    const Json sec = section_json(runs);
    if (!tuning_in.empty()) {
      std::vector<std::string> extra;
      for (const auto& f : inputs)
        if (f != tuning_in) extra.push_back(f);
      tuning_file::add_section(tuning_in, out_file, "friction", sec, command_line(), extra);
    } else {
      Json doc;
      doc["format"] = "teletune-friction-model";
      doc["version"] = 1;
      doc["friction"] = sec;
      tuning_file::write_standalone(out_file, doc, command_line(), inputs);
    }
  }
};

// ------------------------------------------------------------------------- synth friction
struct SynthFrictionCmd {
  std::string out_file, experiment = "torque", joints_spec;
  SynthFrictionOptions opt;
  std::optional<double> inertia, amplitude, amplitude2;
  bool pure_sine = false;
  int digits = 0;
  std::optional<double> lugre_sigma0, lugre_sigma1;

  int run() {
    try {
      opt.experiment = synth_experiment_from_string(experiment);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--experiment: ") + e.what());
    }
    if (const std::string why = opt.validate(); !why.empty()) throw UsageError("invalid option: " + why);
    if (digits < 0 || digits > 17) throw UsageError(fmt::format("--digits {}: expected 0 (exact) to 17", digits));
    std::vector<int> joints = {0};
    std::vector<SynthJoint> arm = {SynthJoint{}};
    if (!joints_spec.empty()) {
      joints = parse_joint_list(joints_spec);
      const auto full = synthetic_arm();
      arm.clear();
      for (int j : joints) {
        if (j > 7) throw UsageError(fmt::format("--joints: the synthetic arm has joints 1..7, got {}", j));
        arm.push_back(full[static_cast<std::size_t>(j - 1)]);
      }
    }
    // (SynthJoint's own check would surface as an internal error, exit 1)
    if (inertia && !(std::isfinite(*inertia) && *inertia > 0))
      throw UsageError(fmt::format("--inertia {}: must be a finite number > 0 [kg m^2]", *inertia));
    for (const auto& [v, name] : {std::pair{amplitude, "--amplitude"}, std::pair{amplitude2, "--amplitude2"}})
      if (v && !std::isfinite(*v)) throw UsageError(fmt::format("{} {}: must be a finite number [N m]", name, *v));
    for (auto& a : arm) {
      if (inertia) a.inertia = *inertia;
      if (amplitude) a.amplitude = *amplitude;
      if (amplitude2) a.amplitude2 = *amplitude2;
      if (pure_sine) a.amplitude2 = 0.0;
    }
    const bool lugre = lugre_sigma0 || lugre_sigma1;
    if (lugre && opt.experiment != SynthExperiment::kTorque)
      throw UsageError("--lugre-sigma0/--lugre-sigma1 apply to --experiment torque (forward simulation)");
    if (pure_sine && opt.experiment == SynthExperiment::kTorque)
      std::cerr << "teletune synth friction: warning: a pure-sine torque makes qdd nearly proportional to q: "
                   "inertia and eta cannot be told apart from this log alone\n";
    std::vector<SynthFrictionLog> logs;
    for (std::size_t k = 0; k < arm.size(); ++k) {
      if (lugre) {
        LugreParams lp;
        if (lugre_sigma0) lp.sigma0 = *lugre_sigma0;
        if (lugre_sigma1) lp.sigma1 = *lugre_sigma1;
        logs.push_back(synth_lugre_log(arm[k], lp, opt, joints[k]));
      } else {
        logs.push_back(synth_friction_log(arm[k], opt, joints[k]));
      }
    }
    AtomicOutputFile f(out_file);
    auto num = [&](double v) { return digits ? fmt::format("{:.{}g}", v, digits) : csv_number(v); };
    std::vector<std::string> head = {"t"};
    for (int j : joints)
      for (const char* c : {"q", "qd", "qdd", "tau", "tau_f"}) head.push_back(j ? fmt::format("{}_{}", c, j) : c);
    auto& os = f.stream();
    os << "# teletune synth friction --experiment " << experiment << " --seed " << opt.seed
       << ": tau_f is the true friction; qd, qdd exact; tau carries noise " << opt.noise_tau << " N m\n";
    os << csv_row(head) << "\n";
    for (std::size_t i = 0; i < logs.front().t.size(); ++i) {
      std::vector<std::string> row = {num(logs.front().t[i])};
      for (const auto& L : logs)
        for (const auto* c : {&L.q, &L.qd, &L.qdd, &L.tau, &L.tau_f}) row.push_back(num((*c)[i]));
      os << csv_row(row) << "\n";
    }
    f.commit();
    return 0;
  }
};

}  // namespace

void register_friction_commands(CLI::App& root, Registry& reg) {
  {
    auto cmd = std::make_shared<IdentifyFrictionCmd>();
    CLI::App* g = command_group(root, "identify", "Identify models from logs");
    CLI::App* a = g->add_subcommand("friction", "Joint friction (Stribeck, viscous, Coulomb, torsional spring) from a log");
    cmd->app = a;
    a->footer(
        "Model (B.4), asymmetric: for each speed sign tau_f = tau_c + (tau_s - tau_c) exp(-alpha |qd|)\n"
        "+ kappa qd + eta (q + q_o), negative-side tau_c and tau_s negative (Table B.1). q_o is not\n"
        "identifiable apart from tau_c (eta q_o is a constant offset): fixed by --q-o, absorbed in tau_c.\n"
        "Friction torque (B.1): tau_f = tau - J qdd [- g] [- model torque]. Missing qd/qdd columns are\n"
        "estimated from q (--differentiate levant|linear). Samples with |qd| < --min-speed are stuck.\n"
        "Steps: initial guess by B.4's procedure (high-speed lines, per-cycle stiction peaks, alpha =\n"
        "inverse Stribeck speed, eta from --elastic-log or the residual), joint Ceres refinement with a\n"
        "robust loss and physical bounds, std from ceres::Covariance; a parameter that is rank-deficient,\n"
        "spans zero, ends on a bound or has no data (no motion in a direction, no low-speed samples)\n"
        "is reported with the reason. Feed-forward: (B.7) with --qd-threshold, (6.13) with\n"
        "--qd-threshold-simple. A pure-sine torque makes qdd ~ q: J errors are absorbed into eta.\n"
        "Examples:\n"
        "  teletune identify friction --log data/friction/torque_j7.csv --inertia 0.01 \\\n"
        "      --elastic-log data/friction/sweep_j7.csv --validate data/friction/spline_j7.csv\n"
        "  teletune identify friction --log data/friction/torque_arm.csv --joints 1..7 --q q_{i} --qd qd_{i} \\\n"
        "      --qdd qdd_{i} --tau tau_{i} --inertia 0.137,0.108,0.0289,0.0397,0.0165,0.0102,0.00745 --json");
    a->add_option("--log", cmd->log_file, "Input log: CSV with a header row of column names, or MATLAB .mat (see README)")->required();
    a->add_option("--q", cmd->q_col, "Position column [rad] (default q); may contain {i}");
    a->add_option("--qd", cmd->qd_col, "Velocity column [rad/s] (default qd; estimated from q if absent)");
    a->add_option("--qdd", cmd->qdd_col, "Acceleration column [rad/s^2] (default qdd; estimated if absent)");
    a->add_option("--tau", cmd->tau_col, "Applied torque column [N m] (default tau)");
    a->add_option("--time", cmd->time_col, "Time column for differentiation (default 'time', else 't')");
    a->add_option("--time-unit", cmd->time_unit, "Unit of the time column: s (default), ms, us or ns")
        ->check(CLI::IsMember({"s", "ms", "us", "ns"}));
    add_nan_option(a, cmd->nan);
    a->add_option("--sample-time", cmd->sample_time, "Sample time [s] for differentiation (no time column read)");
    a->add_option("--threads", cmd->threads,
                  "Threads for reading the log (default: all cores; the result is identical for any count)")
        ->check(CLI::Range(1, 1024));
    a->add_option("--inertia", cmd->inertia_spec, "Joint inertia J [kg m^2], one value or one per joint (B.1)");
    a->add_option("--gravity-col", cmd->gravity_col, "Column with the gravity torque g_i [N m] to subtract (B.1)");
    a->add_option("--model-torque", cmd->model_torque_col,
                  "Column with a rigid-body torque from a full model [N m] to subtract (B.1)");
    a->add_option("--joints", cmd->joints_spec, "Joints, e.g. 1..7: expands {i} in every column option");
    a->add_option("--differentiate", cmd->differentiate, "levant (default) or linear (zero-phase), appendix A");
    a->add_option("--lipschitz", cmd->diff.lipschitz, "Levant L >= sup|q'''| [rad/s^3] (default: from the data)");
    a->add_option("--diff-bandwidth", cmd->diff.bandwidth, "Linear differentiator pole [rad/s] (default 0.1 pi/dt)");
    a->add_option("--elastic-log", cmd->elastic_file, "Constant-speed sweep log (B.3) for eta; same columns");
    a->add_option("--validate", cmd->validate_file, "Second log: RMS/max error of the model and error by speed bin");
    a->add_option("--holdout", cmd->holdout,
                  "Without --validate: estimate on the head of the log, validate on a tail of about this fraction, "
                  "split at the start of a motion run so that both parts move in both directions (default 0.25; "
                  "0: estimate on every sample, no validation)")
        ->check(CLI::Range(0.0, 0.9));
    a->add_flag("--no-joint", cmd->no_joint,
                "With --lugre/--maxwell-slip: skip the joint refit of the static and dynamic parameters");
    a->add_option("--q-o", cmd->opt.q_o, "Spring rest position q_o [rad] (default 0), absorbed into tau_c");
    a->add_flag("--free-q-o", cmd->opt.free_q_o, "Diagnosis: also fit q_o (reported as rank-deficient)");
    a->add_option("--min-speed", cmd->opt.min_speed, "Speed [rad/s] below which samples are stuck (default 1e-3)");
    a->add_option("--loss", cmd->loss, "Robust loss: huber (default), cauchy, none");
    a->add_option("--loss-scale", cmd->opt.loss_scale, "Loss scale [N m] (default 1.345 x robust sigma of the initial residual)");
    a->add_option("--max-iterations", cmd->opt.max_iterations, "Ceres iteration limit (default 200)");
    a->add_flag("--no-refine", cmd->no_refine, "Stop after the initial guess (B.4's physical procedure)");
    a->add_option("--qd-threshold", cmd->opt.qd_threshold, "Smoothing half-width of (B.7) [rad/s] (default 0.005, Table B.1)");
    a->add_option("--qd-threshold-simple", cmd->opt.qd_threshold_simple,
                  "Half-width of the simplified model (6.13) [rad/s] (default 0.001, 6.3.2)");
    a->add_flag("--lugre", cmd->fit_lugre, "Also fit LuGre sigma0, sigma1 (B.3) with the static part fixed");
    a->add_option("--lugre-sigma0", cmd->lugre_start.sigma0, "LuGre start sigma0 [N m/rad] (default 200)");
    a->add_option("--lugre-sigma1", cmd->lugre_start.sigma1, "LuGre start sigma1 [N m s/rad] (default 1)");
    a->add_flag("--maxwell-slip", cmd->fit_gms,
                "Also fit a generalized Maxwell-slip presliding model (static part fixed, position-driven)");
    a->add_option("--gms-elements", cmd->gms_opt.elements, "Maxwell-slip elements (default 4)");
    a->add_flag("--memory", cmd->fit_memory,
                "Also fit frictional memory: the static model driven by a first-order lag of the velocity, "
                "the lag T_L [s] fitted jointly with the static part (scored as frictional_memory)");
    a->add_flag("--dynamic", cmd->fit_dynamic, "Fit every dynamic model (--lugre --maxwell-slip --memory)");
    a->add_option("--feed-forward", cmd->feed_forward,
                  "Runtime model the output file carries (runtime_model): auto (of static B.4, simplified 6.13 "
                  "and, where fitted, frictional memory and LuGre, the lowest validation RMS; a dynamic model "
                  "whose parameter ended on a bound left out; static without validation data), static, "
                  "simplified, memory (needs --memory) or lugre (needs --lugre; the joint refit where done)")
        ->check(CLI::IsMember({"auto", "static", "simplified", "memory", "lugre"}))
        ->capture_default_str();
    a->add_option("--position-model", cmd->position_model,
                  "Opt-in term for a RIGID-BODY-MODEL error (not friction), fitted jointly with each model: "
                  "off (default), gravity (a sin q + b cos q), fourier:N (N = 1..8) or poly:N (Legendre "
                  "polynomials of degree 2..N over the log's q range, N = 2..8: well conditioned over a short "
                  "range); scored as <model>+<term>");
    a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
    a->add_option("--curve", cmd->curve_file, "CSV: qd, q, measured friction, model (B.7), simplified (6.13)");
    a->add_option("--plot", cmd->plot_file, "Friction-velocity (Fig. B.11) and friction-position maps (PNG, SVG or PDF)");
    a->add_option("--tuning", cmd->tuning_in, "Tuning file to extend with section \"friction\" (needs -o)");
    a->add_option("-o,--out", cmd->out_file, "Output: the extended tuning file, or (without --tuning) a model file");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
  {
    auto cmd = std::make_shared<SynthFrictionCmd>();
    CLI::App* g = command_group(root, "synth", "Generate seeded synthetic example logs");
    CLI::App* a = g->add_subcommand("friction", "Seeded synthetic friction log with Table B.1's parameters");
    a->footer(
        "Experiments (appendix B): torque = open-loop A1 sin(2 pi f1 t) + A2 sin(2 pi f2 t) simulated\n"
        "through J qdd = tau - tau_f with stick-slip (thesis: A1 = 0.3 N m, f1 = 0.25 Hz; A2 > 0 by\n"
        "default because a pure sine makes qdd ~ q and J indistinguishable from eta); sweep = constant-\n"
        "speed position-controlled sweep (B.3, for eta); spline = random position-controlled spline for\n"
        "validation (B.5). Friction (B.4) with Table B.1 (one joint) or, with --joints, an illustrative\n"
        "7-joint arm from Table 6.1. Columns t, q, qd, qdd, tau, tau_f (true friction), or q_<i>, ...\n"
        "Examples:\n"
        "  teletune synth friction --experiment torque --seed 1 --noise-tau 0.005 -o torque_j7.csv\n"
        "  teletune synth friction --experiment sweep --seed 2 -o sweep_j7.csv");
    a->add_option("-o,--out", cmd->out_file, "Output CSV")->required();
    a->add_option("--experiment", cmd->experiment, "torque (default), sweep or spline");
    a->add_option("--joints", cmd->joints_spec, "Joints of the synthetic arm, e.g. 1..7 (columns q_<i>, ...)");
    a->add_option("--seed", cmd->opt.seed, "Random seed (default 1)");
    a->add_option("--dt", cmd->opt.dt, "Sample time [s] (default 0.004)");
    a->add_option("--substeps", cmd->opt.substeps, "Integration substeps per sample (default 40)");
    a->add_option("--duration", cmd->opt.duration, "Duration [s] (default: torque 40, sweep 2 round trips, spline 60)");
    a->add_option("--noise-tau", cmd->opt.noise_tau, "Torque noise std [N m] (default 0)");
    a->add_option("--noise-q", cmd->opt.noise_q, "Position noise std [rad] (default 0)");
    a->add_option("--frequency", cmd->opt.frequency, "f1 [Hz] (default 0.25)");
    a->add_option("--frequency2", cmd->opt.frequency2, "f2 [Hz] (default 1.37)");
    a->add_option("--amplitude", cmd->amplitude, "A1 [N m] (default 0.3 for Table B.1)");
    a->add_option("--amplitude2", cmd->amplitude2, "A2 [N m] (default 0.1 for Table B.1)");
    a->add_flag("--pure-sine", cmd->pure_sine, "A2 = 0: the thesis's excitation (warns: J and eta inseparable)");
    a->add_option("--inertia", cmd->inertia, "Joint inertia [kg m^2] (default 0.01 for Table B.1)");
    a->add_option("--sweep-speed", cmd->opt.sweep_speed, "Sweep speed [rad/s] (default 1)");
    a->add_option("--sweep-range", cmd->opt.sweep_range, "Sweep from -range to +range [rad] (default 2)");
    a->add_option("--lugre-sigma0", cmd->lugre_sigma0, "Simulate LuGre (B.3) friction with this sigma0 [N m/rad]");
    a->add_option("--lugre-sigma1", cmd->lugre_sigma1, "LuGre sigma1 [N m s/rad] (default 1)");
    a->add_option("--digits", cmd->digits, "Significant digits (default 0 = exact round trip)");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
}

}  // namespace teletune::cli
