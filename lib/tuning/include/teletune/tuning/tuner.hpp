#pragma once
// Maximising the absolute-stability band under delay (thesis 4.2.3):
//   max over (bm, bs, ks, ms) of w2
//   s.t. 0 < bm <= bm_max, ms >= ms_min > 0, 0 < bs <= bs_max,
//        0 < ks <= A sqrt(bm bs / (d^2 kf kp))       (4.19, A = ks_margin in (0, 1])
// with w2 the envelope crossing (4.22, objective "envelope") or the first crossing of the actual
// curve at this delay for a band that starts at w = 0 (objective "actual").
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

enum class Objective { kEnvelope, kActual };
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
  Objective objective = Objective::kEnvelope;
  Method method = Method::kConstrained;
  double alpha = 0.5;      ///< substitution fraction of (4.24), 0 < alpha <= 1
  int global_evaluations = 20000;  ///< GN_ISRES budget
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
  std::string verdict;              ///< human sentence
};

/// w2 of the chosen objective for one parameter set (0 if the band does not start at w = 0 or
/// the envelope never reaches zero).
double objective_value(const network::PffParams& p, Objective o) noexcept;

/// Solves the problem. Throws UsageError for invalid options, ComputationError if every
/// optimiser fails.
TuneResult tune(const TuneOptions& o);

}  // namespace teletune::tuning
