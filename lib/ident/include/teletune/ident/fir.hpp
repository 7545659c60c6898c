#pragma once
// FIR model of the actuator input filter (thesis (6.10)), fitted by linear least squares:
//   y[k] = sum_{i=0}^{n-1} h_i u[k - d - i]      (d = dead time in samples; u[k<0] = 0)
// For an FIR the equation error is the output error, so the least-squares taps also minimise
// the simulation residual that the fit percentage measures.
#include <complex>
#include <utility>
#include <vector>

namespace teletune::ident {

struct FirModel {
  int delay = 0;              ///< dead time d in samples
  std::vector<double> taps;   ///< h_0 .. h_{n-1} (coefficients of z^-(d+i))
  /// Standard deviations of the taps, sigma sqrt(diag (Phi^T Phi)^-1) with sigma^2 the residual
  /// variance SSE / (rows - n) (white-residual assumption); empty unless fitted by fit_fir.
  std::vector<double> tap_std;
  /// The first lag d + i whose tap differs from 0 at the two-sided level z (|h_i| > z sd_i),
  /// -1 if none: the FIR's own dead time in samples. Needs tap_std.
  int first_significant_lag(double z) const;
  double dc_gain() const;     ///< sum of the taps
  /// Simulated output for input u (zero before the log starts).
  std::vector<double> simulate(const std::vector<double>& u) const;
  /// Frequency response e^{-j w T d} sum_i h_i e^{-j w T i} at each w (rad/s).
  std::vector<std::complex<double>> response(const std::vector<double>& omega,
                                             double sample_time) const;
};

/// Least-squares taps (Householder QR on the regressor matrix, rows k >= d + n - 1).
/// Throws InputError if the data are too short and ComputationError if the regressors are
/// rank deficient (e.g. a constant input).
FirModel fit_fir(const std::vector<double>& u, const std::vector<double>& y, int delay, int taps);

/// How far an FIR's gain reaches beyond the band its input excites (issue 15: "taps that
/// explode"). The least-squares taps are determined by the data only where the input has power;
/// on a slow, oversampled excitation the fit is free to trade large alternating taps (a
/// differentiator's h_0 - h_1 + ...) for a better match inside the excited band, and the model's
/// gain at the frequencies the input never excites grows without any support in the data (the
/// XL330 chirp: taps [-25.6, 9.4, 8.6, 51.5, -43.1], DC gain 0.74, gain 121 at Nyquist).
///   excited band  B = the fewest bins of the input's Welch density Sxx that hold `power_fraction`
///                 of its power (largest first; 0.99: the 99 % "occupied bandwidth" of ITU-R
///                 SM.328), each bin standing for [w_k - dw/2, w_k + dw/2], and the DC bin when
///                 the input's mean, as a density mean^2 / df over one bin (`mean_density`; the
///                 Welch segments are detrended, the FIR has no intercept), is at least the
///                 smallest density B holds: the mean then excites the DC gain as well as B's
///                 weakest bin excites its frequency. The mean does not count towards the fraction,
///                 so a large offset does not shrink the band of the input's variation;
///   peak_gain     = max over [0, pi/T] of |H(e^{jwT})| (the H-inf norm; <= l1_norm = sum |h_i|);
///   excited_gain  = max of |H| over B;       ratio = peak_gain / excited_gain (>= 1).
/// The maxima are taken on a grid of spacing delta (in wT) with (n - 1) delta / 2 <= 0.02, so by
/// Bernstein's inequality (|H'| <= (n - 1) max |H| for a trigonometric polynomial of degree n - 1)
/// each is within 2 % of the true maximum over its set.
struct FirGainCheck {
  double l1_norm = 0;         ///< sum |h_i|
  double peak_gain = 0;       ///< max |H| over [0, pi/T]
  double peak_omega = 0;      ///< rad/s where peak_gain is reached
  double excited_gain = 0;    ///< max |H| over the excited band
  double excited_omega = 0;   ///< rad/s where excited_gain is reached
  double ratio = 0;           ///< peak_gain / excited_gain (inf if excited_gain is 0)
  double power_fraction = 0;  ///< share of the input power the band holds (>= the one asked)
  /// The excited band as disjoint intervals [w_lo, w_hi] rad/s (merged adjacent bins).
  std::vector<std::pair<double, double>> excited_band;
};

/// The check above for the taps of m (its delay does not change |H|), from the input's Welch
/// density Sxx on the uniform grid omega = 0 .. pi/T (CrossSpectrum::omega, Sxx). Throws
/// UsageError if omega and Sxx differ in length or have fewer than 2 bins, if power_fraction is
/// not in (0, 1], if Sxx has no power or mean_density is negative.
FirGainCheck fir_gain_check(const FirModel& m, const std::vector<double>& omega,
                            const std::vector<double>& Sxx, double sample_time, double power_fraction,
                            double mean_density = 0);

/// Fit as MATLAB reports it: 100 (1 - ||y - yhat|| / ||y - mean(y)||) percent.
double fit_percent(const std::vector<double>& y, const std::vector<double>& yhat);

}  // namespace teletune::ident
