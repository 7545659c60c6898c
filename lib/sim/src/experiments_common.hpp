#pragma once
// Private helpers shared by the built-in reproductions (experiment_*.cpp) and the renderer
// (experiments_render.cpp). Not installed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "teletune/sim/experiments.hpp"

namespace teletune::sim::detail {

namespace tc = teletune::control;

/// printf-style formatting of one number.
std::string fmt(const char* f, double v);
/// 4 significant digits, "inf" for a non-finite value (results).
std::string g4(double v);
/// Up to 6 significant digits, no float noise (0.104, not 0.10400000000000001): parameters.
std::string num(double v);

// --- trace helpers
std::size_t first_at(const std::vector<double>& t, double t0);
double rms_window(const Trace& tr, const std::vector<double>& y, double t0, double t1);
double std_window(const Trace& tr, const std::vector<double>& y, double t0, double t1);
double max_abs_window(const Trace& tr, const std::vector<double>& y, double t0, double t1);
std::vector<double> diff(const std::vector<double>& a, const std::vector<double>& b);

/// One closed-loop run of simulate_teleop as a Run.
Run teleop_run(const std::string& name, const TeleopScenario& s, bool must_be_stable = true);
/// Sets the experiment's verdict from its runs.
void finish(ExperimentResult& e);

/// Table 3.1 master: real b = 2, m = 1; estimated b = 2.6, m = 1.2; desired 1, 4, 4.
DeviceSpec table31_device();
TeleopScenario master_alone(const ExperimentOptions& o, double duration);
/// The wall-contact world of Fig. 4.3 (also the base of the variable-impedance scenario).
TeleopScenario wall_contact_scenario(const ExperimentOptions& o);

// --- the built-in experiments, one file each
ExperimentResult chattering(const ExperimentOptions& o);
ExperimentResult ismc(const ExperimentOptions& o);
ExperimentResult smpc(const ExperimentOptions& o);
ExperimentResult wall_contact(const ExperimentOptions& o);
ExperimentResult variable_impedance(const ExperimentOptions& o);
ExperimentResult predictive(const ExperimentOptions& o);
ExperimentResult arm_2dof(const ExperimentOptions& o);
ExperimentResult arm_7dof(const ExperimentOptions& o);
ExperimentResult differentiators(const ExperimentOptions& o);
ExperimentResult stability_analysis(const ExperimentOptions& o);
ExperimentResult transparency(const ExperimentOptions& o);

}  // namespace teletune::sim::detail
