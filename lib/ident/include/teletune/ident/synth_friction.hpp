#pragma once
// Seeded synthetic friction logs with known parameters (Table B.1 by default), for tests,
// examples and benchmarks. Three experiments of appendix B:
//  - kTorque (B.1): open-loop torque tau = A1 sin(2 pi f1 t) + A2 sin(2 pi f2 t), simulated
//    forward through J qdd = tau - tau_f(q, qd) with stick-slip (the joint sticks while the torque
//    stays between the break-away values). The thesis uses A1 = 0.3 N m, f1 = 0.25 Hz alone;
//    a pure sine makes qdd nearly proportional to q, so an error in J is absorbed into eta and the
//    two cannot be told apart: the default adds a second, faster component (A2 > 0). Measured on
//    Table B.1's joint (FrictionFitResult::inertia_r2, the R^2 of qdd on the model's regressors):
//    0.94 for the pure sine, 0.63 with the default second component (0 would be fully separable).
//  - kSweep (B.3): position-controlled constant-speed sweep +-v0 over a range (trapezoidal
//    speed), tau = J qdd + tau_f: the data that identify eta (qdd = 0 at constant speed).
//  - kSpline (B.5): random cubic (Catmull-Rom) spline through seeded knots, position controlled:
//    the validation trajectory of Fig. B.12.
// Logged torque can carry Gaussian noise (noise_tau) and position noise (noise_q).
// The friction model is (B.4), unsmoothed; `tau_f` is the true friction of every sample.
#include <cstdint>
#include <string>
#include <vector>

#include "teletune/control/friction_ff.hpp"

namespace teletune::ident {

/// Table B.1 (joint 7 of the YuMi right arm): kappa+ 0.0214, kappa- 0.0253, tau_c+ 0.1386,
/// tau_c- -0.1008, tau_s+ 0.1714, tau_s- -0.1870, alpha 4, eta+ 0.0183, eta- 0.0147, qd_th 0.005.
control::FrictionModel table_b1_model();

/// One joint of a synthetic arm: friction, inertia and torque-experiment amplitudes.
struct SynthJoint {
  control::FrictionModel model = table_b1_model();
  double inertia = 0.01;     ///< J [kg m^2]
  double amplitude = 0.3;    ///< A1 [N m] (thesis: 0.3)
  double amplitude2 = 0.1;   ///< A2 [N m] (0 = the thesis's pure sine: see the header note)
};

/// Seven joints: tau_c and kappa from Table 6.1, tau_s / tau_c and eta / tau_c in the ratios of
/// Table B.1, alpha = 4; inertia and torque amplitudes scaled with tau_c so every joint moves at a
/// few rad/s. (Table B.1 is one joint; this arm is illustrative, not the thesis's data.)
std::vector<SynthJoint> synthetic_arm();

enum class SynthExperiment { kTorque, kSweep, kSpline };
const char* to_string(SynthExperiment e);
/// "torque" | "sweep" | "spline"; std::invalid_argument otherwise.
SynthExperiment synth_experiment_from_string(const std::string& s);

struct SynthFrictionOptions {
  SynthExperiment experiment = SynthExperiment::kTorque;
  double dt = 0.004;        ///< log sample time [s] (250 Hz, the YuMi controller)
  int substeps = 40;        ///< integration substeps per sample (kTorque)
  double duration = 0.0;    ///< [s]; 0 = default: torque 40 s (10 cycles), sweep 2 round trips,
                            ///< spline 60 s
  double frequency = 0.25;  ///< f1 [Hz] (thesis: pi/2 rad/s)
  double frequency2 = 1.37; ///< f2 [Hz], not a low multiple of f1 (pattern period 100 s)
  double sweep_speed = 1.0; ///< v0 [rad/s]
  double sweep_range = 2.0; ///< sweep from -range to +range [rad]
  double sweep_accel = 10.0;  ///< [rad/s^2] acceleration of the trapezoidal speed profile
  double spline_knot_interval = 1.0;  ///< [s]
  double spline_range = 2.0;          ///< knots uniform in [-range, range] [rad]
  double noise_tau = 0.0;   ///< std of the logged torque noise [N m]
  double noise_q = 0.0;     ///< std of the logged position noise [rad]
  std::uint64_t seed = 1;
  /// Empty when valid, else what is wrong.
  std::string validate() const;
};

/// One joint's log. qd, qdd are exact (the simulator's state); tau and q may carry noise.
struct SynthFrictionLog {
  std::vector<double> t, q, qd, qdd, tau, tau_f;
};

/// Simulates one joint. std::invalid_argument for invalid options. `joint_index` decorrelates the
/// noise and spline knots of the joints of one arm (same seed).
SynthFrictionLog synth_friction_log(const SynthJoint& joint, const SynthFrictionOptions& options,
                                    int joint_index = 0);

}  // namespace teletune::ident
