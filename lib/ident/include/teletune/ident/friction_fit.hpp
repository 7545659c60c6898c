#pragma once
// Joint friction identification (thesis appendix B, 6.3.2).
//
// Model (B.4), asymmetric: for qd > 0 the "positive" side, for qd < 0 the "negative" side, each
//   tau_f = tau_c + (tau_s - tau_c) exp(-alpha |qd|) + kappa qd + eta (q + q_o)
// with the thesis's signs (Table B.1): negative-side tau_c and tau_s are negative, so the
// sgn(qd) of (B.4) is carried by the parameters. q_o is not identifiable apart from tau_c
// (eta q_o is a constant offset on each side, B.3): it is fixed (FrictionFitOptions::q_o) and
// absorbed into tau_c; freeing it is reported as rank-deficient.
//
// Steps (fit_friction):
//  1. initial guess by the physical procedure of B.4 (lines on high-speed data, per-cycle
//     stiction peaks near zero speed, alpha = inverse Stribeck velocity, eta from a constant-speed
//     sweep log or from the position dependence of the residual);
//  2. joint refinement of the 10 parameters with Ceres (robust loss, physical bounds), standard
//     deviations from ceres::Covariance scaled by the M-estimator residual variance, and an
//     identifiability verdict per parameter;
//  3. the smoothed feed-forward model (B.7) and the simplified piecewise-linear one (6.13).
// Friction torque from a log is tau - J qdd - g(q) (B.1), see friction_from_log().
#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "teletune/control/friction_ff.hpp"

