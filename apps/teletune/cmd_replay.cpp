// teletune replay: the passivity observers (4.4), the two-state switching logic (4.5.2) and the
// external force observer (6.2) run offline on a logged teleoperation run (lib/sim/replay.hpp).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "commands.hpp"
#include "system_options.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/json.hpp"
#include "teletune/plot/plot.hpp"
#include "teletune/sim/replay.hpp"

namespace teletune::cli {
namespace {

using sim::Detector;

const char* detector_label(Detector d) {
  switch (d) {
    case Detector::kTotal: return "total energy E < -E0 (4.32)";
    case Detector::kTotalTrend: return "trend of E < -Ebar (4.4.1)";
    case Detector::kSlaveObserverTrend: return "trend of E_obs < -Ebar (online)";
    case Detector::kNonConservative: return "E_nc < 0 (4.37)";
    case Detector::kNonConservativeTrend: return "trend of E_nc < -Ebar";
    case Detector::kTwoSidedMaster: return "two-sided master W_m < 0 (4.41)";
    case Detector::kTwoSidedSlave: return "two-sided slave W_s < 0 (4.41)";
  }
  return "?";
}
const char* state_name(control::ImpedanceState s) { return s == control::ImpedanceState::kH ? "H" : "L"; }

// Every k-th index so that at most `max_points` remain (plots only).
std::vector<std::size_t> decimate(std::size_t n, std::size_t max_points) {
  std::vector<std::size_t> idx;
  const std::size_t step = std::max<std::size_t>(1, (n + max_points - 1) / max_points);
  for (std::size_t i = 0; i < n; i += step) idx.push_back(i);
  return idx;
}

struct ReplayCmd {
  std::string log_file, tuning_in, out_file, plot_file, profile = "L";
  NonFinitePolicy nan = NonFinitePolicy::kError;
  std::string col_t, col_xm = "x_m", col_vm = "v_m", col_fh = "f_h", col_xs = "x_s", col_vs = "v_s",
              col_fe = "f_e", col_us = "u_s";
  std::string observers = "total,nc,two_sided", switch_on = "slave";
  std::optional<double> sample_time, delay, kp, E0, mm, km, ms, ks, energy_threshold, recover_fraction, dwell;
  std::optional<double> trend_tau, contact_force, contact_release, slave_mass, slave_damping, momentum_gain;
  double time_tolerance = 0.01;
  bool json = false, trapezoidal = false, no_two_state = false, no_contact_rule = false, fail_on_active = false, unchecked = false;
  CLI::App* app = nullptr;

  // Column name of a ReplayLog field, for error messages.
  const std::string& csv_name(const std::string& field) const {
    if (field == "x_m") return col_xm;
    if (field == "v_m") return col_vm;
    if (field == "f_h") return col_fh;
    if (field == "x_s") return col_xs;
    if (field == "v_s") return col_vs;
    if (field == "f_e") return col_fe;
    if (field == "u_s") return col_us;
    return col_t;
  }

