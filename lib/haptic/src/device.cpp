#include "teletune/haptic/device.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Dense>

namespace teletune::haptic {
namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
bool positive(double v) { return std::isfinite(v) && v > 0; }
}  // namespace

const char* to_string(VelocityEstimate v) {
  return v == VelocityEstimate::kBackwardDifference ? "backward_difference" : "dirty_derivative";
}

DirtyDerivativeCoefficients dirty_derivative_coefficients(double wc, double T) {
  // Tustin of wc s / (s + wc), as control::DirtyDerivative (appendix A.9).
  return {2.0 * wc / (2.0 + wc * T), (2.0 - wc * T) / (2.0 + wc * T)};
}

std::string HapticDevice::validate() const {
  if (!positive(mass)) return "mass must be > 0 (got " + num(mass) + " kg)";
  if (!positive(damping)) return "damping must be > 0 (got " + num(damping) + " N s/m)";
  if (!positive(sample_time)) return "sample time must be > 0 (got " + num(sample_time) + " s)";
  if (velocity == VelocityEstimate::kDirtyDerivative && !positive(velocity_cutoff))
    return "the dirty derivative's cut-off must be > 0 (got " + num(velocity_cutoff) + " rad/s)";
  if (compute_delay < 0 || compute_delay > 10000)
    return "computation delay must be in [0, 10000] samples (got " + std::to_string(compute_delay) + ")";
  if (!(std::isfinite(quantum) && quantum >= 0)) return "quantum must be finite and >= 0 (got " + num(quantum) + " m)";
  if (!(std::isfinite(coulomb_friction) && coulomb_friction >= 0))
    return "Coulomb friction must be finite and >= 0 (got " + num(coulomb_friction) + " N)";
  const auto& a = actuator;
  if (a.dead_samples < 0 || a.dead_samples > 10000)
    return "actuator dead time must be in [0, 10000] samples (got " + std::to_string(a.dead_samples) + ")";
  if (a.numerator.empty() != a.denominator.empty())
    return "actuator filter: give both numerator and denominator or neither";
  if (!a.denominator.empty()) {
    if (a.numerator.size() >= a.denominator.size())
      return "actuator filter must be strictly proper (numerator degree < denominator degree)";
    if (a.denominator.size() > 9) return "actuator filter order above 8";
    if (!(std::isfinite(a.denominator.front()) && a.denominator.front() != 0))
      return "actuator filter: leading denominator coefficient must be finite and nonzero";
    for (double c : a.denominator)
      if (!std::isfinite(c)) return "actuator filter: non-finite denominator coefficient";
    for (double c : a.numerator)
      if (!std::isfinite(c)) return "actuator filter: non-finite numerator coefficient";
    if (!a.fir_taps.empty()) return "actuator: give a continuous filter or FIR taps, not both";
    // The analysis needs a stable filter (an unstable F(s) has no frequency response to test).
    const int n = static_cast<int>(a.denominator.size()) - 1;
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i + 1 < n; ++i) C(i, i + 1) = 1.0;
    for (int i = 0; i < n; ++i)
      C(n - 1, i) = -a.denominator[static_cast<std::size_t>(n - i)] / a.denominator.front();
    if (C.eigenvalues().real().maxCoeff() >= 0)
      return "actuator filter is not stable (a pole with real part >= 0)";
  }
  if (a.fir_taps.size() > 10000) return "actuator FIR: more than 10000 taps";
  for (double c : a.fir_taps)
    if (!std::isfinite(c)) return "actuator FIR: non-finite tap";
  return {};
}

}  // namespace teletune::haptic