namespace teletune::ident {

/// Friction samples of one joint.
struct FrictionData {
  std::vector<double> q;      ///< position [rad]
  std::vector<double> qd;     ///< velocity [rad/s]
  std::vector<double> tau_f;  ///< friction torque [N m] (B.1)
  std::vector<double> qdd;    ///< optional acceleration [rad/s^2]: enables the inertia-confounding
                              ///< diagnostic (FrictionFitResult::inertia_r2); empty = not given
  std::vector<double> t;      ///< optional time stamps [s] (jittered logs): the dynamic models use
                              ///< them for rates; empty = uniform sample time given to the fit
  std::size_t size() const { return q.size(); }
};

/// (B.1) for one joint: tau_f = tau - J qdd - g - tau_model. `gravity` and `model_torque` may be
/// empty (term absent). Sizes must match (std::invalid_argument otherwise).
std::vector<double> friction_from_log(const std::vector<double>& tau, const std::vector<double>& qdd,
                                      double inertia, const std::vector<double>& gravity = {},
                                      const std::vector<double>& model_torque = {});

/// Derivatives of a position log when velocity/acceleration are not logged (appendix A).
enum class DiffMethod {
  kLevant,  ///< 2nd-order Levant differentiator (A.6), L from the data unless given
  kLinear,  ///< zero-phase linear: Tustin dirty derivative (A.9) forward + first-order low-pass
            ///< backward (the low-pass phase cancels the derivative's lag)
};
const char* to_string(DiffMethod m);
/// "levant" | "linear"; std::invalid_argument otherwise.
DiffMethod diff_method_from_string(const std::string& s);

struct DifferentiationOptions {
  DiffMethod method = DiffMethod::kLevant;
  double dt = 0.004;         ///< sample time [s]
  double lipschitz = 0.0;    ///< Levant L >= sup|q'''| [rad/s^3]; 0 = 2 x the 99th percentile of
                            ///< |q'''| of the linear estimate
  int substeps = 1;          ///< Levant Euler substeps per sample
  double bandwidth = 0.0;    ///< linear: pole wp [rad/s]; 0 = 0.1 x Nyquist (0.1 pi/dt)
};
struct Derivatives {
  std::vector<double> qd, qdd;
  double lipschitz_used = 0;  ///< L actually used (Levant)
};
/// Estimates qd and qdd from q. std::invalid_argument for a bad option.
Derivatives differentiate_position(const std::vector<double>& q, const DifferentiationOptions& opt);

/// The same for a log with jittered time stamps t (strictly increasing, size of q): q is
/// interpolated linearly onto the uniform grid of the median step (opt.dt is replaced by it),
/// differentiated there, and qd, qdd are interpolated back onto the stamps.
/// std::invalid_argument for bad sizes or non-increasing t.
Derivatives differentiate_position_stamped(const std::vector<double>& q, const std::vector<double>& t,
                                           DifferentiationOptions opt);

/// (B.4) without smoothing: the side is chosen by the sign of qd (qd >= 0: positive, as B.6).
double stribeck_spring_torque(const control::FrictionModel& m, double q, double qd) noexcept;

/// One side of (B.4) (no side selection, no smoothing) and its gradient with respect to
/// (kappa, tau_c, tau_s, alpha, eta, q_o): the Jacobian row the refinement uses.
double friction_branch_gradient(const control::FrictionSide& s, double q_o, double q, double qd,
                                std::array<double, 6>& grad) noexcept;

/// Parameter order of every array in this header.
enum FrictionParam : int {
  kKappaPos, kTauCPos, kTauSPos, kAlphaPos, kEtaPos,
  kKappaNeg, kTauCNeg, kTauSNeg, kAlphaNeg, kEtaNeg,
  kQo, kNumFrictionParams
};
/// "kappa+", "tau_c+", ..., "q_o".
const char* param_name(int p);
std::array<double, kNumFrictionParams> to_params(const control::FrictionModel& m);
control::FrictionModel from_params(const std::array<double, kNumFrictionParams>& p,
                                   double qd_threshold);

enum class Identifiability {
  kIdentified,     ///< finite std, interval clear of zero
  kFixed,          ///< held constant by the options (q_o by default)
  kNoData,         ///< no usable samples for it (e.g. no motion in that direction)
  kRankDeficient,  ///< in the null space of the Jacobian: not separable from other parameters
  kSpansZero,      ///< value +- z std contains zero
  kAtBound,        ///< ended on a physical bound (covariance not meaningful)
};
const char* to_string(Identifiability s);

struct ParameterReport {
  double value = 0;     ///< NaN when not identifiable from the data (kNoData)
  double std = 0;       ///< standard deviation; NaN when not available
  Identifiability status = Identifiability::kIdentified;
  std::string reason;   ///< empty when identified
};

enum class RobustLoss { kNone, kHuber, kCauchy };
const char* to_string(RobustLoss l);
/// "none" | "huber" | "cauchy"; std::invalid_argument otherwise.
RobustLoss robust_loss_from_string(const std::string& s);

/// Where (J^T J)^-1 for the standard deviations comes from.
enum class CovarianceMethod {
  kAuto,             ///< ceres::Covariance up to covariance_max_samples, normal equations above
  kCeres,            ///< ceres::Covariance (DENSE_SVD of the N x p Jacobian)
  kNormalEquations,  ///< inverse of the accumulated p x p normal matrix (same matrix, O(N p^2))
};
const char* to_string(CovarianceMethod m);

/// The refinement's solver (step 2). Both minimise the same robust cost with the same bounds and
/// tolerances; they agree to the tolerances (FrictionFit.FusedSolverMatchesCeres).
enum class FrictionSolver {
  kFused,  ///< bounded Levenberg-Marquardt on the 11 x 11 normal equations, one pass over the samples
           ///< per iteration (the trial point's cost and normal equations in the same pass)
  kCeres,  ///< ceres::Solve on residual chunks compressed by QR (two passes per iteration)
};
const char* to_string(FrictionSolver s);

struct FrictionFitOptions {
  FrictionSolver solver = FrictionSolver::kFused;
  double q_o = 0.0;            ///< [rad] spring rest position of (B.4), fixed and absorbed in tau_c
  bool free_q_o = false;       ///< diagnosis only: also fit q_o (always rank-deficient, B.3)
  double min_speed = 1e-3;     ///< [rad/s] |qd| below: stuck or undetermined (excluded)
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale = 0.0;     ///< [N m] 0 = 1.345 x robust sigma (MAD) of the initial residual
  double high_speed_fraction = 0.5;  ///< step 1: |qd| >= this x max|qd| of a side is "high speed" (B.5)
  double stiction_window = 0.0;      ///< step 1: [rad/s] |qd| below which per-cycle peaks are taken;
                                     ///< 0 = 0.05 x max|qd| of the side
  bool refine = true;          ///< false: stop after the initial guess (step 1)
  std::optional<control::FrictionModel> start;  ///< skip step 1 and start the refinement here
  int max_iterations = 200;
  double z_interval = 2.0;     ///< value +- z std containing 0 => "spans zero"
  double rank_tolerance = 1e-10; ///< relative eigenvalue of the column-scaled J^T J below which
                                 ///< a direction counts as null (rank-deficient)
  std::size_t min_samples = 20;  ///< per side, below: that side is not identifiable
  CovarianceMethod covariance = CovarianceMethod::kAuto;
  std::size_t covariance_max_samples = 200000;  ///< kAuto: ceres::Covariance up to this many samples
  double qd_threshold = 0.005;        ///< [rad/s] smoothing band of (B.7) (Table B.1)
  double qd_threshold_simple = 0.001; ///< [rad/s] band of (6.13) (6.3.2)
  /// Empty string when valid, else what is wrong (option name and expected range).
  std::string validate() const;
};

enum class FitStatus {
  kConverged,         ///< Ceres converged (function/gradient/parameter tolerance)
  kNoConvergence,     ///< iteration limit: the result is usable but check it
  kInitialGuessOnly,  ///< refine = false
};
const char* to_string(FitStatus s);

struct FrictionFitResult {
  FitStatus status = FitStatus::kConverged;
  std::string message;                 ///< Ceres' brief report or why refinement was skipped
  control::FrictionModel initial;      ///< step 1
  control::FrictionModel model;        ///< final (B.4) parameters, qd_threshold for (B.7)
  control::FrictionModel simple;       ///< (6.13): tau_s = tau_c, alpha = eta = 0 per side,
                                       ///< qd_threshold = qd_threshold_simple
  // model.*.tau_c is the Coulomb level at q + q_o = 0 ((B.4) has the spring term eta (q + q_o)),
  // simple.*.tau_c the level at the logged positions ((6.13) has no position term): compare the
  // latter with tau_c + eta (mean q + q_o) of the side's samples. TIAGo arm_1, negative side:
  // -0.005 + (-0.174)(0.474 rad) = -0.087 N m vs the simplified -0.076 N m (not a bug: eta trades
  // with tau_c where q spans a short range).
  std::array<ParameterReport, kNumFrictionParams> params;
  double initial_cost = 0, final_cost = 0;  ///< Ceres cost 1/2 sum rho(r^2) [N^2 m^2]
  /// [N m] RMS of (measured - model) on the samples used by the fit: the moving ones (|qd| >=
  /// min_speed, samples_pos + samples_neg), with (B.4) unsmoothed. Not the RMS of
  /// validate_friction on the same log (`--validate` it), which counts every sample, the stuck
  /// ones included (there (B.7) predicts about the mid-point of the branches, close to the small
  /// torque at rest), so it is usually lower: TIAGo arm_1, 0.2267 on the 2385 moving samples vs
  /// 0.1877 on all 3700.
  double rms_residual = 0;
  double loss_scale = 0;               ///< [N m] robust-loss scale used
  double residual_sigma = 0;           ///< [N m] M-estimator residual scale used for the std
  CovarianceMethod covariance_method = CovarianceMethod::kCeres;  ///< the one actually used
  int iterations = 0;
  /// FrictionSolver::kFused only: iterations of Ceres after the one-pass LM hit its iteration limit
  /// (included in `iterations`; a warning says so); 0 when the one-pass LM converged on its own.
  int fallback_iterations = 0;
  std::size_t samples_pos = 0, samples_neg = 0, samples_stuck = 0;
  /// Inertia confounding (needs FrictionData::qdd): R^2 of qdd regressed on the model's Jacobian
  /// columns on the samples used. Near 1 (e.g. a pure-sine excitation, qdd ~ q), an error dJ in the
  /// inertia is absorbed by the parameters, p -> p + dJ dparam_dinertia, instead of showing as misfit.
  double inertia_r2 = std::numeric_limits<double>::quiet_NaN();
  std::array<double, kNumFrictionParams> dparam_dinertia{};  ///< NaN where unknown
  std::vector<std::string> warnings;   ///< e.g. the iteration limit
  bool identified(int p) const { return params[static_cast<std::size_t>(p)].status == Identifiability::kIdentified; }
};

/// Fits (B.4) to `data` (and to the constant-speed sweep `elastic`, B.3, when not null).
/// Throws ComputationError if neither direction has enough moving samples.
FrictionFitResult fit_friction(const FrictionData& data, const FrictionData* elastic,
                               const FrictionFitOptions& options = {});

/// Step 1 only (B.4's physical procedure). Sides without data are left at zero.
control::FrictionModel initial_friction_guess(const FrictionData& data, const FrictionData* elastic,
                                              const FrictionFitOptions& options = {});

/// Least-squares lines of (6.13) per side on samples with |qd| > qd_threshold_simple
/// (evaluate with control::friction_torque_simplified).
control::FrictionModel fit_simple_friction(const FrictionData& data, double qd_threshold_simple);

/// Correlation of qdd with q: near +-1 (pure-sine excitation) inertia errors are absorbed into eta.
double qdd_q_correlation(const std::vector<double>& q, const std::vector<double>& qdd);

struct SpeedBin {
  double lo = 0, hi = 0;   ///< [rad/s] signed speed interval [lo, hi)
  std::size_t count = 0;
  double rms = 0, mean = 0, max_abs = 0;  ///< of measured - model [N m]
};
struct FrictionValidation {
  std::size_t samples = 0;
  double rms = 0, max_abs = 0;           ///< smoothed model (B.7), all samples [N m]
  double rms_moving = 0;                 ///< |qd| >= qd_threshold only
  double rms_simple = 0, max_abs_simple = 0;  ///< simplified model (6.13)
  std::vector<SpeedBin> bins;            ///< error of the smoothed model by speed
};
/// Error of the estimated friction on a second log (B.5). `edges`: increasing signed speed bin
/// edges [rad/s]; empty = +-{0, qd_th, 0.01, 0.1, 1, inf} (with -inf, inf ends).
FrictionValidation validate_friction(const control::FrictionModel& model,
                                     const control::FrictionModel& simple, const FrictionData& data,
                                     std::vector<double> edges = {});

}  // namespace teletune::ident
