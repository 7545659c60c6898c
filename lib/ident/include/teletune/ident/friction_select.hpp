#pragma once
// Model selection for joint friction: the static (B.4) model with the smoothing (B.7), the
// simplified (6.13) and the dynamic models (position-driven LuGre, Maxwell-slip; presliding.hpp)
// scored on one log (a held-out one, or the fitting log itself) by RMS over all samples (stiction
// included), RMS while moving, AIC and BIC, with the error by speed bin.
//   AIC = N ln(RSS / N) + 2 k,   BIC = N ln(RSS / N) + k ln N
// (Gaussian errors of unknown variance; k = the model's free parameters: the static model's
// identified ones, + 2 for LuGre, + M + 1 for M Maxwell-slip elements and delta_1, + 1 for the
// frictional memory's lag T_L).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/friction_joint.hpp"
#include "teletune/ident/lugre.hpp"
#include "teletune/ident/presliding.hpp"

namespace teletune::ident {

struct FrictionModelScore {
  std::string name;           ///< "static_b4", "simplified_613", "lugre", "maxwell_slip", "lugre_joint",
                              ///< "maxwell_slip_joint", "frictional_memory"
  std::size_t parameters = 0; ///< k
  std::size_t samples = 0;    ///< N
  double rms = 0;             ///< [N m] all samples
  double rms_moving = 0;      ///< [N m] |qd| >= the static model's qd_threshold
  double max_abs = 0;         ///< [N m]
  double aic = 0, bic = 0;
  double fit_percent = 0;     ///< friction_fit_percent over all samples [%]
  std::vector<SpeedBin> bins; ///< error by signed speed (validate_friction's default edges)
};
struct FrictionModelSelection {
  std::vector<FrictionModelScore> models;  ///< best first: by RMS over all samples
  std::string best;                        ///< name of models.front()
  std::string best_aic, best_bic;          ///< lowest AIC, BIC
};

/// The dynamic models to score besides the static and simplified ones (null = not fitted).
struct DynamicFrictionFits {
  const LugreParams* lugre = nullptr;
  const MaxwellSlipModel* maxwell_slip = nullptr;
  /// Joint static + dynamic refits (friction_joint.hpp): scored as "lugre_joint",
  /// "maxwell_slip_joint" with their own static part and k = their free parameters.
  const JointFrictionFit* lugre_joint = nullptr;
  const JointFrictionFit* maxwell_slip_joint = nullptr;
  /// Static part driven by a lag of the velocity (refit_memory_joint): "frictional_memory".
  const JointFrictionFit* memory_joint = nullptr;
  double dt = 0;  ///< [s] sample time when the data have no time stamps (d.t)
  /// The samples just before the scored data in the same log (the estimation head of an automatic
  /// held-out split), or null: the dynamic models' states (bristles, elements, lagged velocity)
  /// then run through them first, so that a held-out tail is scored from the state the motion left,
  /// not from a cold start at its first sample. Only the scored data's samples count.
  const FrictionData* history = nullptr;
};

/// Automatic held-out split of one log (no --validate FILE): the estimation part is samples
/// [0, first) and the validation part [first, n). A plain tail of a fixed fraction may hold one
/// direction of motion only (a slow sweep, a log that ends with a long run), so the split is put
/// at the start of a motion run (a sample where the side of qd, +-min_speed, changes) and chosen
/// among those where both parts have at least min_samples moving samples in every direction the
/// whole log has; of these the one whose tail fraction is closest to `fraction`, within
/// [fraction / 2, 1/2]. first = 0 when no split qualifies (then `how` says why).
struct FrictionHoldout {
  std::size_t first = 0;           ///< first validation sample; 0 = no split
  double fraction = 0;             ///< (n - first) / n
  std::size_t estimation_pos = 0, estimation_neg = 0;  ///< moving samples per direction
  std::size_t validation_pos = 0, validation_neg = 0;
  std::string how;                 ///< how the split was chosen, or why there is none
};
FrictionHoldout friction_holdout_split(const FrictionData& data, double fraction, double min_speed,
                                       std::size_t min_samples);

/// Samples [first, last) of a log (every column that is given).
FrictionData friction_slice(const FrictionData& data, std::size_t first, std::size_t last);

/// MATLAB compare's fit: 100 (1 - |y - yhat| / |y - mean(y)|) [%] of a prediction (NaN when y is
/// constant).
double friction_fit_percent(const std::vector<double>& predicted, const std::vector<double>& measured);

/// Scores a prediction of friction on data (any model): RMS, AIC/BIC with k parameters, bins.
FrictionModelScore score_friction_prediction(const std::string& name, std::size_t parameters,
                                             const std::vector<double>& predicted, const FrictionData& data,
                                             double qd_threshold, std::vector<double> edges = {});

/// Scores the fitted models on `data` and ranks them. std::invalid_argument for bad sizes.
FrictionModelSelection select_friction_model(const FrictionFitResult& fit, const FrictionData& data,
                                             const DynamicFrictionFits& dynamic = {});

/// Cross-log consistency of two static fits of one joint (e.g. the fitting log and the --validate
/// log, or two speeds or directions of motion): per parameter the two values, their difference and
/// z = |difference| / sqrt(std_a^2 + std_b^2). The torsional spring eta of (B.4) is a property of
/// the joint: when it changes sign between the directions or between the logs, or differs by more
/// than z_flag, the position term is flagged as absorbing a rigid-body-model error (gravity or
/// inertia mismatch in tau_f = tau - J qdd - g) rather than a spring.
struct ParameterSpread {
  std::string name;
  double a = 0, b = 0, difference = 0, z = 0;  ///< z NaN without both std
};
struct FrictionConsistency {
  std::vector<ParameterSpread> params;  ///< the 10 side parameters
  bool position_term_suspect = false;
  std::string reason;                   ///< why, when suspect
};
FrictionConsistency friction_consistency(const FrictionFitResult& a, const FrictionFitResult& b,
                                         double z_flag = 3.0);

}  // namespace teletune::ident
