#include "experiments_common.hpp"

namespace teletune::sim::detail {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
std::string g4(double v) { return std::isfinite(v) ? fmt("%.4g", v) : std::string("inf"); }
std::string num(double v) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "nan");
  return fmt("%.6g", v);
}

std::size_t first_at(const std::vector<double>& t, double t0) {
  return static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t0 - 1e-12) - t.begin());
}
double rms_window(const Trace& tr, const std::vector<double>& y, double t0, double t1) {
  const auto& t = tr["t"];
  double s = 0;
  std::size_t n = 0;
  for (std::size_t i = first_at(t, t0); i < t.size() && t[i] <= t1; ++i, ++n) s += y[i] * y[i];
  return n ? std::sqrt(s / static_cast<double>(n)) : 0.0;
}
double std_window(const Trace& tr, const std::vector<double>& y, double t0, double t1) {
  const auto& t = tr["t"];
  double s = 0, s2 = 0;
  std::size_t n = 0;
  for (std::size_t i = first_at(t, t0); i < t.size() && t[i] <= t1; ++i, ++n) {
    s += y[i];
    s2 += y[i] * y[i];
  }
  if (n < 2) return 0.0;
  const double m = s / static_cast<double>(n);
  return std::sqrt(std::max(0.0, (s2 - static_cast<double>(n) * m * m) / static_cast<double>(n - 1)));
}
double max_abs_window(const Trace& tr, const std::vector<double>& y, double t0, double t1) {
  const auto& t = tr["t"];
  double m = 0;
  for (std::size_t i = first_at(t, t0); i < t.size() && t[i] <= t1; ++i) m = std::max(m, std::fabs(y[i]));
  return m;
}
std::vector<double> diff(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  return d;
}

Run teleop_run(const std::string& name, const TeleopScenario& s, bool must_be_stable) {
  TeleopResult r = simulate_teleop(s);
  Run run;
  run.name = name;
  run.trace = std::move(r.trace);
  run.metrics = metrics_json(r.metrics);
  if (!r.runtime_notes.empty()) run.metrics["runtime_controllers"] = r.runtime_notes;  // what the robot runs
  run.verdict = r.verdict;
  run.verdict_reason = r.verdict_reason;
  run.verdict_time = r.verdict_time;
  run.must_be_stable = must_be_stable;
  return run;
}

void finish(ExperimentResult& e) {
  e.verdict = Verdict::kStable;
  for (const auto& r : e.runs)
    if (r.must_be_stable && r.verdict == Verdict::kUnstable) {
      e.verdict = Verdict::kUnstable;
      e.verdict_reason += (e.verdict_reason.empty() ? "" : "; ") + r.name + ": " + r.verdict_reason;
    }
  if (e.verdict == Verdict::kStable)
    for (const auto& r : e.runs)
      if (r.must_be_stable && r.verdict == Verdict::kDrifted) {
        e.verdict = Verdict::kDrifted;
        e.verdict_reason += (e.verdict_reason.empty() ? "" : "; ") + r.name + ": " + r.verdict_reason;
      }
  if (e.verdict == Verdict::kStable) e.verdict_reason = "every run expected to be stable is stable";
}

// Table 3.1 master: real b = 2, m = 1; estimated b = 2.6, m = 1.2; desired 1, 4, 4.
DeviceSpec table31_device() {
  DeviceSpec d;
  d.m = 1.0;
  d.b = 2.0;
  d.controller.estimate = {1.2, 2.6};
  d.controller.target = {1.0, 4.0, 4.0};
  return d;
}

TeleopScenario master_alone(const ExperimentOptions& o, double duration) {
  TeleopScenario s;
  s.slave_enabled = false;
  s.duration = duration * o.duration_scale;
  s.substeps = o.substeps;
  s.master = table31_device();
  s.channel.kf = 0.0;
  return s;
}
}  // namespace teletune::sim::detail