  sim::ReplayConfig make_config(std::vector<std::string>& inputs) const {
    sim::ReplayConfig c;
    c.time_tolerance = time_tolerance;
    if (!(time_tolerance > 0 && time_tolerance < 1)) throw UsageError("--time-tolerance must be in (0, 1)");
    if (profile != "H" && profile != "L") throw UsageError("--profile: expected H or L, got '" + profile + "'");
    if (!tuning_in.empty()) {
      inputs.push_back(tuning_in);
      const tuning_file::Tuning t = load_tuning_input(tuning_in, unchecked, "replay");
      c.sample_time = t.sample_time;
      c.delay = t.design_delay;
      c.kp = t.kp;
      c.mbar_m = t.master.mm;
      c.kbar_m = t.master.km;
      const tuning_file::SlaveProfile& p = profile == "H" ? t.H : t.L;
      c.mbar_s = p.ms;
      c.kbar_s = p.ks;
      c.energy_threshold = t.switching.energy_threshold;
      c.recover_fraction = t.switching.recover_fraction;
      c.dwell = t.switching.dwell;
    }
    auto set = [](double& field, const std::optional<double>& v) {
      if (v) field = *v;
    };
    set(c.sample_time, sample_time);
    set(c.delay, delay);
    set(c.kp, kp);
    set(c.E0, E0);
    set(c.mbar_m, mm);
    set(c.kbar_m, km);
    set(c.mbar_s, ms);
    set(c.kbar_s, ks);
    set(c.energy_threshold, energy_threshold);
    set(c.recover_fraction, recover_fraction);
    set(c.dwell, dwell);
    set(c.trend_tau, trend_tau);
    set(c.contact_force, contact_force);
    set(c.contact_release_time, contact_release);
    set(c.slave_mass, slave_mass);
    set(c.slave_damping, slave_damping);
    set(c.momentum_gain, momentum_gain);
    if (sample_time && !(*sample_time > 0)) throw UsageError(fmt::format("--sample-time {} must be > 0", *sample_time));
    if (slave_mass && !(*slave_mass > 0)) throw UsageError(fmt::format("--slave-mass {} must be > 0", *slave_mass));
    c.trapezoidal = trapezoidal;
    c.total = c.non_conservative = c.two_sided = false;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= observers.size(); ++i)
      if (i == observers.size() || observers[i] == ',') {
        const std::string o = observers.substr(start, i - start);
        start = i + 1;
        if (o == "total") c.total = true;
        else if (o == "nc") c.non_conservative = true;
        else if (o == "two_sided") c.two_sided = true;
        else throw UsageError(fmt::format("--observers: unknown observer '{}' (expected a comma list of total, nc, two_sided)", o));
      }
    c.two_state = !no_two_state;
    if (!sim::two_state_source_from_string(switch_on, c.source))
      throw UsageError(fmt::format("--switch-on: expected slave, total or nc, got '{}'", switch_on));
    if (no_contact_rule) c.require_contact = c.restore_requires_no_contact = false;
    if (const std::string why = c.validate(); !why.empty()) {
      // name the option that sets the field
      static const std::pair<const char*, const char*> opt[] = {
          {"sample_time", "--sample-time"}, {"delay", "--delay"}, {"kp", "--kp"}, {"E0", "--e0"},
          {"mbar_m", "--mm"}, {"kbar_m", "--km"}, {"mbar_s", "--ms"}, {"kbar_s", "--ks"},
          {"trend_tau", "--trend-tau"}, {"energy_threshold", "--energy-threshold"},
          {"recover_fraction", "--recover-fraction"}, {"dwell", "--dwell"}, {"contact_force", "--contact-force"},
          {"contact_release_time", "--contact-release"}, {"slave_mass", "--slave-mass"},
          {"slave_damping", "--slave-damping"}, {"momentum_gain", "--momentum-gain"},
          {"two-state source", "--switch-on/--observers"}};
      std::string name;
      for (const auto& [f, o] : opt)
        if (why.rfind(f, 0) == 0) name = o;
      throw UsageError(fmt::format("{}{}{}", name, name.empty() ? "" : ": ", why) +
                       (tuning_in.empty() ? "" : " (after applying --tuning " + tuning_in + ")"));
    }
    return c;
  }

