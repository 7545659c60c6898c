// teletune simulate: closed-loop simulation of a teleoperation scenario (lib/sim).
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "commands.hpp"
#include "system_options.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/json.hpp"
#include "teletune/plot/plot.hpp"
#include "teletune/sim/arm_scenario.hpp"
#include "teletune/sim/experiments.hpp"
#include "teletune/sim/scenario.hpp"

namespace teletune::cli {
namespace {

// The --plot figure of a simulation: one panel per PlotSpec whose y label names the quantity and
// its unit, the wall labelled, a tracking-error panel (x_s - kp x_m,d: the slave's error against
// its delayed set-point, when the trace has it), the verdict in the title. Multi-joint arm results
// (series "joint 1", "joint 2", ...) become a grid: one column per joint, one row per quantity.
plot::Figure simulation_figure(const sim::ExperimentResult& r, double kp) {
  using plot::format_number;
  auto ylabel_of = [](const sim::PlotSpec& p) {
    if (p.ylabel.find('[') != std::string::npos) return p.ylabel;  // already "quantity [unit]"
    std::string q = p.title;
    if (const auto k = q.find(" ("); k != std::string::npos) q = q.substr(0, k);
    return fmt::format("{} [{}]", q, p.ylabel);
  };
  auto series_of = [&](const sim::SeriesSpec& s, plot::Series& ser) {
    const auto& tr = r.runs.at(s.run).trace;
    if (!tr.has(s.x) || !tr.has(s.y)) return false;
    ser.label = s.label;
    ser.x = tr[s.x];
    ser.y = tr[s.y];
    ser.dashed = s.dashed;
    ser.width = 1.5;
    return true;
  };
  auto is_wall_panel = [](const sim::PlotSpec& p) {
    for (const auto& s : p.series)
      if (s.y == "xs") return true;
    return false;
  };
  // Joints: every series of every panel labelled "joint N" with N = 1..J.
  std::size_t joints = 0;
  bool per_joint = !r.plots.empty();
  for (const auto& p : r.plots) {
    if (p.series.size() < 2) per_joint = false;
    for (std::size_t i = 0; i < p.series.size(); ++i)
      if (p.series[i].label != fmt::format("joint {}", i + 1)) per_joint = false;
    joints = std::max(joints, p.series.size());
  }
  plot::Figure f;
  f.title = fmt::format("verdict {}{}: {}", sim::to_string(r.verdict),
                        r.verdict_reason.empty() ? std::string() : " (" + r.verdict_reason + ")", r.title);
  f.panel_height_px = 330;
  if (per_joint) {  // one row (or more, four joints a row) per quantity
    const std::size_t cols = std::min<std::size_t>(joints, 4), rows = (joints + cols - 1) / cols;
    f.columns = static_cast<int>(cols);
    f.width_px = static_cast<int>(cols) * 480;
    for (const auto& p : r.plots)
      for (std::size_t j = 0; j < rows * cols; ++j) {
        plot::Panel panel;
        if (j >= joints) {
          panel.blank = true;
          f.panels.push_back(std::move(panel));
          continue;
        }
        panel.title = fmt::format("joint {}: {}", j + 1, p.title);
        panel.xlabel = p.xlabel;
        panel.ylabel = ylabel_of(p);
        panel.hlines = p.hlines;
        panel.legend = plot::LegendPosition::kNone;  // the panel title names the joint
        plot::Series ser;
        if (j < p.series.size() && series_of(p.series[j], ser)) panel.series.push_back(std::move(ser));
        f.panels.push_back(std::move(panel));
      }
    return f;
  }
  for (const auto& p : r.plots) {
    plot::Panel panel;
    panel.title = p.title;
    panel.xlabel = p.xlabel;
    panel.ylabel = ylabel_of(p);
    panel.hlines = p.hlines;
    if (is_wall_panel(p))
      for (double h : p.hlines) panel.hline_labels.push_back(fmt::format("wall at x = {} m", format_number(h)));
    for (const auto& s : p.series) {
      plot::Series ser;
      if (series_of(s, ser)) panel.series.push_back(std::move(ser));
    }
    f.panels.push_back(std::move(panel));
  }
  // Tracking error of each run with a slave: x_s - kp x_m,d (what tracking_rms measures), or
  // x_s - x_m without the delayed set-point channel.
  plot::Panel err;
  err.title = "tracking error";
  err.xlabel = "t [s]";
  err.title = fmt::format("tracking error, kp = {}", format_number(kp));
  err.ylabel = "x_s - kp x_m,d [m]";
  err.hlines = {0.0};
  for (const auto& run : r.runs) {
    const auto& tr = run.trace;
    if (!tr.has("t") || !tr.has("xs") || !(tr.has("xm_d") || tr.has("xm"))) continue;
    const auto& t = tr["t"];
    const auto& xs = tr["xs"];
    const auto& xm = tr.has("xm_d") ? tr["xm_d"] : tr["xm"];
    plot::Series s{r.runs.size() > 1 ? run.name : std::string("x_s - kp x_m,d"), t, {}, false, false, -1, 1.5};
    for (std::size_t i = 0; i < t.size() && i < xs.size() && i < xm.size(); ++i) s.y.push_back(xs[i] - kp * xm[i]);
    err.series.push_back(std::move(s));
  }
  if (!err.series.empty()) f.panels.push_back(std::move(err));
  return f;
}

struct SimulateCmd {
  std::string scenario, tuning_file, trace_file, plot_file, profile, dump_file;  // profile "": L, mode kept
  std::string markdown_figure;
  bool list = false, json = false, markdown = false, unchecked = false;
  double duration_scale = 1.0;
  int substeps = 0;  // 0: the scenario file's own (10 for a built-in)
  double kp = 1;     // the channel's position scaling (a scenario file's), for the tracking-error panel

