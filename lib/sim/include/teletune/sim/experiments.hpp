#pragma once
// Built-in reproduction scenarios: each reproduces one simulation of the thesis with the runtime
// controllers, and reports our figures beside the thesis's (or beside its figure's claim).
//   chattering          3.6, Tables 3.2-3.3 (+ plain sign SMC at T = 4 ms)
//   ismc                3.7, Fig. 3.20-3.21
//   smpc                3.8, Fig. 3.23-3.24
//   wall-contact        4.2.1, Fig. 4.3
//   variable-impedance  4.5, Fig. 4.20-4.23
//   predictive-smc      5.6, Fig. 5.11, 5.13
//   arm-2dof            5.4, Fig. 5.5-5.7
//   arm-7dof            5.5, Fig. 5.9-5.10 (data/scenarios/arm7_smc.json, compiled in)
//   differentiators     App. A.4, Table A.2
//   stability-analysis  4.2.1-4.2.3, Fig. 4.6-4.10, (4.23)-(4.24) (network analysis, no simulation)
//   transparency        4.3, Fig. 4.12-4.13, (4.25)-(4.31) (tune's profiles L and H; network analysis)
// A teleoperation scenario file runs as a one-run experiment (run_scenario()).
#include <limits>
#include <string>
#include <vector>

#include "teletune/core/json.hpp"
#include "teletune/sim/teleop.hpp"
#include "teletune/sim/trace.hpp"

namespace teletune::sim {

/// One simulated run of an experiment.
struct Run {
  std::string name;
  Trace trace;
  Json metrics = Json::object();
  Verdict verdict = Verdict::kStable;
  std::string verdict_reason;
  bool must_be_stable = true;  ///< counts in the experiment's verdict (false: shown to fail)
  double verdict_time = std::numeric_limits<double>::infinity();  ///< when a bound was left [s]
};

/// One row of the thesis-versus-ours table.
struct Comparison {
  std::string quantity;
  std::string thesis;  ///< the thesis's number, or its figure's claim
  std::string ours;
  std::string note;
};

/// A qualitative claim of the thesis and whether our runs reproduce it.
struct Claim {
  std::string text;
  bool holds = false;
  std::string evidence;
};

struct SeriesSpec {
  std::size_t run = 0;
  std::string y, label;
  std::string x = "t";
  bool dashed = false;
};
struct PlotSpec {
  std::string title, xlabel = "t [s]", ylabel;
  std::vector<SeriesSpec> series;
  std::vector<double> hlines;
};

struct ExperimentResult {
  std::string name, title, reference;
  std::string setup;  ///< parameters chosen (gains the thesis does not give), one paragraph
  std::string deviations;  ///< where and why ours differs from the thesis, one paragraph
  std::vector<Run> runs;
  std::vector<Comparison> table;
  std::vector<Claim> claims;
  std::vector<PlotSpec> plots;
  Verdict verdict = Verdict::kStable;  ///< unstable if a run with must_be_stable is unstable
  std::string verdict_reason;
};

struct ExperimentOptions {
  double duration_scale = 1.0;  ///< multiplies each run's duration (short test runs), in (0, 1]
  int substeps = 10;            ///< RK4 steps per controller sample
  /// Robustness maps, gain grids and random sweeps of the experiments that have them (the report
  /// runs them; quick checks and unit tests may turn them off).
  bool sweeps = true;
};

struct BuiltinInfo {
  std::string name, reference, summary;
};
const std::vector<BuiltinInfo>& builtin_experiments();
bool is_builtin(const std::string& name);
/// Runs a built-in experiment; std::invalid_argument if the name is unknown.
ExperimentResult run_builtin(const std::string& name, const ExperimentOptions& opt = {});

/// Static equilibrium of the 5.4.1 arm without SMC (arm-2dof's run no_smc): the real Table 5.1 arm
/// at rest under the torque of the impedance law (Mbar = I, Kbar = 4 I to x* = [2, -2]) computed
/// with the estimated model, i.e. the root of the static balance
///   r(q) = B_c(q) J(q)^-1 Mbar^-1 Kbar (x* - T(q)) + g_est(q) - g_real(q) = 0,
/// solved by Newton (central-difference Jacobian) from q0. B_c is the estimated inertia, with the
/// printed (5.31) (2,1) entry m2 (I2^2 + a1 l2 cos q2) + I2 when `printed_b21_typo`.
struct ArmEquilibrium {
  double q1 = 0, q2 = 0;  ///< joint angles [rad]
  double x = 0, y = 0;    ///< end-effector position [m]
  double residual = 0;    ///< |r(q)| at the root [N m]
  int iterations = 0;
  bool converged = false;
};
ArmEquilibrium arm2dof_static_equilibrium(bool printed_b21_typo = false, double q1_0 = -0.5, double q2_0 = 1.0);
/// [x, y, q1, q2] after `duration` seconds of arm-2dof's run no_smc (any duration > 0). The static
/// balance has several roots; Newton from this state finds the one the run approaches.
std::vector<double> arm2dof_no_smc_pose(double duration);

/// A scenario as a one-run experiment (default plots of positions, forces, energy, profile).
ExperimentResult run_scenario(const TeleopScenario& s);

/// Metrics of a teleoperation run as JSON (SI units, inf as null).
Json metrics_json(const TeleopMetrics& m);
/// The whole result as JSON (runs' metrics and verdicts, table, claims; no traces).
Json experiment_json(const ExperimentResult& r);
/// The result as a Markdown section (for reports/reproduction.md); `figure` is a relative path
/// to the plot, empty for none.
std::string experiment_markdown(const ExperimentResult& r, const std::string& figure);

}  // namespace teletune::sim