  int run() {
    std::vector<std::string> inputs = {log_file};
    sim::ReplayConfig cfg = make_config(inputs);
    if (!out_file.empty()) refuse_overwrite_of_inputs(out_file, inputs, "-o");
    if (!plot_file.empty()) {
      refuse_overwrite_of_inputs(plot_file, inputs, "--plot");
      check_plot_extension(plot_file);
    }

    // --- the log
    CsvReadOptions ro;
    ro.nonfinite = nan;
    CsvReader reader(log_file, ro);
    if (col_t.empty()) col_t = reader.has_column("time") ? "time" : "t";  // one default: 'time', else 't'
    reader.set_interpolate_by(col_t);
    const bool momentum_wanted = cfg.slave_mass > 0;
    const bool want_us = momentum_wanted || app->count("--u-s") > 0;
    std::vector<std::pair<std::string, const char*>> cols = {{col_t, "--time"}, {col_xm, "--x-m"}, {col_vm, "--v-m"},
                                                             {col_fh, "--f-h"}, {col_xs, "--x-s"}, {col_vs, "--v-s"},
                                                             {col_fe, "--f-e"}};
    if (want_us) cols.emplace_back(col_us, "--u-s");
    std::vector<std::string> names;
    for (const auto& [name, opt] : cols) {
      if (!reader.has_column(name)) {
        std::string avail;
        for (std::size_t k = 0; k < reader.header().size() && k < 40; ++k) avail += (k ? ", " : "") + reader.header()[k];
        throw InputError(InputLocation(log_file, 0, 0, name),
                         fmt::format("no column named '{}' (set the column with {}; the log has: {})", name, opt, avail));
      }
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
    if (momentum_wanted && !app->count("--slave-damping"))
      std::cerr << "teletune replay: note: --slave-damping not given: the momentum observer assumes b_hat = 0\n";
    const CsvTable tab = reader.read(names);
    sim::ReplayLog log{tab.column(col_t), tab.column(col_xm), tab.column(col_vm), tab.column(col_fh),
                       tab.column(col_xs), tab.column(col_vs), tab.column(col_fe), {}};
    if (want_us) log.u_s = tab.column(col_us);

    sim::ReplayResult r;
    try {
      r = sim::replay(log, cfg);
    } catch (const std::invalid_argument& e) {  // the config is checked above: k T >= 2 is left
      std::string msg = e.what();
      const std::string field = "ReplayConfig.momentum_gain";
      if (msg.rfind(field, 0) == 0) msg = "--momentum-gain" + msg.substr(field.size());
      throw UsageError(msg);
    }
    if (r.status != sim::ReplayStatus::kOk) {
      const std::string& col = csv_name(r.bad_column);
      const std::size_t line = r.bad_row < tab.line_of_row.size() && r.status != sim::ReplayStatus::kSampleTimeMismatch
                                   ? tab.line_of_row[r.bad_row]
                                   : 0;
      std::string msg = r.message;
      if (r.status == sim::ReplayStatus::kSampleTimeMismatch)
        msg += sample_time ? " (--sample-time)" : " (sample_time of --tuning " + tuning_in + ")";
      throw InputError(InputLocation(log_file, line, line ? reader.column_index(col) + 1 : 0, col), msg);
    }

    // --- outputs (files first: a failure leaves no partial set of outputs on stdout)
    if (!plot_file.empty()) write_plot(r, cfg, log);
    if (!out_file.empty()) write_file_atomically(out_file, sim::trace_csv({{"replay", &r.series}}), inputs);
    if (json) std::cout << to_json(r, cfg).dump(2) << "\n";
    else print_summary(r, cfg);
    return fail_on_active && r.network_active ? static_cast<int>(ExitCode::kNegativeVerdict) : 0;
  }

  Json to_json(const sim::ReplayResult& r, const sim::ReplayConfig& c) const {
    const auto& s = r.series;
    Json j;
    j["log"] = log_file;
    j["samples"] = r.rows;
    j["sample_time"] = r.T;
    j["duration"] = s["t"].back() - s["t"].front();
    j["delay"] = c.delay;
    j["delay_samples"] = r.delay_samples;
    Json obs = Json::array();
    if (c.total) obs.push_back("total");
    if (c.non_conservative) obs.push_back("nc");
    if (c.two_sided) obs.push_back("two_sided");
    j["config"] = {{"observers", obs},
                   {"E0", c.E0},
                   {"trapezoidal", c.trapezoidal},
                   {"kp", c.kp},
                   {"mbar_m", c.mbar_m},
                   {"kbar_m", c.kbar_m},
                   {"mbar_s", c.mbar_s},
                   {"kbar_s", c.kbar_s},
                   {"trend_tau", c.trend_tau},
                   {"energy_threshold", c.energy_threshold}};
    j["network_active"] = r.network_active;
    Json fin = Json::object();
    for (const char* q : {"E_m", "E_s", "E", "E_obs", "E_nc", "W_m", "W_s"})
      if (s.has(q)) fin[q] = json_number(s[q].back());
    j["energy_final"] = fin;
    Json dets = Json::object();
    for (const auto& d : r.detectors) {
      if (!d.ran) continue;
      dets[sim::to_string(d.detector)] = {{"quantity", sim::detector_quantity(d.detector)},
                                          {"active", d.active_samples > 0},
                                          {"active_time", d.active_time},
                                          {"first_active", json_number(d.first_active)},
                                          {"intervals", d.intervals},
                                          {"min", d.min_value},
                                          {"t_min", d.t_min}};
    }
    j["detectors"] = dets;
    Json iv = Json::array();
    for (const auto& i : r.intervals)
      iv.push_back({{"detector", sim::to_string(i.detector)},
                    {"start", i.start},
                    {"end", i.end},
                    {"open", i.open},
                    {"min", i.min_value},
                    {"t_min", i.t_min}});
    j["intervals"] = iv;
    if (c.two_state) {
      Json sw = Json::array();
      for (const auto& e : r.switches)
        sw.push_back({{"t", e.t}, {"from", state_name(e.from)}, {"to", state_name(e.to)}, {"trend", e.trend},
                      {"contact", e.contact}});
      j["two_state"] = {{"source", sim::to_string(c.source)},
                        {"energy_threshold", c.energy_threshold},
                        {"recover_fraction", c.recover_fraction},
                        {"dwell", c.dwell},
                        {"contact_force", c.contact_force},
                        {"contact_release_time", c.contact_release_time},
                        {"require_contact", c.require_contact},
                        {"switches", sw},
                        {"count", r.switches.size()},
                        {"time_in_L", r.time_in_L}};
    } else {
      j["two_state"] = nullptr;
    }
    if (r.momentum.ran) {
      const auto& m = r.momentum;
      j["momentum"] = {{"slave_mass", c.slave_mass},
                       {"slave_damping", c.slave_damping},
                       {"gain", c.momentum_gain},
                       {"settle_time", m.settle_time},
                       {"samples", m.samples},
                       {"rms_error", m.rms_error},
                       {"rms_error_filtered", m.rms_error_filtered},
                       {"max_abs_error", m.max_abs_error},
                       {"rms_f_e", m.rms_fe}};
    } else {
      j["momentum"] = nullptr;
    }
    j["units"] = "SI: s, J, N";
    return j;
  }

  void print_summary(const sim::ReplayResult& r, const sim::ReplayConfig& c) const {
    const auto& t = r.series["t"];
    fmt::print("Replay of {}: {} samples, T = {:.6g} s, {:.6g} s, delay d = {:.6g} s ({} samples)\n", log_file, r.rows,
               r.T, t.back() - t.front(), c.delay, r.delay_samples);
    fmt::print("  {:<34} {:>12} {:>13} {:>10} {:>12} {:>10}\n", "detector", "active [s]", "first [s]", "intervals",
               "min [J]", "at [s]");
    for (const auto& d : r.detectors) {
      if (!d.ran) continue;
      fmt::print("  {:<34} {:>12.4g} {:>13} {:>10} {:>12.4g} {:>10.4g}\n", detector_label(d.detector), d.active_time,
                 std::isfinite(d.first_active) ? fmt::format("{:.4f}", d.first_active) : std::string("-"),
                 d.intervals, d.min_value, d.t_min);
    }
    if (c.two_state) {
      fmt::print("  two-state logic on the trend of {} (Ebar {:g} J, recover {:g}, dwell {:g} s): {} switches, "
                 "{:.4g} s in L\n",
                 c.source == sim::TwoStateSource::kSlaveObserver ? "E_obs (slave side, online)"
                 : c.source == sim::TwoStateSource::kTotal       ? "E (central)"
                                                                 : "E_nc",
                 c.energy_threshold, c.recover_fraction, c.dwell, r.switches.size(), r.time_in_L);
      const std::size_t shown = std::min<std::size_t>(r.switches.size(), 20);
      for (std::size_t i = 0; i < shown; ++i) {
        const auto& e = r.switches[i];
        fmt::print("    t = {:<10.4f} {} -> {}   trend {:.4g} J{}\n", e.t, state_name(e.from), state_name(e.to), e.trend,
                   e.contact ? ", in contact" : "");
      }
      if (shown < r.switches.size()) fmt::print("    ... {} more (--json lists all)\n", r.switches.size() - shown);
    }
    if (r.momentum.ran) {
      const auto& m = r.momentum;
      fmt::print("  momentum observer (m_hat {:g} kg, b_hat {:g} N s/m, k {:g} 1/s, after {:.3g} s): RMS(f_e_hat - f_e) "
                 "{:.4g} N (RMS f_e {:.4g} N), lag-matched {:.4g} N, max {:.4g} N\n",
                 c.slave_mass, c.slave_damping, c.momentum_gain, m.settle_time, m.rms_error, m.rms_fe,
                 m.rms_error_filtered, m.max_abs_error);
    }
    const sim::DetectorSummary& tot = r.detectors[static_cast<std::size_t>(Detector::kTotal)];
    if (!r.network_active)
      fmt::print("verdict: passive throughout{}\n", c.total ? " (4.32 holds at every sample)" : "");
    else if (c.total)
      fmt::print("verdict: the network was active (E < -E0, 4.32) for {:.4g} s, first at {:.4f} s (min E {:.4g} J at "
                 "{:.4f} s)\n",
                 tot.active_time, tot.first_active, tot.min_value, tot.t_min);
    else
      fmt::print("verdict: a non-trend observer reported the network active\n");
  }

  void write_plot(const sim::ReplayResult& r, const sim::ReplayConfig& c, const sim::ReplayLog& log) const {
    const auto& s = r.series;
    const auto idx = decimate(s.rows(), 4000);
    auto series = [&](const std::string& col, const std::string& label, bool dashed = false) {
      plot::Series out;
      out.label = label;
      out.dashed = dashed;
      for (std::size_t i : idx) {
        out.x.push_back(s["t"][i]);
        out.y.push_back(s[col][i]);
      }
      return out;
    };
    auto panel = [](std::string title, std::string ylabel) {
      plot::Panel p;
      p.title = std::move(title);
      p.xlabel = "t [s]";
      p.ylabel = std::move(ylabel);
      return p;
    };
    std::vector<plot::Panel> panels;
    if (c.total) {
      plot::Panel p = panel("Port energies (Fig. 4.15a)", "energy [J]");
      p.series = {series("E_m", "E^m = int f_h v_m"), series("E_s", "E^s = -int f_e v_s")};
      p.hlines = {0.0};
      panels.push_back(std::move(p));
      plot::Panel q = panel("Total energy (4.32) and trend (4.4.1)", "energy [J]");
      q.series = {series("E", "E = E^m + E^s"), series("E_obs", "E_obs = E^m(t-d) + E^s (slave side)", true),
                  series("trend", "trend of E")};
      q.hlines = {-c.E0, -c.energy_threshold};
      panels.push_back(std::move(q));
    }
    if (c.non_conservative) {
      plot::Panel p = panel("Non-conservative energy (4.37, Fig. 4.17)", "energy [J]");
      if (c.total) p.series.push_back(series("E", "E"));
      p.series.push_back(series("E_nc", "E_nc"));
      p.series.push_back(series("E_stored", "E_c - E_c(0) (stored)", true));
      p.hlines = {0.0};
      panels.push_back(std::move(p));
    }
    if (c.two_sided) {
      plot::Panel p = panel("Two-sided observer (4.41, Fig. 4.18)", "energy [J]");
      p.series = {series("W_m", "W_m = E_in^s(t-d) - E_out^m"), series("W_s", "W_s = E_in^m(t-d) - E_out^s"),
                  series("E_out_m", "E_out^m", true), series("E_out_s", "E_out^s", true)};
      p.hlines = {0.0};
      panels.push_back(std::move(p));
    }
    if (c.two_state) {
      plot::Panel p = panel("Two-state logic (Fig. 4.21): profile 0 = H, 1 = L", "[-]");
      p.series = {series("profile", "profile L")};
      plot::Series contact = series("contact", "in contact (x 0.9)", true);
      for (double& y : contact.y) y *= 0.9;
      p.series.push_back(std::move(contact));
      if (s.has("active")) {
        plot::Series act = series("active", "active, 4.32 (x 0.8)", true);
        for (double& y : act.y) y *= 0.8;
        p.series.push_back(std::move(act));
      }
      panels.push_back(std::move(p));
    }
    if (r.momentum.ran) {
      plot::Panel p = panel("External force: logged and momentum observer (6.5)", "force [N]");
      p.series = {series("f_e_hat", "f_e estimated")};
      plot::Series fe;
      fe.label = "f_e logged";
      fe.dashed = true;
      for (std::size_t i : idx) {
        fe.x.push_back(log.t[i]);
        fe.y.push_back(log.f_e[i]);
      }
      p.series.push_back(std::move(fe));
      panels.push_back(std::move(p));
    }
    {  // the logged positions and the tracking error against the delayed master position
      plot::Panel p = panel("Positions (logged)", "position [m]");
      plot::Series xm{"x_m master", {}, {}, false, false, -1, 1.5}, xs{"x_s slave", {}, {}, false, false, -1, 1.5};
      plot::Panel e = panel(fmt::format("Tracking error x_s(t) - x_m(t - d), d = {} s ({} samples)",
                                        plot::format_number(c.delay), r.delay_samples),
                            "tracking error [m]");
      plot::Series es{"x_s(t) - x_m(t - d)", {}, {}, false, false, -1, 1.5};
      const std::size_t lag = r.delay_samples;
      for (std::size_t i : idx) {
        if (i >= log.t.size() || i >= log.x_m.size() || i >= log.x_s.size()) continue;
        xm.x.push_back(log.t[i]), xm.y.push_back(log.x_m[i]);
        xs.x.push_back(log.t[i]), xs.y.push_back(log.x_s[i]);
        if (i >= lag) es.x.push_back(log.t[i]), es.y.push_back(log.x_s[i] - log.x_m[i - lag]);
      }
      p.series = {xm, xs};
      e.series = {es};
      e.hlines = {0.0};
      panels.insert(panels.begin(), {p, e});
    }
    plot::Figure f;
    f.title = fmt::format("replay of {}: {}", log_file,
                          r.network_active ? "verdict: the network was ACTIVE" : "verdict: passive throughout");
    f.panels = std::move(panels);
    f.panel_height_px = 300;
    plot::save(f, plot_file);
  }
};

}  // namespace

void register_replay_commands(CLI::App& root, Registry& reg) {
  auto cmd = std::make_shared<ReplayCmd>();
  CLI::App* a = root.add_subcommand(
      "replay", "Run the passivity observers, the two-state logic and the force observer offline on a teleoperation log");
  cmd->app = a;
  a->footer(
      "The log is a CSV file with one row per controller sample: time [s], master position x_m [m], velocity\n"
      "v_m [m/s], operator force f_h [N], slave position x_s [m], velocity v_s [m/s], environment force f_e\n"
      "[N] and optionally the slave force command u_s [N]. The time step must be regular (--time-tolerance).\n"
      "Sign convention (Fig. 4.14): power entering the network is f_h v_m at the master, -f_e v_s at the slave.\n"
      "Observers (the runtime classes of lib/control): total energy E = E^m + E^s (4.32) at both ports at once\n"
      "(the audit value) and as the slave sees it online, E_obs = E^m(t - d) + E^s(t); the non-conservative\n"
      "energy E_nc (4.33)-(4.37) with the desired masses and stiffnesses --mm --km --ms --ks; the two-sided\n"
      "observer W_m, W_s (4.38)-(4.41) with the delay d; the trends of 4.4.1 (leaky peak, --trend-tau) with\n"
      "threshold Ebar (--energy-threshold). The two-state logic (Fig. 4.21, TwoStateImpedance) runs open loop\n"
      "on the trend of --switch-on: it reports the switches the slave would have made; on a log recorded with\n"
      "the logic online and the same parameters it reproduces them sample for sample. Contact: f_e >\n"
      "--contact-force, held --contact-release s. With --slave-mass (and --slave-damping) and a u_s column the\n"
      "momentum observer (6.5) estimates f_e from m_hat v_s' + b_hat v_s = u_s - f_e and is compared to f_e.\n"
      "--tuning takes sample_time, design_delay (as d), kp, master mm/km, profile --profile ms/ks and the\n"
      "switching parameters from a tuning file; explicit flags override it. Without either, d = 0.\n"
      "Outputs: the summary (or --json: detectors, active intervals, switches, momentum figures) on stdout,\n"
      "-o the per-sample series, --plot the energy flows (Fig. 4.15-4.18). Exit 0, also when the network was\n"
      "active, unless --fail-on-active: then exit 4 if E < -E0 (4.32) at any sample.\n"
      "Examples:\n"
      "  teletune replay --log data/replay/teleop_log.csv --tuning data/replay/tuning.json --plot replay.png\n"
      "  teletune replay --log run.csv --x-m xm --v-m vm --f-h fh --x-s xs --v-s vs --f-e fe --u-s fs \\\n"
      "      --delay 0.2 --sample-time 0.004 --slave-mass 1.2 --slave-damping 2.6 --json -o series.csv");
  a->add_option("--log", cmd->log_file, "Logged run: CSV with a header row, or MATLAB .mat (see README)")->required();
  a->add_option("--time", cmd->col_t, "Time column [s] (default 'time', else 't')");
  add_nan_option(a, cmd->nan);
  a->add_option("--x-m", cmd->col_xm, "Master position column [m] (default x_m)");
  a->add_option("--v-m", cmd->col_vm, "Master velocity column [m/s] (default v_m)");
  a->add_option("--f-h", cmd->col_fh, "Operator force column [N] (default f_h)");
  a->add_option("--x-s", cmd->col_xs, "Slave position column [m] (default x_s)");
  a->add_option("--v-s", cmd->col_vs, "Slave velocity column [m/s] (default v_s)");
  a->add_option("--f-e", cmd->col_fe, "Environment force column [N] (default f_e)");
  a->add_option("--u-s", cmd->col_us, "Slave force command column [N] for the momentum observer (default u_s)");
  a->add_option("--tuning", cmd->tuning_in, "Tuning file: sample_time, design_delay, kp, master, profiles, switching");
  add_unchecked_option(a, cmd->unchecked);
  a->add_option("--profile", cmd->profile, "Slave profile of the tuning file for E_nc: H or L (default L)");
  a->add_option("--sample-time", cmd->sample_time,
                "Controller sample time T [s] (default: from the time column); must agree with it");
  a->add_option("--time-tolerance", cmd->time_tolerance,
                "Allowed relative deviation of a time step from the median step (default 0.01)");
  a->add_option("--delay", cmd->delay, "One-way delay d [s] (default: design_delay of --tuning, else 0)");
  a->add_option("--kp", cmd->kp, "Position scaling kp [-] (default 1)");
  a->add_option("--e0", cmd->E0, "Initial energy storage E0 of (4.32) [J] (default 0)");
  a->add_flag("--trapezoidal", cmd->trapezoidal, "(4.32) by the trapezoidal rule (default: rectangular sum, as online)");
  a->add_option("--mm", cmd->mm, "Master desired mass mbar_m [kg] (E_nc; default 1)");
  a->add_option("--km", cmd->km, "Master desired stiffness kbar_m [N/m] (E_nc; default 0)");
  a->add_option("--ms", cmd->ms, "Slave desired mass mbar_s [kg] (E_nc; default 1)");
  a->add_option("--ks", cmd->ks, "Slave desired stiffness kbar_s [N/m] (E_nc; default 0)");
  a->add_option("--observers", cmd->observers, "Comma list of total, nc, two_sided (default all)");
  a->add_option("--trend-tau", cmd->trend_tau, "Time constant of the energy trends' leaky peak [s] (default 1)");
  a->add_option("--energy-threshold", cmd->energy_threshold,
                "Ebar [J]: trend detection and H -> L threshold (default 0.05)");
  a->add_option("--recover-fraction", cmd->recover_fraction,
                "L -> H once trend >= -fraction Ebar [-] (default 0.5)");
  a->add_option("--dwell", cmd->dwell, "Minimum time between switches [s] (default 0.2)");
  a->add_option("--switch-on", cmd->switch_on,
                "Trend driving the two-state logic: slave (E_obs, as deployed), total (E), nc (E_nc); default slave");
  a->add_option("--contact-force", cmd->contact_force, "In contact while f_e > this [N] (default 0.5)");
  a->add_option("--contact-release", cmd->contact_release,
                "... and until f_e stayed below it this long [s] (default 1)");
  a->add_flag("--no-contact-rule", cmd->no_contact_rule, "Switch on the trend alone (no contact condition)");
  a->add_flag("--no-two-state", cmd->no_two_state, "Do not run the two-state logic");
  a->add_option("--slave-mass", cmd->slave_mass, "Slave mass estimate m_hat [kg]: runs the momentum observer");
  a->add_option("--slave-damping", cmd->slave_damping, "Slave damping estimate b_hat [N s/m] (default 0)");
  a->add_option("--momentum-gain", cmd->momentum_gain, "Momentum observer gain k [1/s] (default 50; k T < 2)");
  add_out_option(a, cmd->out_file, "Write the per-sample series (CSV)", "--output");
  a->add_option("--plot", cmd->plot_file, "Plot the energy flows (PNG, SVG or PDF)");
  a->add_flag("--json", cmd->json, "Summary, detectors, intervals and switches as JSON on stdout");
  a->add_flag("--fail-on-active", cmd->fail_on_active, "Exit 4 if the passivity definition (4.32) is violated");
  reg.push_back({a, [cmd] { return cmd->run(); }});
}

}  // namespace teletune::cli
