#pragma once
// LuGre dynamic friction (thesis B.3, (B.3)) on top of an identified static model:
//   g(qd)  = sgn(qd) [tau_c + (tau_s - tau_c) exp(-alpha |qd|)]   (> 0; the side of qd's sign)
//   z'     = qd - sigma0 |qd| z / g(qd)
//   tau_f  = sigma1 z' + sigma0 z + kappa qd + eta (q + q_o)
// The spring term of (B.4) is kept so that in steady sliding (z' = 0, sigma0 z = sgn g) LuGre
// reduces to the static model (B.4) that was identified; (B.3) as printed has no spring (eta = 0).
// Sample time: the z equation has the rate lambda = sigma0 |qd| / g. Explicit Euler (as on a robot
// controller running at the log's sample time) is stable only for dt lambda < 2, i.e.
// dt < 2 min g / (sigma0 max |qd|): lugre_stability() reports that bound. The simulators here use an
// exponential (exact for qd held) update of z over substeps, which is unconditionally stable.
#include <string>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/synth_friction.hpp"

namespace teletune::ident {

struct LugreParams {
  double sigma0 = 200.0;  ///< bristle stiffness [N m/rad], > 0
  double sigma1 = 1.0;    ///< bristle damping [N m s/rad], >= 0
};

struct LugreStability {
  double lambda_max = 0;    ///< max sigma0 |qd| / g over the data [1/s]
  double dt_max_euler = 0;  ///< explicit Euler stable for dt < this [s]
  bool euler_stable = false;  ///< at the given dt
};
/// Stability of explicit Euler on z at sample time dt over the speeds `qd`.
LugreStability lugre_stability(const control::FrictionModel& stat, const LugreParams& p,
                               const std::vector<double>& qd, double dt);

/// LuGre friction along a logged trajectory (q, qd at sample time dt; qd interpolated linearly
/// between samples over `substeps` exponential updates of z). z starts at rest with sigma0 z equal
/// to `tau_f0` clipped to the break-away band (0 = relaxed).
std::vector<double> lugre_friction(const control::FrictionModel& stat, const LugreParams& p,
                                   const std::vector<double>& q, const std::vector<double>& qd,
                                   double dt, int substeps = 10, double tau_f0 = 0.0);

/// Forward simulation of a joint J qdd = tau - tau_f with LuGre friction under the torque
/// experiment of SynthFrictionOptions (experiment must be kTorque). RK4 with at least the substeps
/// the stiff z equation needs. tau_f is the true LuGre friction.
SynthFrictionLog synth_lugre_log(const SynthJoint& joint, const LugreParams& p,
                                 const SynthFrictionOptions& options, int joint_index = 0);

/// LuGre driven by the logged position increments (see presliding.hpp), normalised on the two
/// branches of the static model: with B+- the (B.4) branches at (q, qd), M = (B+ + B-)/2 and
/// D = (B+ - B-)/2, the bristle state s = sigma0 z / |D| in [-1, 1] gives
///   tau_f = M + D s + sigma1 z',   ds/dx = (sgn(dx) - s) / delta,   delta = |D| / sigma0,
/// solved exactly over each sample interval, s -> sgn(dq) + (s - sgn(dq)) exp(-|dq| / delta).
/// In steady sliding (s = +-1) it is the static model (B.4) of the direction; through a reversal
/// the switch between the branches (Coulomb, Stribeck, and the viscous and spring terms of the two
/// sides) follows the bristles, not the sign of a noisy qd. For a symmetric model without spring
/// (M = kappa qd, D = g) it is (B.3) with z' = qd - sigma0 |qd| z / g. z' is the backward
/// difference of z over the time stamps (d.t, else dt): causal, as at run time. s starts at
/// (tau_f[0] - M) / D clipped (0 without tau_f). The prediction is the runtime feed-forward itself,
/// control::PositionLugre, stepped over the log.
std::vector<double> lugre_friction_position(const control::FrictionModel& stat, const LugreParams& p,
                                            const FrictionData& d, double dt);

/// What moves the bristle state in the fit.
enum class BristleDrive {
  kPosition,  ///< the position increments (lugre_friction_position): robust to velocity noise at rest
  kVelocity,  ///< the logged velocity (lugre_friction), as (B.3) is written
};
const char* to_string(BristleDrive d);

struct LugreFitOptions {
  LugreParams start;        ///< a start candidate for sigma0, sigma1 (also scanned: see scan)
  BristleDrive drive = BristleDrive::kPosition;
  bool scan = true;         ///< scan log sigma0 over its bounds (sigma1 = 0) before the refinement,
                            ///< with the start and the stiction-transition estimate as candidates
  int scan_points = 31;     ///< log-spaced sigma0 candidates of the scan
  double sigma0_min = 0;    ///< [N m/rad] bound; 0 = g / (range / 4) (presliding at most a quarter
                            ///< of the travel)
  double sigma0_max = 0;    ///< [N m/rad] bound; 0 = g / (quantum / 2) (presliding at least half the
                            ///< position quantum); kVelocity without bounds: [1e-6, 1e9]
  int max_iterations = 100;
  int substeps = 10;        ///< z updates per sample in the fit (kVelocity)
};
struct LugreFitResult {
  LugreParams params;
  double std_sigma0 = 0, std_sigma1 = 0;  ///< NaN if the covariance is rank-deficient
  double rms = 0;          ///< [N m] RMS of measured - LuGre
  double rms_static = 0;   ///< [N m] RMS of measured - static (B.7) model, for comparison
  bool converged = false;
  std::string message;
  LugreStability stability;  ///< explicit Euler at the log's dt with the fitted sigma0
  BristleDrive drive = BristleDrive::kPosition;
  double sigma0_initial = 0;     ///< the start of the refinement (best scanned candidate)
  double sigma0_transitions = 0; ///< ln 2 g / x0 from the stiction transitions (0 = none found)
  double sigma0_min = 0, sigma0_max = 0;  ///< bounds used [N m/rad]
  bool at_bound = false;   ///< sigma0 ended on a bound: the data do not determine it
};
/// Fits sigma0 (log-parametrised, bounded from the data) and sigma1 >= 0 (scaled by g / rms speed)
/// with the static part fixed (B.3). The scan over log sigma0 keeps the refinement away from the
/// flat ends (sigma0 -> infinity is the unsmoothed static model). Uses d.t when given.
/// std::invalid_argument for dt <= 0 or empty data.
LugreFitResult fit_lugre_sigmas(const control::FrictionModel& stat, const FrictionData& data, double dt,
                                const LugreFitOptions& options = {});

}  // namespace teletune::ident
