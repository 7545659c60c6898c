#pragma once
// The position/force-force (PF-F) impedance scheme of thesis 4.1: master impedance (4.4) and slave
// impedance (4.5) with force scaling kf and position scaling kp over a channel with one-way delay d.
// Its Llewellyn curve (4.15) is
//   Lambda(w) = R(w) - 2 kp kf sin^2(w d),   R(w) = 2 w^2 bs bm / (w^2 bs^2 + (w^2 ms - ks)^2),
// (cos 2wd - 1 = -2 sin^2 wd is evaluated in the sin^2 form: the literal form loses all precision
// near w = 0 and creates spurious crossings), and its lower envelope (4.20) is
//   Lambda_min(w) = R(w) - 2 kp kf.
// Master mass mm and stiffness km do not enter Lambda (4.2.2) and only pass through.
#include <limits>
#include <string>

namespace teletune::network {

/// Parameters of the PF-F scheme (SI units). Masses and dampings must be > 0, stiffnesses >= 0,
/// scalings >= 0, delay >= 0.
struct PffParams {
  double mm = 1.0;   ///< master mass mbar_m [kg]
  double bm = 4.0;   ///< master damping bbar_m [N s/m]
  double km = 0.0;   ///< master stiffness kbar_m [N/m]
  double ms = 1.0;   ///< slave mass mbar_s [kg]
  double bs = 10.0;  ///< slave damping bbar_s [N s/m]
  double ks = 20.0;  ///< slave stiffness kbar_s [N/m]
  double kp = 1.0;   ///< position scaling [-]
  double kf = 0.3;   ///< force scaling [-]
  double d = 0.1;    ///< one-way channel delay [s]
  /// Empty if valid, else a message naming the first bad parameter ("bm must be > 0, got -1").
  std::string validate() const;
};

/// Frequency band classification: `bounded` (0 <= w1 < w2 < inf), `unbounded` (no crossing: d = 0
/// or kp kf = 0), `empty` (no frequency is absolutely stable).
enum class Band { kBounded, kUnbounded, kEmpty };
const char* to_string(Band b);

/// Result of the Llewellyn analysis. Infinite values stand for "none"/"unbounded".
struct StabilityBand {
  double w1 = 0.0;  ///< [rad/s] end of an initial unstable region (0 if none)
  double w2 = std::numeric_limits<double>::infinity();  ///< [rad/s] upper end of the first band
  double w2_envelope = std::numeric_limits<double>::infinity();  ///< (4.22); inf = never reaches 0
  double w_envelope_low = std::numeric_limits<double>::infinity();  ///< lower root of (4.21)
  double ks_bound = std::numeric_limits<double>::infinity();  ///< (4.19); inf for d = 0
  bool early_crossing = false;  ///< Lambda < 0 just after w = 0 (4.18, w^4 term at equality)
  bool envelope_conservative = true;  ///< false when w2 < w2_envelope
  Band band = Band::kUnbounded;
  /// w2 - w1 [rad/s], computed in the local coordinates of the zeros of sin(w d): exact even when
  /// the band is a sliver around k pi/d narrower than the resolution of w (w1 == w2 in double).
  /// +inf for an unbounded band.
  double band_width = std::numeric_limits<double>::infinity();
  /// Certified bound on |w2 - exact w2| beyond the 1e-10 relative refinement: 0 when w2 is refined
  /// on the curve; pi/(2 d) when the delay's period pi/d is below 1e-11 w2, where the curve equals
  /// its envelope at that resolution and w2 = w2_envelope + pi/(2 d) (the exact w2 lies in
  /// (w2_envelope, w2_envelope + pi/d)).
  double w2_uncertainty = 0.0;
  /// Non-null when the analysis cannot be certified in double precision (a dimensionless scale of
  /// the curve outside [1e-120, 1e120], a result outside [1e-250, 1e250], or the rational part
  /// underflowing at a zero of sin(w d)):
  /// the other fields are then meaningless. A static string (why); pff_range_check names options.
  const char* range_error = nullptr;
  /// True when range_error is the search's own cap (kMaxPffEvaluations or its bound on
  /// half-periods), met only near a tangency of the curve (Lambda touching 0): a numerical limit of
  /// the search at representable parameters, not a range refusal (the CLI exits 1, not 2).
  bool search_limit = false;
  int evaluations = 0;  ///< curve evaluations spent (for benchmarks); at most kMaxPffEvaluations
};

/// Hard bound on the curve evaluations of one analyze_pff call (never reached on a certified
/// answer; reaching it sets range_error). The work of analyze_pff is O(1): a few half-periods of
/// the delay term are searched, whatever the parameters.
inline constexpr int kMaxPffEvaluations = 200000;

/// R(w), the rational part of Lambda (w > 0; R(0) = 0 for ks > 0 and 2 bm / bs for ks = 0).
double pff_rational(const PffParams& p, double w) noexcept;
/// Llewellyn curve Lambda(w) of (4.15) in the sin^2 form.
double pff_lambda(const PffParams& p, double w) noexcept;
/// Lower envelope Lambda_min(w) of (4.20).
double pff_lambda_min(const PffParams& p, double w) noexcept;
/// Early-crossing bound on ks (4.19); +inf when d kp kf = 0.
double pff_ks_bound(const PffParams& p) noexcept;
/// Closed-form roots of the envelope biquadratic (4.21): {low, high} in rad/s, both +inf when the
/// envelope never reaches zero.
struct EnvelopeRoots {
  double low = std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
};
EnvelopeRoots pff_envelope_roots(const PffParams& p) noexcept;
/// True when Lambda < 0 just after w = 0: sign of the w^2 coefficient of Lambda (4.18), and of
/// the w^4 coefficient when the w^2 one vanishes (to 1e-12 relative).
bool pff_early_crossing(const PffParams& p) noexcept;

/// Empty when analyze_pff can work in double precision for `p` (the dimensionless scales of the
/// curve, bm/(bs kp kf), bs d/ms, sqrt(ks/ms) d and sqrt(ks ms)/bs, within [1e-120, 1e120], the
/// reported quantities within [1e-250, 1e250]); else a message naming the options
/// involved and why. O(1), no search. analyze_pff may still set range_error for a sliver band
/// whose width underflows (see StabilityBand::range_error); pff_range_message() words that.
std::string pff_range_check(const PffParams& p);
/// Message for a range_error found by analyze_pff (names the options, the reason).
std::string pff_range_message(const PffParams& p, const char* range_error);
/// Message for an analysis that met the search's cap (StabilityBand::search_limit): a numerical
/// limit near a tangency of the Llewellyn curve, with the figures of `b`.
std::string pff_search_limit_message(const PffParams& p, const StabilityBand& b);

/// Test and benchmark hook (process-wide, default on): the crossing search's second-order
/// certificate of near-tangent intervals (pff.cpp). Off, analyze_pff runs the first-order search
/// alone, whose work near a tangency grows as delta^-1/2 (delta the curve's distance from zero);
/// the answers are the same either way. Not for production use.
void pff_set_second_order(bool on) noexcept;
bool pff_second_order() noexcept;

/// Full analysis: w1, w2 of the actual curve, envelope, ks bound, early crossing, band.
/// Guarantee (see pff.cpp): no sign change of Lambda is missed, whatever the delay, except a
/// tangency narrower than 1e-12 relative in w (or two crossings closer than 1e-7 relative where
/// both terms move the same way); crossings are refined to 1e-10 relative.
/// Does not validate `p` (call validate() first); allocation-free.
StabilityBand analyze_pff(const PffParams& p) noexcept;

}  // namespace teletune::network
