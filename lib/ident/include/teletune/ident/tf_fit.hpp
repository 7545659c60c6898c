#pragma once
// Continuous low-order models of the actuator input filter (thesis (6.11)-(6.12)):
//   first order   G1(s) = K / (s + p)                         (pole at -p, p > 0)
//   second order  G2(s) = (b1 s + b0) / (s^2 + a1 s + a0)      (a1, a0 > 0: stable)
//   third order   G3(s) = (b2 s^2 + b1 s + b0) / (s^3 + a2 s^2 + a1 s + a0)
//                 (not in the thesis: the next candidate of the order selection; fitted in the
//                 stable parameterisation (s + c)(s^2 + a s + b), c, a, b > 0)
// fitted by output error in the time domain on the zero-order-hold discretisation:
//   x[k+1] = Ad x[k] + Bd u[k - d],  yhat[k] = C x[k],  x[0] = 0,
//   (Ad, Bd) from expm([[A, B], [0, 0]] T)  (exact for a piecewise-constant input),
//   minimise sum_k (y[k] - yhat[k])^2 over the continuous parameters with Ceres
//   (Levenberg-Marquardt, automatic derivatives through the discretisation and the simulation).
// Why output error rather than a coherence-weighted fit of the Welch estimate: the torque
// reference really is held constant over each sample, so the ZOH model has no discretisation
// error; white measurement noise on the output leaves the estimate consistent; the criterion is
// exactly the residual behind the reported fit percentage and the dead-time search; and no
// window-leakage bias or segment-length resolution limit enters the parameters. Coherence is
// still computed and used to flag the band where the empirical response is unreliable.
#include <complex>
#include <functional>
#include <string>
#include <vector>

namespace teletune::ident {

/// Continuous transfer function, coefficients in descending powers of s, den monic.
/// Orders 1 (num {K}, den {1, p}), 2 (num {b1, b0}, den {1, a1, a0}) and 3 (num {b2, b1, b0},
/// den {1, a2, a1, a0}) are supported.
struct ContinuousTf {
  std::vector<double> num, den;
  int order() const { return static_cast<int>(den.size()) - 1; }
  std::complex<double> operator()(std::complex<double> s) const;
  /// G(0); NaN if den(0) == 0.
  double dc_gain() const;
  /// Roots of den, sorted by imaginary part descending, then real part descending (closed form
  /// for orders 1-2; order 3: companion-matrix eigenvalues polished by Newton steps).
  std::vector<std::complex<double>> poles() const;
  /// Smallest w > 0 (rad/s) with |G(jw)| = |G(0)| / sqrt(2) (closed form; order 3: the smallest
  /// positive root of a cubic in w^2); inf if none.
  double bandwidth_3db() const;
  /// Output of the ZOH discretisation at sample time T with dead time d (samples).
  std::vector<double> simulate_zoh(const std::vector<double>& u, double sample_time, int delay) const;
  /// Frequency response of the ZOH discretisation with dead time, z = e^{j w T}:
  /// z^-d C (zI - Ad)^-1 Bd — what an empirical estimate from the sampled data measures.
  std::vector<std::complex<double>> response_zoh(const std::vector<double>& omega,
                                                 double sample_time, int delay) const;
};

/// First-order model K/(s + p).
ContinuousTf first_order(double K, double p);
/// Second-order model (b1 s + b0)/(s^2 + a1 s + a0).
ContinuousTf second_order(double b1, double b0, double a1, double a0);
/// Third-order model (b2 s^2 + b1 s + b0)/(s^3 + a2 s^2 + a1 s + a0).
ContinuousTf third_order(double b2, double b1, double b0, double a2, double a1, double a0);

struct OeFitOptions {
  int max_iterations = 200;            ///< Levenberg-Marquardt iterations per start
  double function_tolerance = 1e-12;   ///< relative change of the cost
  double parameter_tolerance = 1e-12;  ///< relative change of the parameters
  double gradient_tolerance = 1e-14;
  bool multi_start = true;  ///< also start from generic guesses, keep the lowest cost
  /// With multi_start on a log longer than twice this, the starts compete on the first this many
  /// samples and only the winner's optimum is refined on the whole log (the answer is the
  /// whole-log optimum of the best basin; one whole-log fit instead of four). 0: every start on
  /// the whole log.
  std::size_t start_selection_samples = 131072;
  void validate() const;
};

struct OeFitResult {
  ContinuousTf tf;
  double sse = 0;          ///< sum of squared output errors at the optimum
  int iterations = 0;      ///< LM iterations of the winning start
  bool converged = false;  ///< Ceres reported convergence (not merely an iteration cap)
  std::string message;     ///< Ceres' termination message
};

/// Equation-error (ARX) estimate of the discrete model at delay d, mapped to continuous
/// parameters through z = e^{sT}; used as the starting point of the output-error fit.
/// Returns false if the ARX poles do not map to a stable continuous model.
bool arx_initial_guess(const std::vector<double>& u, const std::vector<double>& y,
                       double sample_time, int delay, int order, ContinuousTf& guess);

/// Output-error fit of order 1, 2 or 3 at a given dead time. Throws ComputationError if no start
/// gives a finite cost.
OeFitResult fit_output_error(const std::vector<double>& u, const std::vector<double>& y,
                             double sample_time, int delay, int order,
                             const OeFitOptions& options = {});
/// Same from one given starting model (no other starts).
OeFitResult fit_output_error_from(const std::vector<double>& u, const std::vector<double>& y,
                                  double sample_time, int delay, const ContinuousTf& start,
                                  const OeFitOptions& options = {});

/// Asymptotic covariance of the output-error parameters at a fitted model (Ljung 9.17):
///   cov(q) = sigma^2 (J^T J)^-1,  sigma^2 = SSE / (N - k),
/// J the Jacobian of the simulated output with respect to q (order 1: {K, p}; order 2:
/// {b1, b0, a1, a0}; order 3: {b2, b1, b0, a2, a1, a0}), white output noise assumed. Row-major k x k; empty if J^T J is singular.
std::vector<double> oe_covariance(const std::vector<double>& u, const std::vector<double>& y,
                                  double sample_time, int delay, const ContinuousTf& model);

/// Standard deviations by the delta method: sd of f(q) = sqrt(g^T C g), g the central-difference
/// gradient of f at the model's parameters (relative step 1e-6). NaN if C is empty.
double delta_method_std(const ContinuousTf& model, const std::vector<double>& covariance,
                        const std::function<double(const ContinuousTf&)>& f);

}  // namespace teletune::ident
