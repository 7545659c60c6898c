#pragma once
// FIR model of the actuator input filter (thesis (6.10)), fitted by linear least squares:
//   y[k] = sum_{i=0}^{n-1} h_i u[k - d - i]      (d = dead time in samples; u[k<0] = 0)
// For an FIR the equation error is the output error, so the least-squares taps also minimise
// the simulation residual that the fit percentage measures.
#include <complex>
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

/// Fit as MATLAB reports it: 100 (1 - ||y - yhat|| / ||y - mean(y)||) percent.
double fit_percent(const std::vector<double>& y, const std::vector<double>& yhat);

}  // namespace teletune::ident
