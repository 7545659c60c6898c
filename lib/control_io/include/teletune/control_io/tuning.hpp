#pragma once
// The tuning file read into typed structs (format in tuning_file.hpp; units SI).
// load_tuning() applies every check of `teletune check-config`'s schema stage: unknown or missing
// keys, wrong types and out-of-range values are InputErrors naming the file and the JSON path.
#include <optional>
#include <string>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/control/variable_impedance.hpp"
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
struct ActuatorJoint {
  int joint = 1;
  int delay_samples = 0;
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
  std::vector<std::string> not_identified;  ///< parameters the log could not identify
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
};

/// Reads and validates a tuning file. InputError (exit 3) naming file and JSON path on any problem.
Tuning load_tuning(const std::string& path);
/// Same, from a parsed document; `file` names it in errors.
Tuning tuning_from_json(const Json& doc, const std::string& file);
/// The document for a Tuning (format, version, all sections; provenance as stored in `t`).
Json tuning_to_json(const Tuning& t);

}  // namespace teletune::tuning_file
