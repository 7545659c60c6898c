#pragma once
// Joint static + dynamic friction refit: after the staged fit (static (B.4) first, then the dynamic
// model with the static part fixed), the static parameters are refitted together with the dynamic
// model's, so that the static part is not frozen at its stage-1 value. Stage 1 fits (B.4) to the
// moving samples as if friction were a velocity map; with presliding in the data (the bristles of
// LuGre, the elements of Maxwell-slip) that fit is biased near the reversals, and stage 2 cannot
// undo it. The joint refit minimises the dynamic model's plain least-squares error over every
// sample (stiction included), started from the staged result, with the static model's physical
// bounds and its identifiability (parameters that were fixed, without data or rank-deficient
// stay at their stage-1 value).
#include <string>
#include <vector>

#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/lugre.hpp"
#include "teletune/ident/presliding.hpp"

namespace teletune::ident {

struct JointFrictionFitOptions {
  int max_iterations = 50;
  double min_speed = 1e-3;  ///< [rad/s] as the static fit (alpha's upper bound 10 / min_speed)
};

struct JointFrictionFit {
  control::FrictionModel model;  ///< the refitted static part (B.4)
  LugreParams lugre;             ///< LuGre: refitted sigma0, sigma1
  MaxwellSlipModel maxwell_slip; ///< Maxwell-slip: refitted delta (delta_1 r^(i-1)) and weights
  double memory_time = 0;        ///< frictional memory: the lag T_L [s]
  double rms = 0;                ///< [N m] all samples of the fitting data, joint refit
  double rms_staged = 0;         ///< [N m] the same with the staged parameters
  int free_static = 0;           ///< static parameters refitted
  int parameters = 0;            ///< all free parameters of the refit (for AIC/BIC)
  bool converged = false;
  bool improved = false;         ///< rms < rms_staged (else the staged parameters are returned)
  bool at_bound = false;         ///< a dynamic parameter ended on its bound
  std::string message;
};

/// LuGre (position drive, lugre_friction_position) with its static part: x = the free (B.4)
/// parameters, log sigma0 within the staged fit's bounds, sigma1 >= 0.
/// std::invalid_argument for bad sizes.
JointFrictionFit refit_lugre_joint(const FrictionFitResult& stat, const LugreFitResult& lugre,
                                   const FrictionData& data, double dt, const JointFrictionFitOptions& options = {});

/// Maxwell-slip with its static part: x = the free (B.4) parameters, the weights (>= 0, normalised
/// to sum 1 so that steady sliding is the static part) and
/// log delta_1 within a factor `ratio` of the staged value (the geometric grid is kept).
JointFrictionFit refit_maxwell_slip_joint(const FrictionFitResult& stat, const MaxwellSlipFitResult& gms,
                                          double ratio, const FrictionData& data,
                                          const JointFrictionFitOptions& options = {});

/// Frictional memory (Hess and Soom 1990; Armstrong-Helouvry, Dupont and Canudas de Wit 1994,
/// "frictional lag"): in sliding, friction follows the velocity with a lag. The static part (B.4)
/// with its smoothing (B.7) is driven by a first-order lag of the velocity,
///   T_L dv_L/dt = qd - v_L,   tau_f = F(q, v_L),
/// discretised exactly for a velocity held over each step at its end value:
///   v_L[k] = a_k v_L[k-1] + (1 - a_k) qd[k],  a_k = exp(-h_k / T_L),  v_L[0] = qd[0],
/// h_k = t[k] - t[k-1] (d.t; dt where t is absent or does not increase). T_L -> 0 is the static
/// model. On real arms the lag also takes in what the velocity map cannot see: joint elasticity
/// and the torque sensor's filter between the friction and the logged torque. An empty vector for
/// empty data; std::invalid_argument for T_L <= 0, bad sizes, or a step without time (dt <= 0
/// and t absent or not increasing there). The prediction is the runtime feed-forward itself,
/// control::FrictionCompensator, stepped over the log: what is validated is what a tuning file
/// with this velocity lag runs.
std::vector<double> memory_friction(const control::FrictionModel& stat, double time_constant, const FrictionData& d,
                                    double dt);

/// Static part and T_L jointly: x = the free (B.4) parameters and log T_L within [1e-4 s, 10 s].
/// Started from the best, by RMS over all samples, on a log-spaced grid of T_L, of the static fit
/// `stat` and of the static part fitted again with `static_options` to the lagged velocity v_L
/// (that start's RMS is `rms_staged`). std::invalid_argument for bad sizes or dt <= 0.
JointFrictionFit refit_memory_joint(const FrictionFitResult& stat, const FrictionData& data, double dt,
                                    const FrictionFitOptions& static_options,
                                    const JointFrictionFitOptions& options = {});

/// Frictional memory and an additive term linear in its coefficients, all at once: x = the free
/// (B.4) parameters of `start.model` (the statuses of `stat`), log T_L (from start.memory_time,
/// within [1e-4 s, 10 s]) and the m coefficients `coef` of the basis `phi` (row-major, d.size() x m:
/// the prediction is memory_friction(...) + phi coef). A local search from `start` and `coef`,
/// which it replaces only if the RMS over all samples falls (`improved`; `coef` updated then).
/// Block descent between the two (refit the model, then the coefficients) crawls where the term is
/// nearly collinear with the static spring eta q; this solves them together.
/// std::invalid_argument for bad sizes or dt <= 0.
JointFrictionFit refine_memory_with_term(const FrictionFitResult& stat, const JointFrictionFit& start,
                                         const std::vector<double>& phi, std::size_t m, std::vector<double>& coef,
                                         const FrictionData& data, double dt,
                                         const JointFrictionFitOptions& options = {});

}  // namespace teletune::ident
