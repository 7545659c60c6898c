#pragma once
// Levant's arbitrary-order robust exact differentiator (thesis appendix A, (A.4)-(A.6), (A.12);
// recursive form of A. Levant, "Higher-order sliding modes, differentiation and output-feedback
// control", Int. J. Control 76(9-10), 2003). Real-time: step() is noexcept and allocation-free.
//
// Continuous form, n = order, sigma_0 = z_0 - f:
//   z_0' = nu_0,  nu_0 = -lambda_n L^{1/(n+1)} |z_0 - f|^{n/(n+1)} sign(z_0 - f) + z_1
//   z_i' = nu_i,  nu_i = -lambda_{n-i} L^{1/(n+1-i)} |z_i - nu_{i-1}|^{(n-i)/(n+1-i)}
//                        sign(z_i - nu_{i-1}) + z_{i+1}                      (0 < i < n)
//   z_n' = -lambda_0 L sign(z_n - nu_{n-1})
// with L >= sup |f^(n+1)| and Levant's standard coefficients (indexed from the sign term up)
//   lambda_0..5 = 1.1, 1.5, 2, 3, 5, 8.
// For n = 1 this is the super-twisting differentiator (A.4) with 1.5 sqrt(L) and 1.1 L.
// Note: Table A.1 of the thesis prints, for order 1, Levant's two values in the opposite order (1.1
// on the square-root term); its order-2 set (1.1, 2, 5 from the z_0 row) is not a permutation of
// Levant's (2, 1.5, 1.1). By default this class uses Levant's published values, which satisfy the
// convergence theorem; LevantConfig::row_lambda runs any other set (e.g. Table A.1's).
// Discretisation (Livne & Levant 2014): explicit Euler with step tau = dt/substeps plus the
// Taylor terms of the integrator chain, the sample f held over the substeps. After convergence
// |z_k - f^(k)(t)| = O(L dt^{n+1-k}) at the sampling instants (plain Euler would leave a bias
// dt f^(k+1)/2 on every z_k, k < n). step(f_k) integrates the state from t_k to t_{k+1};
// estimate() reports the state at t_k (the sample time of the f_k just given) so that the
// estimates carry no time shift.
#include <array>
#include <vector>

#include "teletune/control/common.hpp"

namespace teletune::control {

struct LevantConfig {
  int order = 2;           ///< n: highest derivative estimated, 1..5
  double lipschitz = 1.0;  ///< L > 0: bound on |f^(order+1)| [units of f / s^(order+1)]
  double dt = 0.004;       ///< sample time [s], > 0
  int substeps = 1;        ///< Euler substeps per sample, >= 1
  /// Explicit coefficients by row, as Table A.1 prints them: row_lambda[i] multiplies L^{1/(n+1-i)}
  /// in the z_i equation (row 0 = the z_0 equation, row n = the sign term), i = 0..order; each
  /// finite and > 0. All zero (the default): Levant's standard values, row_lambda[i] =
  /// levant_standard_lambda(order - i). Entries above `order` are ignored.
  std::array<double, 6> row_lambda{};
};

/// Levant's standard coefficient lambda_j (j = 0 on the sign term), j = 0..5.
double levant_standard_lambda(int j) noexcept;

class LevantDifferentiator {
 public:
  static constexpr int kMaxOrder = 5;

  /// Throws std::invalid_argument naming the field if the config is out of range.
  explicit LevantDifferentiator(const LevantConfig& config);

  /// z_0 = f0, higher derivatives 0. Before the first reset, the first valid step() does this.
  void reset(double f0) noexcept;
  /// One sample f(t_k). Non-finite f: kNonFiniteInput, state untouched.
  StepStatus step(double f) noexcept;
  /// z_k ~ f^(k)(t_k) at the time of the last sample given, k = 0..order; NaN if k is out of
  /// range.
  double estimate(int k) const noexcept;

  const LevantConfig& config() const noexcept { return config_; }

 private:
  LevantConfig config_;
  double h_ = 0.0;                           // Euler step dt/substeps
  std::array<double, kMaxOrder + 1> gain_{};  // lambda L^{1/(n+1-i)} on row i
  std::array<double, kMaxOrder + 1> power_{};  // (n-i)/(n+1-i) on row i
  std::array<double, kMaxOrder + 1> z_{};    // integrated state, valid at t_{k+1}
  std::array<double, kMaxOrder + 1> out_{};  // reported estimate, valid at t_k
  bool primed_ = false;
};

/// Offline helper: out[k][i] = z_k after sample f[i] (reset to f[0] first), k = 0..order.
/// Non-finite samples are skipped (the estimate is held). Empty input gives order+1 empty rows.
std::vector<std::vector<double>> differentiate_levant(const std::vector<double>& f,
                                                      const LevantConfig& config);

}  // namespace teletune::control
