#pragma once
// Residual analysis of an identified model, as MATLAB's `resid` (Ljung, System Identification,
// 2nd ed., 16.6): with e = y - yhat and both series mean-removed,
//   r_e(tau)  = sum_k e[k] e[k-tau] / sum_k e[k]^2                       tau = 0..M  (whiteness)
//   r_eu(tau) = sum_k e[k] u[k-tau] / sqrt(sum e^2 sum u^2)            tau = -M..M (independence)
// Under the null hypothesis (e white, independent of u) each normalised correlation is
// asymptotically N(0, 1/N), so the per-lag 99 % band is +-z_0.995 / sqrt(N) (`bound_99`, what
// resid draws). For the cross-correlation, when neither e nor u is white the variance is
// P / N with P = sum_{|k| <= M} r_e(k) r_u(k) (Ljung 16.71), used for `cross_bound_99`.
// Negative lags of r_eu (the residual leads the input) reveal output feedback.
// Pass/fail: a test over M (or 2M + 1) lags at 99 % per lag would fail a white residual in
// 1 - 0.99^M of the cases (22 % for M = 25); the pass decision therefore uses the simultaneous
// 99 % band (Sidak: per-lag level 0.99^(1/m) for m lags), `simultaneous_bound_99`, so a model
// whose residuals really are white fails at most 1 % of the time.
#include <cstddef>
#include <vector>

namespace teletune::ident {

struct ResidualOptions {
  int lags = 25;             ///< M, as resid's default
  double confidence = 0.99;  ///< level of the bands, (0, 1)
  /// Throws UsageError naming the offending field.
  void validate() const;
};

struct ResidualAnalysis {
  int lags = 0;
  std::size_t samples = 0;
  double bound_99 = 0;               ///< per-lag band of r_e: z / sqrt(N)
  double cross_bound_99 = 0;         ///< per-lag band of r_eu: z sqrt(P / N)
  double simultaneous_bound_99 = 0;  ///< r_e band over lags 1..M jointly (Sidak)
  double cross_simultaneous_bound_99 = 0;  ///< r_eu band over -M..M jointly
  std::vector<double> autocorrelation;    ///< r_e(0..M), r_e(0) = 1
  std::vector<double> cross_correlation;  ///< r_eu(-M..M): index tau + M
  double max_autocorrelation = 0;  ///< max |r_e(tau)|, tau = 1..M
  double max_cross_correlation = 0;  ///< max |r_eu(tau)|, |tau| <= M
  int autocorrelation_outside = 0;   ///< lags 1..M outside bound_99
  int cross_correlation_outside = 0;  ///< lags -M..M outside cross_bound_99
  bool whiteness_pass = false;      ///< every |r_e(tau)|, tau = 1..M, within the simultaneous band
  bool independence_pass = false;   ///< every |r_eu(tau)| within the simultaneous cross band
};

/// Standard normal quantile Phi^-1(p), p in (0, 1) (bisection on erfc, ~1e-15).
double normal_quantile(double p);

/// The analysis of residual e against input u (same length, at least 2 (M + 1) samples).
/// Throws InputError for lengths that do not fit, UsageError for bad options.
ResidualAnalysis analyse_residuals(const std::vector<double>& u, const std::vector<double>& e,
                                   const ResidualOptions& options = {});

}  // namespace teletune::ident
