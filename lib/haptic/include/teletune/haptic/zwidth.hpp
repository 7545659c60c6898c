#pragma once
// Z-width of a sampled haptic display (Colgate and Brown 1994): the virtual-wall stiffness K and
// damping B it renders passively, or (criterion stability) with a stable sampled loop.
//
// Passivity (derived in docs of zwidth.cpp, after Colgate and Schenkel 1997): the human may impose
// any motion; the energy the device absorbs, int (b x'^2 + f_a x') dt, is least for given samples
// when x' = dx_k / T + (fbar_k - f_a(t)) / (2 b) inside each sample, which leaves
//   sum_k [ b dx_k^2 / T + fbar_k dx_k - int_k (f_a - fbar_k)^2 dt / (4 b) ],  dx_k = x_{k+1} - x_k.
// With z = e^{j theta}, C(z) = K + B V(z), Gbar(z) the sample-averaged actuation of u_k = 1 z^k
// (delays and filter included) and rho(z) the intra-sample ripple energy of that actuation, the
// display is passive if and only if for every theta in (0, pi]
//   P(theta) = 2 (b/T)(1 - cos theta) - Re{Gbar C (1 - e^{-j theta})} - rho |C|^2 / (4 b) >= 0.
// Without a filter (Gbar = z^-n, rho = 0) this is Colgate-Schenkel's
// b >= (T/2) Re{(1 - e^{-j theta}) z^-n C} / (1 - cos theta), and for the backward difference with
// no delay Colgate-Brown's b > K T / 2 + |B|. P is concave in (K, B), so the passive region is convex
// and, for each theta, an interval in K (or B) in closed form; the bound is the intersection over
// a theta grid refined about its worst point (relative accuracy ~1e-12 where the worst theta lies
// on the grid (pi, or 0+), ~1e-9 otherwise).
//
// Stability: the loop (device and filter under ZOH discretised exactly by the matrix exponential,
// velocity estimate, delay line) is stable when all closed-loop poles lie inside the unit circle;
// the bound on K (or B) is the first loss of stability on a geometric scan (ratio 1.1) refined by
// bisection to relative 1e-12. A region that is not an interval from 0 reports its first end.
#include <string>
#include <vector>

#include "teletune/haptic/device.hpp"

namespace teletune::haptic {

enum class Criterion { kPassivity, kStability };
const char* to_string(Criterion c);

/// Passivity test function P(theta) of the header comment [N s/m per sample, scaled by 1/(1 - cos theta)]:
/// >= 0 for every theta in (0, pi] iff the wall (K, B) is passive. theta in (0, pi].
double passivity_function(const HapticDevice& dev, double K, double B, double theta);
/// min over the theta grid (refined) of passivity_function; >= 0 means passive.
double passivity_margin(const HapticDevice& dev, double K, double B);

/// Encoder quantisation (HapticDevice::quantum = Delta > 0, Coulomb friction fc): the Coulomb
/// condition  fc - (Delta/2) sum_i |K gk_i + B gb_i| >= 0  [N], with gk, gb the impulse responses
/// from the position to the sample-averaged actuator force (delays, FIR, filter average; gb through
/// the velocity estimate). Derivation (zwidth.cpp): q_k = x_k - e_k (+ a constant), |e_k| <= Delta/2;
/// the linear part on the true positions is P(theta) >= 0, the rest per sample is fc |dx_k| -
/// (h * e)_k dx_k >= 0 when fc >= (Delta/2) ||h||_1. Sufficient; necessary is fc >= (Delta/2)
/// Gbar(-1) C(-1) (a motion across one count at the Nyquist rate); both are Abbott and Okamura's
/// (2005) fc > K Delta / 2 for a spring (B = 0) without delay, and fc >= (Delta/2)(K + 2B/T) for the
/// backward difference with B >= 0. +inf without quantisation.
double quantisation_margin(const HapticDevice& dev, double K, double B);

/// Spectral radius of the closed-loop sampled system with wall (K, B) [-]: stable iff < 1.
double closed_loop_spectral_radius(const HapticDevice& dev, double K, double B);

/// Passivity: passivity_margin >= 0 and quantisation_margin >= 0. Stability: the linear pole test
/// (quantisation is not in it: the loop's poles are those of the exact-position loop).
bool renders(const HapticDevice& dev, double K, double B, Criterion c);

/// Largest K >= 0 such that every wall (K', B), 0 < K' <= K, is rendered (passive / stable);
/// 0 when none is. Infinite when no bound was found below 1e8 (2 b / T).
double k_max(const HapticDevice& dev, double B, Criterion c);
/// Largest B >= 0 such that every (K, B'), 0 <= B' <= B, is rendered; -1 when (K, 0) itself is not.
double b_max(const HapticDevice& dev, double K, Criterion c);

struct ZWidthOptions {
  Criterion criterion = Criterion::kPassivity;
  int points = 41;     ///< boundary points over [0, b_upper] (>= 2)
  double b_upper = 0;  ///< largest B of the boundary [N s/m]; 0 = b_max at K = 0 of the criterion
};

struct ZWidth {
  Criterion criterion = Criterion::kPassivity;
  double k_max_at_b0 = 0;                     ///< [N/m]
  double b_max_at_k0 = 0;                     ///< [N s/m]
  std::vector<std::pair<double, double>> boundary;  ///< (B [N s/m], K_max [N/m])
};
ZWidth z_width(const HapticDevice& dev, const ZWidthOptions& opt = {});

/// The dirty-derivative cut-off in [lo, hi] [rad/s] that maximises b_max at stiffness K: a log
/// scan of `scan_points` cut-offs refined by golden section on log wc (relative 1e-6 in wc).
struct CutoffOptimum {
  double k = 0;                   ///< [N/m]
  double cutoff = 0;              ///< best wc [rad/s]
  double b_max = 0;               ///< b_max at wc [N s/m]
  double b_max_backward = 0;      ///< b_max with the backward difference, for comparison [N s/m]
  double lo = 0, hi = 0;          ///< searched range [rad/s]
  bool at_bound = false;          ///< the optimum is an end of the range (no interior optimum found)
};
CutoffOptimum best_velocity_cutoff(const HapticDevice& dev, double K, Criterion c, double lo, double hi,
                                   int scan_points = 48);

}  // namespace teletune::haptic
