#pragma once
// Private: the sampled virtual-wall loop of device.hpp assembled once, evaluated in the frequency
// domain (passivity) and as a closed-loop state-space matrix (stability).
#include <complex>
#include <vector>

#include <Eigen/Dense>

#include "teletune/haptic/device.hpp"

namespace teletune::haptic::detail {

using cplx = std::complex<double>;

/// The actuation at z = e^{j theta} of the command u_k = z^k.
struct Actuation {
  cplx gbar;       ///< sample average of f_a over [kT, (k+1)T], per unit u_k (delays and filters included)
  double rho = 0;  ///< int_0^T |f_a(kT + s) - fbar_k|^2 ds, per unit |u_k|^2 [s]
  cplx v;          ///< velocity estimate V(z) [1/s]
};

class SampledLoop {
 public:
  explicit SampledLoop(const HapticDevice& dev);  // dev valid
  Actuation at(double theta) const;
  /// Closed-loop transition matrix of the state [x, x', xi (filter), x_{k-1}, v_{k-1}, c_{k-1..k-M}].
  Eigen::MatrixXd closed_loop(double K, double B) const;
  const HapticDevice& device() const { return dev_; }
  /// Impulse responses from the controller's position input to the sample-averaged actuator force
  /// fbar_k (delays, FIR and the filter's sample average): fbar = (K gk + B gb) * x. gb includes
  /// the velocity estimate. Truncated where the filter's and the dirty derivative's tails fall below
  /// 1e-16 of their first term (at most 1e6 samples).
  void position_impulse(std::vector<double>& gk, std::vector<double>& gb) const;

 private:
  HapticDevice dev_;
  int na_ = 0;                      // actuator filter order (0 = none)
  Eigen::MatrixXd Aa_, Phia_;       // filter: xi' = Aa xi + Ba u, f = Ca xi
  Eigen::VectorXd Ba_, Gama_;
  Eigen::RowVectorXd Ca_;
  std::vector<Eigen::RowVectorXd> E_;  // Ca e^{Aa s_q} at the quadrature nodes
  std::vector<double> gam_, wq_;       // Ca Gamma(s_q), weights (sum T)
  std::vector<double> g_;              // u_k = sum_i g_i c_{k-i} (delays, FIR)
  Eigen::MatrixXd Phi_;                // device + filter under ZOH over T
  Eigen::VectorXd Gam_;
  double vb_ = 0, va_ = 0;             // v_k = va v_{k-1} + vb (x_k - x_{k-1})
};

}  // namespace teletune::haptic::detail