  int run() {
    if (list) {
      for (const auto& b : sim::builtin_experiments()) fmt::print("{:<20} {:<22} {}\n", b.name, b.reference, b.summary);
      return 0;
    }
    if (scenario.empty()) throw UsageError("give a scenario file or a built-in name (see --list)");
    if (!profile.empty() && profile != "H" && profile != "L" && profile != "switching")
      throw UsageError("--profile: expected H, L or switching, got '" + profile + "'");
    if (profile == "switching" && tuning_file.empty())
      throw UsageError("--profile switching needs --tuning (the file's profiles H/L and switching section)");
    check_plot_extension(plot_file);
    std::vector<std::string> inputs;
    sim::ExperimentResult r;
    if (sim::is_builtin(scenario) && !std::ifstream(scenario).good()) {
      if (!tuning_file.empty())
        throw UsageError("--tuning applies to a scenario file (a built-in reproduces the thesis's own gains)");
      if (!dump_file.empty()) throw UsageError("--dump-scenario applies to a scenario file");
      sim::ExperimentOptions o;
      o.duration_scale = duration_scale;
      o.substeps = substeps > 0 ? substeps : 10;
      r = sim::run_builtin(scenario, o);
    } else {
      if (!std::ifstream(scenario).good())
        throw UsageError("'" + scenario + "' is neither a readable scenario file nor a built-in (see --list)");
      inputs.push_back(scenario);
      const Json doc = parse_json_file(scenario);
      if (sim::is_arm_scenario(doc)) {
        if (!tuning_file.empty()) throw UsageError("--tuning applies to teleoperation scenarios, not to an arm scenario");
        if (!dump_file.empty()) throw UsageError("--dump-scenario applies to teleoperation scenarios");
        sim::ArmScenario as = sim::arm_scenario_from_json(doc, scenario);
        as.options.substeps = substeps > 0 ? substeps : 10;
        inputs.push_back(as.plant_file);
        if (as.model_file != as.plant_file) inputs.push_back(as.model_file);
        r = sim::run_arm_scenario(as, duration_scale);
        return finish(r, inputs);
      }
      sim::TeleopScenario s = sim::scenario_from_json(doc, scenario);
      if (!tuning_file.empty()) {
        inputs.push_back(tuning_file);
        const bool switching = profile == "switching";
        sim::apply_tuning(s, load_tuning_input(tuning_file, unchecked, "simulate"), profile == "H" ? 'H' : 'L', tuning_file);
        // an explicit --profile chooses the run: "switching" the two-state variable impedance (4.5)
        // between the file's H and L (the scenario's observer settings), H or L the slave's impedance
        // fixed to that profile; without --profile the scenario's adaptation mode is kept
        if (!profile.empty())
          s.adaptation.mode = switching ? sim::AdaptationMode::kTwoState : sim::AdaptationMode::kFixed;
      }
      s.duration *= duration_scale;
      if (substeps > 0) s.substeps = substeps;
      try {
        sim::validate(s);
      } catch (const std::invalid_argument& e) {
        throw InputError(InputLocation(scenario), std::string("invalid scenario: ") + e.what());
      }
      if (!dump_file.empty()) write_file_atomically(dump_file, sim::scenario_to_json(s).dump(2) + "\n", inputs);
      kp = s.channel.kp;
      r = sim::run_scenario(s);
    }
    return finish(r, inputs);
  }

