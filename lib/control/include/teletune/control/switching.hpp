#pragma once
// Switching terms of sliding mode control: the discontinuous sign and its continuous
// approximations (3.49) saturation sigma/phi clipped to [-1, 1] and (3.50) sigmoid
// sigma / (|sigma| + phi). phi > 0 is the boundary-layer width (units of sigma).
#include <cmath>

namespace teletune::control {

enum class Switching : int { kSign = 0, kSaturation = 1, kSigmoid = 2 };

inline double switching(Switching kind, double sigma, double phi) noexcept {
  switch (kind) {
    case Switching::kSign:
      return sigma > 0.0 ? 1.0 : (sigma < 0.0 ? -1.0 : 0.0);
    case Switching::kSaturation: {
      double r = sigma / phi;
      return r > 1.0 ? 1.0 : (r < -1.0 ? -1.0 : r);
    }
    case Switching::kSigmoid:
      return sigma / (std::fabs(sigma) + phi);
  }
  return 0.0;
}

}  // namespace teletune::control
