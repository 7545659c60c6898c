#pragma once
// A sampled haptic display rendering a linear virtual wall (Colgate and Brown 1994):
//   device      m x'' + b x' = f_h - f_a                       (mass, physical damping)
//   wall        c_k = K x_k + B v_k                            (x_k = x(kT), v_k the velocity estimate)
//   actuation   f_a = F(s) [ZOH{u_k}],  u_k = sum_i g_i c_{k-i}  (g: computation delay, dead time, FIR)
// The velocity estimate is the backward difference v_k = (x_k - x_{k-1}) / T or the runtime's
// dirty derivative (control::DirtyDerivative, Tustin of wc s / (s + wc)). The wall is linear and
// bilateral (no unilateral contact switch). Positions are exact unless `quantum` > 0: then the
// controller reads the encoder count's position q(x) = Delta floor(x / Delta) (Delta in m per count,
// the quantisation interval, as Simulink's Quantizer block and Abbott and Okamura's Delta; a
// counts-per-metre resolution N is Delta = 1/N), and the device has Coulomb friction fc
// (m x'' + b x' + fc sgn x' = f_h - f_a), the friction that pays for quantisation (zwidth.hpp).
#include <string>
#include <vector>

namespace teletune::haptic {

enum class VelocityEstimate {
  kBackwardDifference,  ///< v_k = (x_k - x_{k-1}) / T
  kDirtyDerivative,     ///< v_k = a v_{k-1} + beta (x_k - x_{k-1}), Tustin of wc s/(s + wc) (appendix A.9)
};
const char* to_string(VelocityEstimate v);

/// The actuator between the commanded force u_k and the force on the device: an optional
/// continuous filter F(s) after the ZOH, or a discrete FIR at the sample time, and a dead time in
/// whole samples (the tuning file's "actuator" section, dead_time_samples at its sample_time).
struct ActuatorModel {
  std::vector<double> numerator;    ///< F(s), descending powers of s; empty = no filter (F = 1)
  std::vector<double> denominator;  ///< descending powers of s, degree > numerator's (strictly proper)
  std::vector<double> fir_taps;     ///< F(z) = sum_i taps_i z^-i at T instead of F(s); empty = none
  int dead_samples = 0;             ///< dead time [samples of T], >= 0
};

struct HapticDevice {
  double mass = 0.1;         ///< m > 0 [kg]
  double damping = 1.0;      ///< physical damping b > 0 [N s/m]
  double sample_time = 1e-3; ///< T > 0 [s]
  VelocityEstimate velocity = VelocityEstimate::kBackwardDifference;
  double velocity_cutoff = 0.0;  ///< wc > 0 of the dirty derivative [rad/s] (unused for backward difference)
  int compute_delay = 0;         ///< computation delay [samples], >= 0: u_k uses c_{k - n}
  double quantum = 0.0;          ///< encoder quantisation interval Delta [m per count], >= 0; 0 = exact
  double coulomb_friction = 0.0; ///< Coulomb friction fc of the device [N], >= 0
  ActuatorModel actuator;

  /// Empty when valid, else the first problem ("mass must be > 0 (got -1)").
  std::string validate() const;
};

/// The coefficients of the dirty derivative V(z) = beta (z - 1) / (z - a) for cut-off wc at T.
struct DirtyDerivativeCoefficients {
  double beta = 0, a = 0;
};
DirtyDerivativeCoefficients dirty_derivative_coefficients(double cutoff, double sample_time);

}  // namespace teletune::haptic
