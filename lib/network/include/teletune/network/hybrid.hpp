#pragma once
// General two-port hybrid matrices (4.3) with rational entries and per-entry delays, and the
// criteria of thesis 4.2 on them:
//   Llewellyn absolute stability (corrected 4.12): H11, H22 without RHP poles, imaginary-axis poles
//     simple with real positive residues, and for all w: Re H11 >= 0, Re H22 >= 0,
//     eta(w) = 2 Re H11 Re H22 - Re(H12 H21) - |H12 H21| >= 0;
//   Raisbeck passivity (corrected 4.11): no RHP poles in any entry, imaginary-axis poles simple with
//     R11 >= 0, R22 >= 0, R11 R22 - |R12|^2 >= 0 (R21 = conj R12), and for all w: Re H11 >= 0,
//     Re H22 >= 0, 4 Re H11 Re H22 - (Re H12 + Re H21)^2 - (Im H12 - Im H21)^2 >= 0;
//   scattering (4.13): S = diag(1, -1)(Hn - I)(Hn + I)^-1 with Hn normalised by b0, passive iff
//     ||S||_inf <= 1.
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "teletune/network/pff.hpp"

namespace teletune::network {

using cplx = std::complex<double>;

/// num(s)/den(s) * exp(-delay s); coefficients in descending powers of s (MATLAB's tf order).
struct RationalTF {
  std::vector<double> num{0.0};
  std::vector<double> den{1.0};
  double delay = 0.0;  ///< [s]
  cplx at(double w) const noexcept;  ///< value at s = j w
  /// Empty if valid; else why (all-zero denominator, improper, non-finite, negative delay).
  std::string validate() const;
  /// Poles (roots of den) after cancelling leading zeros.
  std::vector<cplx> poles() const;
  /// Residue at a simple pole p.
  cplx residue(cplx pole) const;
  bool is_zero() const;
};

struct HybridMatrix {
  RationalTF h11, h12, h21, h22;
  /// The PF-F matrix (4.6)-(4.9).
  static HybridMatrix from_pff(const PffParams& p);
  /// The ideal transparent matrix (4.25), with the channel delay d on the off-diagonal terms.
  static HybridMatrix ideal(double d);
  void at(double w, cplx& H11, cplx& H12, cplx& H21, cplx& H22) const noexcept;
  double max_delay() const noexcept;
};

/// Pole conditions 1-2 of Llewellyn (on H11, H22) or Raisbeck (all entries).
struct PoleCheck {
  bool ok = true;
  std::string reason;  ///< why it fails
};
PoleCheck llewellyn_pole_conditions(const HybridMatrix& h);
PoleCheck raisbeck_pole_conditions(const HybridMatrix& h);

/// eta(w) of the corrected (4.12).
double llewellyn_eta(const HybridMatrix& h, double w) noexcept;
/// Llewellyn test function: min(Re H11, Re H22, eta) (only its sign matters); >= 0 means
/// absolutely stable at w.
double llewellyn_margin(const HybridMatrix& h, double w) noexcept;
/// Numerical envelope 2 Re H11 Re H22 - 2 |H12 H21|.
double llewellyn_envelope(const HybridMatrix& h, double w) noexcept;
/// Raisbeck test function min(Re H11, Re H22, 4 Re H11 Re H22 - ...).
double raisbeck_margin(const HybridMatrix& h, double w) noexcept;
/// Largest singular value of S(jw), normalised by b0 [N s/m].
double scattering_gain(const HybridMatrix& h, double w, double b0) noexcept;

/// Search grid of the general (non-PF-F) analysis.
struct GridOptions {
  double wmin = 0.0;  ///< [rad/s]; 0 = derived from the entries' poles/zeros (1e-3 x smallest)
  double wmax = 0.0;  ///< [rad/s]; 0 = derived (1e3 x largest pole/zero, and >= 20 pi / delay)
  int points_per_decade = 200;
  /// Extra linear refinement so that at least this many samples fall in each period pi/delay
  /// of the delay terms.
  int samples_per_delay_period = 16;
};

struct HybridStability {
  PoleCheck poles;
  double w1 = 0.0;
  double w2 = std::numeric_limits<double>::infinity();
  double w2_envelope = std::numeric_limits<double>::infinity();
  Band band = Band::kUnbounded;
  bool envelope_conservative = true;
  double wmin = 0, wmax = 0;  ///< grid used
};

/// Llewellyn band of a general hybrid matrix, by a grid scan (resolution from GridOptions) with
/// TOMS 748 refinement of every bracketed sign change to 1e-10 relative. "unbounded" means no
/// crossing up to wmax.
HybridStability analyze_hybrid(const HybridMatrix& h, const GridOptions& g = {});

struct PassivityResult {
  PoleCheck poles;
  bool raisbeck_ok = true;
  double raisbeck_worst_w = 0.0;      ///< [rad/s] where the Raisbeck margin is most negative
  double raisbeck_worst_value = 0.0;  ///< its value there (>= 0 everywhere when passive)
  double scattering_norm = 0.0;       ///< sup_w sigma_max(S(jw)) over the grid, refined
  double scattering_worst_w = 0.0;
  bool passive = true;                ///< pole conditions and Raisbeck for all w on the grid
  double wmin = 0, wmax = 0;
};
PassivityResult analyze_passivity(const HybridMatrix& h, double b0, const GridOptions& g = {});

/// The grid a general analysis uses (exposed for curves and tests).
std::vector<double> analysis_grid(const HybridMatrix& h, const GridOptions& g);

}  // namespace teletune::network
