#pragma once
// An opt-in position-dependent term fitted together with the friction models: a RIGID-BODY-MODEL
// ERROR, not friction. Real friction logs (B.1) give tau_f = tau - J qdd - g(q) - tau_model; an
// error in the gravity or payload model of a revolute joint leaves, for a joint whose other joints
// hold still, a residual
//   gravity:    p(q) = a sin q + b cos q                       (an error m g l in magnitude and phase)
//   fourier:N   p(q) = sum_{k=1..N} a_k sin(k q) + b_k cos(k q) (coupled joints, cogging, a bent cable)
//   poly:N      p(q) = sum_{k=2..N} c_k P_k(x), x = (2 q - q_hi - q_lo) / (q_hi - q_lo) clamped to
//               [-1, 1]: Legendre polynomials over the fitting log's range [q_lo, q_hi] (any smooth
//               error), held at the end values outside it; P_0 and P_1 are left out (below)
// linear in its coefficients. No constant term: the static model's asymmetric Coulomb levels
// already hold an offset. Static model: one least-squares problem over its free parameters and
// the coefficients. Dynamic models (the joint LuGre / Maxwell-slip / frictional-memory refits): block descent, the
// model refitted (warm) on tau_f - p(q), then the coefficients in closed form on its residual,
// while the RMS falls; also started from the static model fitted with the term.
//
// Over a short range of q the gravity and Fourier bases are close to the static model's spring
// eta (q - q_o) and to a polynomial in q: their coefficients are then poorly determined (see their
// std) and can be tens of N m that cancel to a term of a fraction of one, although the sum p(q) is
// well determined (PositionTerm::p_min/p_max). poly:N is the well-conditioned basis over such a
// range: the Legendre polynomials are orthogonal on it, each c_k is the size of one shape (|P_k| <= 1
// on the range), and its degree 0 and 1, the constant and the line, are the static model's own
// (asymmetric Coulomb levels, spring). Judge the term by the held-out RMS, never by the coefficients.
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

enum class PositionModelKind { kNone, kGravity, kFourier, kLegendre };
struct PositionModelSpec {
  PositionModelKind kind = PositionModelKind::kNone;
  int order = 0;  ///< N of fourier:N (1..8) or poly:N (2..8); 1 for gravity
  /// poly:N: the range [rad] the basis is normalised to. Left q_lo >= q_hi, the fits set it to the
  /// fitting data's range (with_q_range); the term keeps it, so another log is predicted alike.
  double q_lo = 0, q_hi = 0;
  bool enabled() const { return kind != PositionModelKind::kNone; }
  std::size_t size() const;   ///< number of coefficients: 2 N (fourier, gravity), N - 1 (poly), 0 when off
  std::string name() const;   ///< "gravity", "fourier3", "poly4", "off"
  std::string basis() const;  ///< the formula, for reports ("a1 sin q + b1 cos q", ...)
};
/// "off" | "none" | "gravity" | "fourier:N" (N = 1..8) | "poly:N" (N = 2..8); std::invalid_argument
/// otherwise.
PositionModelSpec parse_position_model(const std::string& s);

/// spec with, for poly:N without a range, [min q, max q] of q (a range of zero width widened by
/// 1e-6 rad on each side). Other kinds unchanged. std::invalid_argument when q is empty or not finite.
PositionModelSpec with_q_range(PositionModelSpec spec, const std::vector<double>& q);

/// The basis functions at q (size() values): sin q, cos q, sin 2q, cos 2q, ... (gravity, fourier);
/// P_2(x), ..., P_N(x) (poly; the range must be set: q_lo < q_hi, else std::invalid_argument).
void position_basis(const PositionModelSpec& spec, double q, double* row);

struct PositionTerm {
  PositionModelSpec spec;
  std::vector<std::string> names;  ///< "a1" (sin q), "b1" (cos q), "a2", ...; poly: "c2", "c3", ...
  std::vector<double> coef;        ///< [N m]
  std::vector<double> std;         ///< [N m] from sigma^2 (A^T A)^-1 (white errors; NaN when singular)
  double rms_before = 0;           ///< [N m] RMS of the residual it was fitted to
  double rms_after = 0;            ///< [N m] the same minus the term
  double q_min = 0, q_max = 0;     ///< [rad] the range of q it was fitted on
  double p_min = 0, p_max = 0;     ///< [N m] the range of p(q) over those samples
  double largest_coefficient() const;  ///< [N m] max |coef|
  /// largest_coefficient() over the largest |p(q)|: far above 1 (kCancellingRatio), the
  /// coefficients cancel each other and say nothing on their own.
  double cancellation() const;
};
/// cancellation() above this: the report says the coefficients cancel (use poly:N or judge p(q)).
inline constexpr double kCancellingRatio = 10.0;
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
