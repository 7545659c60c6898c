#pragma once
// The tuning file read into typed structs (format in tuning_file.hpp; units SI).
// load_tuning() applies every check of `teletune check-config`: unknown or missing keys, wrong
// types, out-of-range values and an actuator section whose dead time is not in controller samples
// are InputErrors naming the file and the JSON path (exit 3); a file whose profile L is not
// absolutely stable from w = 0 at d + T is refused with an UnstableTuningError (exit 4; the check
// is check_stability() of stability_check.hpp, the same function check-config runs).
#include <optional>
#include <string>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/control/variable_impedance.hpp"
#include "teletune/control_io/stability_check.hpp"
#include "teletune/core/json.hpp"

namespace teletune::tuning_file {

struct MasterImpedance {
  double mm = 1.0;  ///< mbar_m [kg]
  double bm = 4.0;  ///< bbar_m [N s/m]
  double km = 0.0;  ///< kbar_m [N/m]
};

struct SlaveProfile {
  double ms = 1.0;     ///< mbar_s [kg]
  double bs = 10.0;    ///< bbar_s [N s/m]
  double ks = 20.0;    ///< kbar_s [N/m]
  double scale = 1.0;  ///< factor applied to profile L's impedance (1 for L itself) [-]
  control::ImpedanceProfile profile() const { return {ms, bs, ks}; }
};

/// Two-state switching of Fig. 4.21 (see control::TwoStateImpedanceConfig).
struct SwitchingParams {
  double energy_threshold = 0.05;  ///< Ebar [J]
  double recover_fraction = 0.5;   ///< L -> H once trend >= -recover_fraction Ebar [-]
  double dwell = 0.2;              ///< minimum time between switches [s]
};

/// Continuous adaptation (see control::ContinuousAdaptationConfig).
struct AdaptationParams {
  double e_dead = 0.01;    ///< active energy ignored [J]
  double e_span = 0.1;     ///< active energy above e_dead that selects L fully [J]
  double tau_to_l = 0.02;  ///< [s]
  double tau_to_h = 1.0;   ///< [s]
};

/// One joint's actuator input-filter model (section "actuator", written by identify actuator).
/// The dead time is identified in samples of the log (at log_sample_time) and stored converted to
/// controller samples at Tuning::sample_time: readers (predictive SMC, the simulated plant) use
/// delay_samples or dead_time, never log_delay_samples.
struct ActuatorJoint {
  int joint = 1;
  int delay_samples = 0;         ///< dead time in controller samples at Tuning::sample_time (JSON dead_time_samples)
  double dead_time = 0.0;        ///< the same in seconds, delay_samples x sample_time [s] (JSON dead_time_s)
  int log_delay_samples = 0;     ///< as identified, in log samples (JSON log_dead_time_samples)
  double log_sample_time = 0.0;  ///< sample time of the identification log [s] (section's log_sample_time); 0 = unknown
  std::string model;               ///< "first_order", "second_order" or "fir"
  std::vector<double> numerator;   ///< continuous models: descending powers of s
  std::vector<double> denominator; ///< monic, descending powers of s
  std::vector<double> taps;        ///< FIR taps (model "fir")
};

/// One joint's friction models (section "friction", written by identify friction).
struct FrictionJoint {
  int joint = 1;
  control::FrictionModel model;       ///< (B.4) with smoothing (B.7)
  control::FrictionModel simplified;  ///< (6.13): kappa, tau_c per side (tau_s = tau_c, alpha = eta = 0)
  double qd_threshold_simple = 0.001; ///< (6.13) threshold [rad/s]
  /// Frictional memory ("velocity_lag": {"time_constant"}): the lag T_L [s] of the velocity that
  /// drives `model` at run time (control::FrictionCompensator); 0 = none.
  double memory_time = 0.0;
  /// Position-driven LuGre ("lugre": {"sigma0", "sigma1"}) on `model` (control::PositionLugre):
  /// bristle stiffness [N m/rad] and damping [N m s/rad]; 0 = none.
  double lugre_sigma0 = 0.0, lugre_sigma1 = 0.0;
  /// What the runtime feed-forward runs ("runtime_model"): "static_b4" (`model`), "simplified_613"
  /// (`simplified`), "frictional_memory" (`model` through the lag), "lugre" or "lugre_joint"
  /// (`model` with the LuGre bristles; the names of identify friction's selection). Absent in the
  /// file: frictional_memory with a velocity_lag, else static_b4.
  std::string runtime_model = "static_b4";
  std::vector<std::string> not_identified;  ///< parameters the log could not identify
};

/// A message of the loader: a deprecated key read as its new name's alias, or a stability report
/// (profile H not absolutely stable at d + T, as designed; profile L loaded unchecked).
struct LoadNote {
  enum class Kind { kDeprecatedKey, kStability };
  Kind kind = Kind::kDeprecatedKey;
  std::string message;  ///< names the file and the JSON path or profile
};

struct Tuning {
  double sample_time = 0.004;  ///< controller sample time T [s]
  double design_delay = 0.1;   ///< one-way delay the profiles were tuned for [s]
  double kp = 1.0, kf = 0.3;   ///< scalings [-]
  MasterImpedance master;
  SlaveProfile L, H;           ///< profiles L (stable) and H (transparent)
  SwitchingParams switching;
  AdaptationParams adaptation;
  std::vector<ActuatorJoint> actuator;  ///< empty if the file has no "actuator" section
  std::vector<FrictionJoint> friction;  ///< empty if no "friction" section
  Json smc;                    ///< raw "smc" section (typed by the controller factory), null if absent
  Json provenance;             ///< as written
  /// Filled by the loader (not written back). The stability verdict at d + T of both profiles
  /// (check_stability(); L is the gate, H is only reported), and messages for the caller to show,
  /// since the library never prints.
  std::optional<StabilityCheck> stability;
  std::vector<LoadNote> notes;
};

/// How a tuning file is loaded.
struct LoadOptions {
  /// Refuse (UnstableTuningError, exit 4) a file whose profile L is not absolutely stable from
  /// w = 0 at d + T (check_stability()). Default true: a loaded file is one that may run on a robot.
  /// false is for analysis that never runs the controllers on hardware (plotting a rejected design,
  /// `check-config` itself, which reports the verdict): the file then loads, and when L fails the
  /// check `notes` says "... loaded unchecked (LoadOptions::check_stability = false)". Schema
  /// errors (exit 3) are raised either way.
  bool check_stability = true;
};

/// Reads and validates a tuning file. InputError (exit 3) naming file and JSON path on any schema
/// problem; UnstableTuningError (exit 4) naming the profile and the check when L is unstable.
Tuning load_tuning(const std::string& path, const LoadOptions& opt = {});
/// Same, from a parsed document; `file` names it in errors.
Tuning tuning_from_json(const Json& doc, const std::string& file, const LoadOptions& opt = {});

/// Largest distance of n T_log / T from a whole number accepted as one [controller samples].
inline constexpr double kDeadTimeTolerance = 1e-3;
/// Sample times closer than this (relative) are the same clock [-].
inline constexpr double kSampleTimeRelTolerance = 1e-6;

/// A dead time of `log_samples` samples at the log's sample time, in controller samples at T.
struct DeadTimeConversion {
  bool ok = false;          ///< exact within kDeadTimeTolerance
  double exact = 0.0;       ///< log_samples x log_sample_time / sample_time [controller samples]
  int samples = 0;          ///< round(exact) (valid when ok)
  double seconds = 0.0;     ///< samples x sample_time when ok, else log_samples x log_sample_time [s]
  std::string message;      ///< why not, when !ok ("is 1.5 controller samples at T = 0.002 s, not a whole number ...")
};
/// log_samples >= 0, both sample times > 0.
DeadTimeConversion convert_dead_time(int log_samples, double log_sample_time, double sample_time);
/// The document for a Tuning (format, version, all sections; provenance as stored in `t`).
Json tuning_to_json(const Tuning& t);

}  // namespace teletune::tuning_file
