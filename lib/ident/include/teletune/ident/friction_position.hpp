#pragma once
// An opt-in position-dependent term fitted together with the friction models: a RIGID-BODY-MODEL
// ERROR, not friction. Real friction logs (B.1) give tau_f = tau - J qdd - g(q) - tau_model; an
// error in the gravity or payload model of a revolute joint leaves, for a joint whose other joints
// hold still, a residual
//   gravity:    p(q) = a sin q + b cos q                       (an error m g l in magnitude and phase)
//   fourier:N   p(q) = sum_{k=1..N} a_k sin(k q) + b_k cos(k q) (coupled joints, cogging, a bent cable)
// linear in its coefficients. No constant term: the static model's asymmetric Coulomb levels
// already hold an offset. Static model: one least-squares problem over its free parameters and
// the coefficients. Dynamic models (the joint LuGre / Maxwell-slip / frictional-memory refits): block descent, the
// model refitted (warm) on tau_f - p(q), then the coefficients in closed form on its residual,
// while the RMS falls; also started from the static model fitted with the term.
//
// Over a short range of q the basis is close to the static model's spring eta (q - q_o) and to a
// polynomial in q: the coefficients are then poorly determined (see their std) although the sum
// p(q) is; judge the term by the held-out RMS, never by the coefficients.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/friction_joint.hpp"
#include "teletune/ident/friction_select.hpp"
#include "teletune/ident/lugre.hpp"
#include "teletune/ident/presliding.hpp"

namespace teletune::ident {

enum class PositionModelKind { kNone, kGravity, kFourier };
struct PositionModelSpec {
  PositionModelKind kind = PositionModelKind::kNone;
  int order = 0;  ///< N of fourier:N (1..8); 1 for gravity
  bool enabled() const { return kind != PositionModelKind::kNone; }
  std::size_t size() const;   ///< number of coefficients: 2 N (0 when off)
  std::string name() const;   ///< "gravity", "fourier3", "off"
};
/// "off" | "none" | "gravity" | "fourier:N" (N = 1..8); std::invalid_argument otherwise.
PositionModelSpec parse_position_model(const std::string& s);

/// The basis functions at q: sin q, cos q, sin 2q, cos 2q, ... (size() values).
void position_basis(const PositionModelSpec& spec, double q, double* row);

struct PositionTerm {
  PositionModelSpec spec;
  std::vector<std::string> names;  ///< "a1" (sin q), "b1" (cos q), "a2", ...
  std::vector<double> coef;        ///< [N m]
  std::vector<double> std;         ///< [N m] from sigma^2 (A^T A)^-1 (white errors; NaN when singular)
  double rms_before = 0;           ///< [N m] RMS of the residual it was fitted to
  double rms_after = 0;            ///< [N m] the same minus the term
};
double position_torque(const PositionTerm& term, double q);
std::vector<double> position_torque(const PositionTerm& term, const std::vector<double>& q);

/// Closed-form least squares of residual ~ p(q) (column-scaled QR). std::invalid_argument for
/// bad sizes, an empty log or a disabled spec.
PositionTerm fit_position_term(const PositionModelSpec& spec, const std::vector<double>& q,
                               const std::vector<double>& residual);

/// A copy of data with tau_f - p(q).
FrictionData subtract_position_term(const FrictionData& data, const PositionTerm& term);

struct PositionFitOptions {
  PositionModelSpec spec;
  FrictionFitOptions friction;            ///< the static fit (B.4)
  bool lugre = false, maxwell_slip = false;  ///< also the joint static + dynamic refits
  bool memory = false;                    ///< also frictional memory (refit_memory_joint)
  LugreFitOptions lugre_options;
  MaxwellSlipFitOptions maxwell_slip_options;
  JointFrictionFitOptions joint_options;
  double dt = 0;                          ///< [s] sample time for LuGre without time stamps
  int max_iterations = 100;               ///< Ceres iterations of the joint static + term fit
  int max_iterations_dynamic = 2;         ///< rounds for a joint dynamic refit (each is a Ceres fit)
  double tolerance = 1e-4;                ///< stop when the RMS falls by less than this fraction
  /// The same models fitted without the term on the same data (not null: reused, not refitted;
  /// a joint refit given here is also a base even when lugre / maxwell_slip is false).
  const FrictionFitResult* static_fit = nullptr;
  const JointFrictionFit* lugre_joint = nullptr;
  const JointFrictionFit* maxwell_slip_joint = nullptr;
  const JointFrictionFit* memory_joint = nullptr;
  const LugreFitResult* lugre_staged = nullptr;  ///< its sigma0 bounds bound the warm-started refits
};

/// One friction model with its position term. Dynamic bases: the static part of `joint` is the
/// joint refit's (the static part stays `fit`, the base static fit without the term).
struct PositionFrictionFit {
  std::string base;                        ///< "static_b4", "lugre_joint", "maxwell_slip_joint",
                                           ///< "frictional_memory"
  PositionTerm term;
  FrictionFitResult fit;                   ///< the static part fitted on tau_f - p(q)
  std::optional<JointFrictionFit> joint;   ///< the joint dynamic refit (dynamic bases)
  int iterations = 0;
  double rms = 0;                          ///< [N m] fitting data with the term (as rms_without)
  double rms_without = 0;                  ///< [N m] the same model fitted without the term
                                           ///< (static: moving samples; dynamic: all samples)
  std::size_t parameters = 0;              ///< the base model's free parameters + spec.size()
  std::string name() const { return base + "+" + term.spec.name(); }
};

/// Fits the static model (and, when asked, the joint LuGre and Maxwell-slip refits) jointly with
/// the position term on `data`. `dt` is used by LuGre. ComputationError from the fits.
std::vector<PositionFrictionFit> fit_friction_with_position(const FrictionData& data,
                                                            const PositionFitOptions& options);

/// The prediction of a fit with its term on data.
std::vector<double> predict_with_position(const PositionFrictionFit& f, const FrictionData& data, double dt);

/// Scores the fits on data ("<base>+<term>", k = parameters) and merges them into a selection
/// ranked by RMS over all samples (best, best_aic and best_bic recomputed).
void add_position_scores(FrictionModelSelection& selection, const std::vector<PositionFrictionFit>& fits,
                         const FrictionData& data, double dt, double qd_threshold);

/// The note that goes with every reported term.
extern const char* const kPositionTermNote;

}  // namespace teletune::ident
