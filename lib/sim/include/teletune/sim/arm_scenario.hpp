#pragma once
// N-DOF arm scenario files for `teletune simulate` (the arm's dynamics from orocos-kdl, kdl_arm.hpp).
// Every key is optional except "arm" and "reference"; unknown keys are rejected with the JSON
// path; paths are relative to the scenario file; units SI (rad or m per joint type).
//
// {
//   "format": "teletune-arm-scenario", "version": 1,        (format required: it selects this kind)
//   "name": "...", "description": "...",
//   "arm": "../arms/arm7.json",                               the real arm (teletune-arm model file)
//   "model": {"file": "...", "inertial_scale": 1,             what the controller knows (default: the
//             "nonlinear_scale": 1},                          arm itself). inertial_scale multiplies
//                                                              masses and inertias (B, C, g all scale);
//                                                              nonlinear_scale multiplies only
//                                                              n = C qd + g, B exact (0.8 = thesis
//                                                              5.5's n_hat = 0.8 n)
//   "duration": 5, "sample_time": 0.004, "substeps": 10,      [s], [s], RK4 steps per sample
//   "controller": {"kind": "computed_torque|joint_smc|joint_impedance",  (joint_impedance: v = v^eq, no SMC)
//                  "kp": 400, "kd": 40,                       computed torque [1/s^2], [1/s]
//                  "Bbar": 1, "Cbar": 10, "gbar": 25,         joint SMC desired impedance (5.4)
//                  "K": 20, "phi": 0.05, "switching": "sign|saturation|sigmoid|super_twisting",
//                  "k1": 20, "k2": 50,                        super-twisting gains (3.59) per joint
//                  "integral_sliding": true,                  ISMC: Sigma = sigma - sigma(t0)
//                  "compensate_friction": true, "torque_limit": null},
//   "reference": {"shape": "sine", "center": [..], "amplitude": [..], "frequency": 0.5 [Hz]}
//              | {"shape": "quintic", "from": [..], "to": [..], "duration": 2 [s]},
//   "q0": [..], "qd0": [..],                                  initial state (default: the reference)
//   "verdict": {"max_error": null}                            unstable when max |q_ref - q| exceeds it
// }
#include <functional>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "teletune/core/json.hpp"
#include "teletune/sim/experiments.hpp"
#include "teletune/sim/kdl_arm.hpp"

namespace teletune::sim {

inline constexpr const char* kArmScenarioFormat = "teletune-arm-scenario";

struct ArmScenario {
  std::string name = "arm", description, file;
  ArmModel plant, model;
  std::string plant_file, model_file;
  double inertial_scale = 1.0;
  double nonlinear_scale = 1.0;  ///< n_hat = nonlinear_scale n, B exact (options.model_nonlinear_scale)
  ArmSimOptions options;
  std::string reference_shape = "sine";
  Eigen::VectorXd center, amplitude;  ///< sine
  double frequency = 0.5;             ///< sine [Hz]
  Eigen::VectorXd from, to;           ///< quintic
  double move_duration = 2.0;         ///< quintic [s]
  double max_error = std::numeric_limits<double>::infinity();  ///< verdict bound [rad | m]
};

/// True if the document is an arm scenario (its "format" says so).
bool is_arm_scenario(const Json& doc);
/// Parses an arm scenario (loading the arm model files); InputError with file and JSON path.
ArmScenario arm_scenario_from_json(const Json& doc, const std::string& file);
/// Returns the arm model at a path (the scenario's "arm"/"model.file" resolved against `file`,
/// lexically normalised); std::out_of_range when it has none.
using ArmModelLoader = std::function<ArmModel(const std::string& path)>;
/// The same with the model files from `load` instead of the file system (the built-in arm-7dof
/// runs data/scenarios/arm7_smc.json compiled into the library); empty `load`: the file system.
ArmScenario arm_scenario_from_json(const Json& doc, const std::string& file, const ArmModelLoader& load);
/// Runs it: one run "arm" with the trace, metrics (rms_error, max_error, max_torque,
/// saturated_steps, diverged) and the verdict, and default plots (joint errors, torques).
ExperimentResult run_arm_scenario(const ArmScenario& s, double duration_scale = 1.0);

}  // namespace teletune::sim
