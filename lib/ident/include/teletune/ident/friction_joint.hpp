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

}  // namespace teletune::ident
