#pragma once
// Delay margin of the PF-F two-port (thesis 4.2.1, issue 16): the largest one-way delay d* such
// that for every delay in [0, d*) the network is absolutely stable from w = 0 over at least [0, W].
//
// Derivation (margin.cpp). Lambda(w; d) = R(w) - 2 kp kf sin^2(w d) (4.15), and R does not depend
// on d. A frequency w is first lost at the smallest d > 0 with sin^2(w d) >= R(w) / (2 kp kf):
//   D(w) = asin(sqrt(R(w) / (2 kp kf))) / w      (R(w) <= 2 kp kf),   D(w) = +inf otherwise.
// The network is stable from 0 over [0, W] at delay d iff d < D(w) for every w in (0, W], so the
// set of good delays is the interval [0, d*) with
//   d* = inf over w in (0, W] of D(w)
// whatever the shape of w2(d) (which need not be monotone in d): no monotonicity is assumed.
// As w -> 0, R ~ 2 bm bs w^2 / ks^2 and asin(y) ~ y give D(0+) = sqrt(bm bs / (kp kf)) / ks, the
// (4.19) edge solved for d: for W = 0, d* = D(0+) (lost by an early crossing). d* is a supremum:
// at d = d* the curve touches 0 at the frequency reported.
#include <limits>
#include <string>

#include "teletune/network/pff.hpp"

namespace teletune::network {

struct MarginOptions {
  double band = 0.0;       ///< W: required band [0, W] [rad/s], >= 0
  double rel_tol = 1e-10;  ///< certified relative width of [lower_bound, delay_margin], in [1e-14, 1e-2]
  /// Empty if valid, else a message naming the option.
  std::string validate() const;
};

/// How the required band is lost just above d*.
enum class MarginMechanism {
  kNone,           ///< no delay breaks it (d* = +inf)
  kEarlyCrossing,  ///< Lambda < 0 just after w = 0 (the (4.19) edge): w1 > 0
  kBandEnd,        ///< the curve touches 0 at some w in (0, W]: the band from 0 ends below W
};
const char* to_string(MarginMechanism m);

struct DelayMargin {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double band = 0.0;            ///< W [rad/s]
  double delay_margin = kInf;   ///< d* [s] (upper end of the certified bracket); +inf = none
  double lower_bound = kInf;    ///< certified: d* lies in [lower_bound, delay_margin] [s]
  double frequency = kInf;      ///< where the band is lost at d* [rad/s]: 0 for an early crossing
                                ///< (a minimum of D: flat, so known to ~sqrt(rel_tol) relative)
  MarginMechanism mechanism = MarginMechanism::kNone;
  double early_crossing_delay = kInf;  ///< D(0+) = sqrt(bm bs / (kp kf)) / ks [s]; +inf for ks = 0
  int evaluations = 0;          ///< evaluations of D
  /// Non-null when the scales cannot be handled in double precision (static string, why); the other
  /// fields are then meaningless.
  const char* range_error = nullptr;
};

/// D(w): the smallest delay at which frequency w > 0 is not absolutely stable [s]; +inf if none.
/// p.d is ignored.
double pff_first_unstable_delay(const PffParams& p, double w) noexcept;

/// d* for the required band o.band (p.d ignored), by branch and bound on D over (0, W] with
/// rigorous interval lower bounds (see margin.cpp): d* is certified to o.rel_tol relative.
/// Does not validate p or o (call validate() first).
DelayMargin pff_delay_margin(const PffParams& p, const MarginOptions& o);

}  // namespace teletune::network
