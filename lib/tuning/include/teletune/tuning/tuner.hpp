#pragma once
// Maximising the absolute-stability band under delay (thesis 4.2.3):
//   max over (bm, bs, ks, ms) of w2
//   s.t. 0 < bm <= bm_max, ms >= ms_min > 0, 0 < bs <= bs_max,
//        0 < ks <= A sqrt(bm bs / (d^2 kf kp))       (4.19, A = ks_margin in (0, 1])
// with w2 the envelope crossing (4.22, objective "envelope") or the first crossing of the actual
// curve at this delay for a band that starts at w = 0 (objective "actual"); both solve the thesis's
// (4.23) exactly, whose optimum can sit on the degenerate edge ks = bound (early crossing decided by
// the w^4 term, lost at d >= 1 s).
//
// Objective "robust" (the default): the delay-robust envelope band (4.22) of the design with a gain
// margin m (kp kf raised to (1 + m) kp kf), under the constraint that the actual curve at that gain
// and at this delay is positive from w = 0 up to that envelope root:
//   max w2_env(p; (1+m) kp kf)  s.t. the box, ks <= A sqrt(bm bs / (d^2 (1+m) kp kf)) (4.19 at the
//   raised gain), and Lambda(w; (1+m) kp kf) > 0 for 0 < w < w2_env(p; (1+m) kp kf).
// Lambda decreases with kp kf at every w, so the design is absolutely stable on [0, w2_env] with
// that margin: its ks is (1+m)^{-1/2} below the (4.19) edge and nothing depends on the last digits
// (rounding to 6 significant digits moves Lambda by ~1e-6 relative, far below m = 1e-2).
//
// Method "constrained" (default) gives NLopt the real problem (4.23) with the nonlinear constraint
// as an inequality constraint, in logarithmic coordinates (where it is the linear
// ln ks - ln A - (ln bm + ln bs)/2 + ln(d sqrt(kp kf)) <= 0). Global strategy: (1) the structure
// of the problem — for the envelope objective w2_env increases with bm and ks and decreases with
// ms (proof in tuner.cpp), so bm = bm_max, ms = ms_min, ks = A*bound at the optimum and only a
// 1-D search in bs remains, done on a dense log grid and refined by Brent; (2) NLopt's global
// GN_ISRES with the constraint; (3) LN_COBYLA polish from the best of both. The best point is
// reported with every optimiser's figure, so a disagreement is visible.
// Method "substitute" is the thesis's (4.24): ks = alpha * bound substituted, (bm, bs, ms) box
// constrained (GN_ISRES then LN_BOBYQA).
#include <string>
#include <vector>

#include "teletune/network/pff.hpp"

namespace teletune::tuning {

enum class Objective { kRobust, kEnvelope, kActual };
enum class Method { kConstrained, kSubstitute };
const char* to_string(Objective o);
const char* to_string(Method m);

struct TuneOptions {
  double kp = 1.0;         ///< position scaling [-], > 0
  double kf = 0.3;         ///< force scaling [-], > 0
  double d = 0.1;          ///< design one-way delay [s], > 0
  double bm_max = 4.0;     ///< upper bound on master damping [N s/m]
  double ms_min = 1.0;     ///< lower bound on slave mass [kg]
  double bs_max = 1e4;     ///< upper bound on slave damping [N s/m]
  double ks_margin = 1.0;  ///< A: ks <= A * bound (4.19), 0 < A <= 1
  Objective objective = Objective::kRobust;
  double margin = 0.01;    ///< robust: gain margin m on kp kf [-], 0 < m <= 1
  /// robust: the margin and the curve constraint hold at d + gate_delay [s], >= 0. A tuning file's
  /// loader checks profile L at d + T (T = the controller sample time), so `tune` passes T here:
  /// the file it writes is one the loader accepts. 0 = at d (the library default).
  double gate_delay = 0.0;
  Method method = Method::kConstrained;
  double alpha = 0.5;      ///< substitution fraction of (4.24), 0 < alpha <= 1
  /// Global cross-check (GN_ISRES), adaptive: rounds of growing budget, starting at
  /// global_min_evaluations and continued (x4 each round) only while a round improves on the best
  /// point so far, up to global_evaluations in all.
  int global_evaluations = 20000;
  int global_min_evaluations = 2000;
  unsigned seed = 1;       ///< NLopt's random seed (results are reproducible)
  double mm = 1.0;         ///< master mass, carried through unchanged [kg]
  double km = 0.0;         ///< master stiffness, carried through unchanged [N/m]
  /// Empty if valid, else a message naming the option.
  std::string validate() const;
};

struct OptimiserRun {
  std::string name;   ///< e.g. "structure: 1-D Brent in bs", "GN_ISRES", "LN_COBYLA"
  double w2 = 0;      ///< best objective it found [rad/s]
  int evaluations = 0;
  std::string status; ///< NLopt result or "ok"
};

struct TuneResult {
  network::PffParams params;        ///< optimum (bm, bs, ks, ms) with mm, km, kp, kf, d
  double w2 = 0;                    ///< objective value at the optimum [rad/s]
  double w2_envelope = 0;           ///< (4.22) at the optimum
  network::StabilityBand check;     ///< analysis of the actual curve at the optimum (the verdict)
  double ks_bound = 0;              ///< (4.19) at the optimum
  double constraint_slack = 0;      ///< A*bound - ks >= 0 [N/m]
  std::vector<std::string> active;  ///< active constraints, e.g. "bm = bm_max"
  std::vector<OptimiserRun> runs;
  int evaluations = 0;              ///< objective evaluations in all
  double seconds = 0;
  bool stable_from_zero = false;    ///< check: no early crossing, band starts at w = 0
  /// robust: the band [0, margin_w2] is certified with kp kf raised by the margin (envelope root of
  /// the raised problem, actual curve positive up to it); 0 for the other objectives.
  double margin_w2 = 0;
  network::StabilityBand check_margin;  ///< actual curve with kp kf (1 + margin)
  bool curve_constraint_active = false;  ///< robust: the actual-curve constraint bounds the optimum
  /// The design rounded to 6 significant digits (as printed) is still absolutely stable from w = 0.
  bool stable_after_rounding = false;
  std::string verdict;              ///< human sentence
};

/// w2 of the chosen objective for one parameter set (0 if the band does not start at w = 0 or
/// the envelope never reaches zero, or for "robust" when the constraint fails).
double objective_value(const network::PffParams& p, Objective o, double margin = 0.01,
                       double gate_delay = 0.0) noexcept;
/// The parameters rounded to `digits` significant digits (bm, bs, ks, ms, kp, kf, d).
network::PffParams rounded(const network::PffParams& p, int digits = 6);

/// Solves the problem. Throws UsageError for invalid options, ComputationError if every
/// optimiser fails.
TuneResult tune(const TuneOptions& o);

}  // namespace teletune::tuning
