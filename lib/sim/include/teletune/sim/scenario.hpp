#pragma once
// Teleoperation scenario files (JSON). Every key is optional except where noted; unknown keys
// are rejected with the JSON path. Units SI; a number that may be infinite is written null.
//
// {
//   "format": "teletune-scenario", "version": 1,           (optional, checked when present)
//   "name": "...", "description": "...",
//   "duration": 20, "sample_time": 0.004, "substeps": 10,  [s], [s], RK4 steps per sample
//   "metrics_window": [start, end|null],                    [s] window of RMS/std metrics
//   "master": DEVICE,
//   "slave": DEVICE | null,                                  null: the master device alone
//   "channel": {"delay": d0, "delay_amplitude": 0, "delay_frequency": 0, "kp": 1, "kf": 1},
//   "wall": {"position": 0.1, "stiffness": 6e5, "damping": 100, "unilateral": true,
//            "bounce_gap": 2e-4, "bounce_time": 1} | absent (no wall),
//   "operator": {"shape": "constant|step|sine|square", "amplitude": 0, "offset": 0,
//                "frequency": 0 [rad/s], "start": 0, "impedance": {"m": 0, "b": 0, "k": 0}},
//   "adaptation": {"mode": "fixed|two_state|continuous", "H": PROFILE, "L": PROFILE,
//                  "energy_threshold": 0.05, "recover_fraction": 0.5, "dwell": 0.2,
//                  "require_contact": true, "restore_requires_no_contact": true,
//                  "e_dead": 0.01, "e_span": 0.1, "tau_to_l": 0.02, "tau_to_h": 1,
//                  "trend_tau": 1, "contact_force": 0.5},
//   "verdict": {"position_bound": 10, "velocity_bound": 100, "force_bound": 1e6, "window": 4,
//               "oscillation_amplitude": 2e-3, "min_reversals": 6}
// }
// DEVICE = {"plant": {"m": 1, "b": 0}, "x0": 0, "v0": 0,
//           "controller": {"kind": "impedance|smc|sta|suboptimal|predictive_smc|smpc",
//               "estimate": {"m": m_hat, "b": b_hat}, "impedance": {"m": mbar, "b": bbar, "k": kbar},
//               "ismc": true, "integral_limit": null,
//               "switching": "sign|saturation|sigmoid", "K": 2, "phi": 0.01,      (smc, predictive, smpc)
//               "k1": 3, "k2": 10,                                                (sta)
//               "u_max": 20, "alpha_star": 0.5, "diff_order": 1, "diff_lipschitz": 0,  (suboptimal)
//               "delay_steps": 0,                                                 (predictive_smc)
//               "v_low": null, "v_high": null, "adaptive_reaching": true, "box_includes_smc": false},  (smpc)
//           "actuator": {"delay": 0, "bandwidth": null, "gain": 1, "force_limit": null},
//           "force_sensor_bandwidth": null}                                       (slave only)
// PROFILE = {"ms": 1, "bs": 20, "ks": 100}
// The slave's "impedance" is used by adaptation mode "fixed"; two_state/continuous use H and L.
#include <string>
#include <vector>

#include "teletune/control_io/tuning.hpp"
#include "teletune/core/json.hpp"
#include "teletune/sim/teleop.hpp"

namespace teletune::sim {

/// Parses a scenario document; InputError (exit 3) with file and JSON path on any problem,
/// including the range checks of validate().
TeleopScenario scenario_from_json(const Json& doc, const std::string& file);
/// Reads and parses a scenario file.
TeleopScenario load_scenario(const std::string& path);
/// The document of a scenario (round-trips through scenario_from_json).
Json scenario_to_json(const TeleopScenario& s);

/// Replaces the controllers' design by a tuning file's (`teletune tune` output): sample time,
/// kp, kf, master impedance {mm, bm, km}, profiles H and L, switching and adaptation
/// parameters. The world (plants, true delay, wall, operator) is kept. With adaptation mode
/// fixed the slave's impedance becomes profile `fixed_profile` ('H' or 'L'). When the file has
/// an "smc" section, each device it configures gets that sliding controller: sign, saturation
/// and sigmoid laws become kind smc (predictive_smc when "predictive" is set), super_twisting
/// sta, suboptimal suboptimal, with the section's estimate, ISMC flag, anti-windup and gains.
/// It also sets s.runtime: simulate_teleop then builds those controllers, the section's Levant
/// velocity differentiators and the slave's ImpedanceScheduler with the runtime factory
/// (tuning_file::build_controllers), as a robot loading the file does; the fields above describe
/// that design. `file` names the tuning file in errors from that section.
void apply_tuning(TeleopScenario& s, const tuning_file::Tuning& t, char fixed_profile = 'L',
                  const std::string& file = "tuning file");
/// Empty, or the scenario field (JSON-style name) that no longer matches the tuning file of
/// s.runtime (edited after apply_tuning). Empty when s.runtime is not set.
std::string runtime_mismatch(const TeleopScenario& s);

/// The devices of a scenario an identified model is put on.
enum class PlantDevice : int { kNone = 0, kMaster = 1, kSlave = 2, kBoth = 3 };
const char* to_string(PlantDevice d) noexcept;
/// "none", "master", "slave", "both"; false if unknown.
bool plant_device_from_string(const std::string& s, PlantDevice& d) noexcept;

/// Where the identified models of a tuning file go in the validation plant, and in which units
/// the friction was identified (the pipeline manifest's "device", "kind", "radius").
struct IdentifiedPlantMap {
  PlantDevice actuator = PlantDevice::kNone;
  PlantDevice friction = PlantDevice::kNone;
  FrictionKind friction_kind = FrictionKind::kRotary;
  double friction_radius = 0.0;  ///< transmission radius r [m] (rotary only)
};

/// Puts what a tuning file identified into the scenario's plant (not its controllers):
/// - actuator (first joint of the "actuator" section): the continuous model N(s)/D(s) as the
///   device's ActuatorSpec transfer function (order 1, 2 or 3, exact), and its dead time in
///   seconds, delay_samples x sample_time, as ActuatorSpec::delay. An FIR model is refused (no
///   continuous filter to simulate: identify with --model first or second).
/// - friction (first joint of the "friction" section): the full model (B.4)/(B.7) as the device's
///   FrictionSpec, rotary through friction_radius or linear.
/// Returns one line per model applied, for reports. std::invalid_argument when the map asks for a
/// section the file does not have, an FIR model, or a rotary friction without a radius.
std::vector<std::string> apply_identified_plant(TeleopScenario& s, const tuning_file::Tuning& t,
                                                const IdentifiedPlantMap& map);

}  // namespace teletune::sim