  int finish(const sim::ExperimentResult& r, const std::vector<std::string>& inputs) {
    if (!trace_file.empty()) {
      std::vector<std::pair<std::string, const sim::Trace*>> traces;
      for (const auto& run : r.runs) traces.emplace_back(run.name, &run.trace);
      write_file_atomically(trace_file, sim::trace_csv(traces), inputs);
    }
    if (!plot_file.empty()) {
      refuse_overwrite_of_inputs(plot_file, inputs, "--plot");
      plot::save(simulation_figure(r, kp), plot_file);
    }
    if (json) {
      std::cout << sim::experiment_json(r).dump(2) << "\n";
    } else if (markdown) {
      std::cout << sim::experiment_markdown(r, markdown_figure);
    } else {
      fmt::print("{} ({})\n", r.title, r.reference);
      for (const auto& run : r.runs)
        fmt::print("  run {:<24} {:<9} {}\n", run.name, sim::to_string(run.verdict), run.verdict_reason);
      if (!r.table.empty()) fmt::print("  {:<58} {:<34} {}\n", "quantity", "thesis", "ours");
      for (const auto& c : r.table) fmt::print("  {:<58} {:<34} {}\n", c.quantity, c.thesis, c.ours);
      for (const auto& c : r.claims)
        fmt::print("  claim {}: {} ({})\n", c.holds ? "reproduced" : "NOT reproduced", c.text, c.evidence);
      fmt::print("verdict: {} ({})\n", sim::to_string(r.verdict), r.verdict_reason);
    }
    return r.verdict == sim::Verdict::kUnstable ? static_cast<int>(ExitCode::kNegativeVerdict) : 0;
  }
};

}  // namespace

void register_simulate_commands(CLI::App& root, Registry& reg) {
  auto cmd = std::make_shared<SimulateCmd>();
  CLI::App* a = root.add_subcommand("simulate", "Closed-loop simulation of a teleoperation scenario or a thesis reproduction");
  a->footer(
      "SCENARIO is a JSON file (schema: docs/scenarios.md, examples in data/scenarios/) or a built-in name\n"
      "(--list). A file with \"format\": \"teletune-arm-scenario\" simulates an N-DOF serial arm whose\n"
      "dynamics come from orocos-kdl (model files: docs/arm-model.md, data/arms/), e.g. data/scenarios/arm7_smc.json.\n"
      "The plants are integrated by RK4 at sample_time/substeps; the runtime controllers of lib/control run\n"
      "every sample_time with zero-order hold. The verdict is 'unstable' (exit 4) when the run diverges (a\n"
      "non-finite state, a velocity or force beyond its bound: default 100 m/s, 1e6 N), keeps oscillating over\n"
      "the last window (detrended peak-to-peak > 2 mm, >= 6 reversals of swings > 1 mm in 4 s, not decaying),\n"
      "or oscillates in a sustained way anywhere at any frequency up to Nyquist (in some 1 s window, >= 2\n"
      "swings per quarter above 2 mm for xm/xs or 0.1 N for f_e and the wall force, not decaying; frequency\n"
      "and amplitude in the reason and the JSON metrics \"oscillation\"). 'drifted' (exit 0) is a position\n"
      "beyond 10 m with velocities and forces bounded all along (a slow drift, e.g. km = 0), not instability.\n"
      "A built-in's verdict covers the runs the thesis expects to be stable.\n"
      "Examples:\n"
      "  teletune simulate --list\n"
      "  teletune simulate wall-contact --json -o trace.csv --plot wall.png\n"
      "  teletune simulate data/scenarios/delay_contact.json --tuning tuning.json --profile L");
  a->add_option("scenario", cmd->scenario, "Scenario JSON file or built-in name");
  a->add_flag("--list", cmd->list, "List the built-in scenarios and exit");
  a->add_option("--tuning", cmd->tuning_file,
                "Tuning file (teletune tune): sample time, kp, kf, master impedance, profiles H/L, switching");
  add_unchecked_option(a, cmd->unchecked);
  a->add_option("--profile", cmd->profile,
                "With --tuning: the slave's profile fixed to L or H, or 'switching' (the two-state adaptation "
                "between them); without it the scenario's adaptation mode is kept, fixed at L");
  add_out_option(a, cmd->trace_file, "Write the trace CSV (one block of columns per run)", "--output");
  a->add_option("--plot", cmd->plot_file, "Plot the main traces (PNG, SVG or PDF)");
  a->add_flag("--json", cmd->json, "Write metrics, comparison and verdict as JSON on stdout");
  a->add_flag("--markdown", cmd->markdown, "Write the comparison as a Markdown section on stdout (report)");
  a->add_option("--markdown-figure", cmd->markdown_figure, "With --markdown: figure path to link in the section");
  a->add_option("--duration-scale", cmd->duration_scale, "Shorten every run by this factor in (0, 1] (quick checks)")
      ->check(CLI::Range(1e-3, 1.0));
  a->add_option("--substeps", cmd->substeps, "RK4 steps per controller sample (default: the scenario file's \"substeps\", 10 for a built-in)")->check(CLI::Range(1, 1000));
  a->add_option("--dump-scenario", cmd->dump_file, "Write the scenario as resolved (defaults filled in, tuning applied)");
  reg.push_back({a, [cmd] { return cmd->run(); }});
}

}  // namespace teletune::cli
