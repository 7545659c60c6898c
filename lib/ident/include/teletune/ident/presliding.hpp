#pragma once
// Presliding (dynamic) friction driven by the logged motion, on top of an identified static model
// (B.4): the part of the friction that a velocity map cannot give, through stiction and reversals.
//
// Both dynamic models here are driven by the position increments dq_k = q_{k+1} - q_k of the log,
// not by the integral of a measured velocity: near zero speed a logged qd is mostly noise (its sign
// flips at rest), while the position moves by the few micro-radians that deflect the bristles.
// Rates use the log's time stamps (FrictionData::t) when given, so a jittered log needs no resampling.
//
// Generalized Maxwell-slip (Lampaert, Al-Bender, Swevers 2003), a few elastoplastic elements in
// parallel, normalised: element i has the break displacement delta_i and the weight w_i >= 0; its
// state u_i in [-1, 1] follows u_i <- clip(u_i + dq / delta_i, -1, 1) (stick: elastic, slip: at the
// limit). Its force is w_i g(dir, |qd|) u_i with g the magnitude of the static model's Stribeck
// curve (B.4) on the side of the motion direction, so that in steady sliding (every u_i = +-1)
//   tau_f = sum_i w_i g(qd) + kappa qd + eta (q + q_o)
// is the static model when sum w_i = 1. The element stiffness is k_i = w_i g / delta_i.
// With the delta_i fixed the friction is linear in w: the fit is a non-negative least-squares
// problem (no degenerate direction), searched over the geometric delta grid delta_i = delta_1 r^(i-1).
#include <cstddef>
#include <string>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/ident/friction_fit.hpp"

namespace teletune::ident {

/// Presliding scale of a log: the bristle stiffness seen at the stiction transitions.
struct PreslidingEstimate {
  double displacement = 0;    ///< median x0 [rad]: displacement after a reversal where the dynamic
                              ///< part of the friction crosses zero
  double sigma0 = 0;          ///< ln 2 g / x0 [N m/rad] (0 when no transition was found)
  double g = 0;               ///< mean break-away magnitude |tau_s| of the two sides [N m]
  std::size_t transitions = 0;  ///< reversals used
  double resolution = 0;      ///< smallest non-zero |dq| of the log [rad] (position quantum)
  double range = 0;           ///< max q - min q [rad]
};
/// Finds the motion reversals (runs of |qd| >= min_speed of opposite signs) and, after each, the
/// displacement x0 from the reversal point where tau_f - kappa qd - eta (q + q_o) changes sign
/// (three samples in a row). For a bristle model going from -g to +g, z(x) = g/sigma0 (1 - 2
/// exp(-sigma0 x / g)) crosses zero at x0 = ln 2 g / sigma0, hence sigma0 = ln 2 g / x0.
PreslidingEstimate estimate_presliding(const control::FrictionModel& stat, const FrictionData& d,
                                       double min_speed = 1e-3);

struct MaxwellSlipModel {
  std::vector<double> delta;   ///< break displacement of each element [rad], > 0
  std::vector<double> weight;  ///< share of the break-away torque of each element, >= 0
  /// Initial (presliding) stiffness sum_i w_i g / delta_i at break-away g [N m/rad].
  double stiffness(double g) const;
};

/// Maxwell-slip friction along the log (q, qd; tau_f[0], when given, sets the initial deflection:
/// every u_i = clip(tau_f[0] reduced / g)). std::invalid_argument for bad sizes or parameters.
std::vector<double> maxwell_slip_friction(const control::FrictionModel& stat, const MaxwellSlipModel& m,
                                          const FrictionData& d);

struct MaxwellSlipFitOptions {
  int elements = 4;          ///< number of elements M (1..16)
  double ratio = 3.0;        ///< delta_{i+1} / delta_i (> 1)
  int grid = 40;             ///< log-spaced delta_1 candidates before the golden-section refinement
  double delta_min = 0;      ///< [rad] smallest delta_1; 0 = the log's position quantum / 2
  double delta_max = 0;      ///< [rad] largest delta_M; 0 = the log's range / 4
  double min_speed = 1e-3;   ///< [rad/s] for the presliding estimate (reversal detection)
  std::string validate() const;  ///< empty when valid
};
struct MaxwellSlipFitResult {
  MaxwellSlipModel model;
  double rms = 0;            ///< [N m] RMS of measured - model, all samples
  double rms_static = 0;     ///< [N m] the static model (B.7) on the same samples
  double stiffness = 0;      ///< initial stiffness at break-away [N m/rad]
  double weight_sum = 0;     ///< sum w_i (1 = the static level exactly)
  bool at_bound = false;     ///< delta_1 ended on the end of its search range
  std::size_t evaluations = 0;  ///< NNLS solves
  std::string message;
};
/// Fits the weights (NNLS) and delta_1 (grid + golden section on log delta_1) with the static part
/// fixed. std::invalid_argument for empty data or bad options.
MaxwellSlipFitResult fit_maxwell_slip(const control::FrictionModel& stat, const FrictionData& d,
                                      const MaxwellSlipFitOptions& options = {});

/// Non-negative least squares min |A x - b|, x >= 0 (Lawson-Hanson active set) on the normal
/// equations AtA = A^T A (n x n, row-major), Atb = A^T b. Small n only.
std::vector<double> nnls_normal(const std::vector<double>& AtA, const std::vector<double>& Atb, int n);

}  // namespace teletune::ident
