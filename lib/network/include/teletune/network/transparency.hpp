#pragma once
// Transparency of a two-port (thesis 2.1.2 and 4.3) against an environment Ze = be + ke / s:
//   transmitted impedance (4.28)  Zt = H11 - H12 Ze (1 + H22 Ze)^-1 H21,
//   force fidelity        (4.31)  Kt = H12 - (H11 / H21)(H22 + 1 / Ze),
//   Zt,max = lim Ze->inf Zt = H11 - H12 H21 / H22,   Zt,min = lim Ze->0 Zt = H11,   (2.2)
//   Z-width (2.1) = 1/(wmax - wmin) * integral_wmin^wmax | log10|Zt,max| - log10|Zt,min| | dw
// (decades; trapezoidal rule on the grid, which is log-spaced: dense enough that the integral
// converges, see the test).
#include <vector>

#include "teletune/core/frd.hpp"
#include "teletune/network/hybrid.hpp"

namespace teletune::network {

struct Environment {
  double be = 100.0;  ///< [N s/m]
  double ke = 6e5;    ///< [N/m]
  cplx at(double w) const noexcept { return cplx(be, -ke / w); }
};

cplx transmitted_impedance(const HybridMatrix& h, const Environment& e, double w) noexcept;
cplx force_fidelity(const HybridMatrix& h, const Environment& e, double w) noexcept;
cplx zt_max(const HybridMatrix& h, double w) noexcept;
cplx zt_min(const HybridMatrix& h, double w) noexcept;
/// Z-width over the given grid (ascending), in decades.
double z_width(const HybridMatrix& h, const std::vector<double>& w);

/// The responses of `teletune transparency` on a grid w [rad/s]: Zt (4.28), Kt (4.31), Zt,max,
/// Zt,min (2.2) and the environment Ze [N s/m; Kt in -].
struct TransparencyResponse {
  std::vector<double> w;
  std::vector<cplx> zt, kt, zt_max, zt_min, ze;
};
TransparencyResponse transparency_response(const HybridMatrix& h, const Environment& e, const std::vector<double>& w);
/// As an FRD (teletune/core/frd.hpp, continuous: sample_time 0, no coherence): the primary response
/// Zt(jw) [N s/m, force per velocity], the named extras Kt [-], Zt_max, Zt_min and Ze [N s/m].
FrdData to_frd(const TransparencyResponse& r);

}  // namespace teletune::network
