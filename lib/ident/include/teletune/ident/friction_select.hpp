#pragma once
// Model selection for joint friction: the static (B.4) model with the smoothing (B.7), the
// simplified (6.13) and the dynamic models (position-driven LuGre, Maxwell-slip; presliding.hpp)
// scored on one log (a held-out one, or the fitting log itself) by RMS over all samples (stiction
// included), RMS while moving, AIC and BIC, with the error by speed bin.
//   AIC = N ln(RSS / N) + 2 k,   BIC = N ln(RSS / N) + k ln N
// (Gaussian errors of unknown variance; k = the model's free parameters: the static model's
// identified ones, + 2 for LuGre, + M + 1 for M Maxwell-slip elements and delta_1).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/lugre.hpp"
#include "teletune/ident/presliding.hpp"

namespace teletune::ident {

struct FrictionModelScore {
  std::string name;           ///< "static_b4", "simplified_613", "lugre", "maxwell_slip"
  std::size_t parameters = 0; ///< k
  std::size_t samples = 0;    ///< N
  double rms = 0;             ///< [N m] all samples
  double rms_moving = 0;      ///< [N m] |qd| >= the static model's qd_threshold
  double max_abs = 0;         ///< [N m]
  double aic = 0, bic = 0;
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
  double dt = 0;  ///< [s] sample time when the data have no time stamps (d.t)
};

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
