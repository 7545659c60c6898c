#include "teletune/network/pff.hpp"

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdint>
#include <numbers>

#include <boost/math/tools/toms748_solve.hpp>
#include <fmt/format.h>

namespace teletune::network {

// ---------------------------------------------------------------------------------------------
// How the crossing search cannot miss a sign change (the guarantee promised in pff.hpp).
//
// The search runs on the dimensionless curve: with x = w d, Lambda(w) / (kp kf) = L(x),
//   L(x) = R(x) - 2 sin^2 x,   R(x) = 2 g / (1 + t^2),   t = x / B - Q X0 / x,
//   g = bm / (bs kp kf),  B = bs d / ms,  X0 = sqrt(ks / ms) d,  Q = sqrt(ks ms) / bs,
// so that the sign of Lambda depends on three numbers of moderate size instead of seven parameters
// spanning up to 600 decades (each product of them is formed with a wide exponent, see Wide).
// Write L = A - S with A = R (unimodal: increasing up to X0, decreasing after) and S = 2 sin^2 x.
// The zeros x_k = k pi of sin split (0, inf) into "humps"; at every x_k (k >= 1) L = R(x_k) > 0, so
// every negative region lies strictly inside one hump and the humps can be searched in order.
// Each hump is searched as two half-periods ("pieces") in local coordinates u = x - x_k about the
// nearer zero x_k, where S = 2 sin^2 u is exact: a stable sliver |u| < sqrt(R(x_k) / 2) around x_k
// is found however narrow (relative width 1e-28 at ks = 1e30), where sin(k pi) evaluated in double
// (1e-16, not 0) would hide it. On hump 0 the curve is divided by x^2 > 0 (same sign), so that the
// start x = 0 is not a root:
//   A~ = R / x^2 = 2 g / (x^2 + ((x^2 - X0^2) / B)^2)   (unimodal in x),
//   B~ = 2 sinc^2 x                                    (decreasing on [0, pi]).
// Every piece is cut at the break points of A (X0, or the peak of A~), so that A and S are both
// monotone on each sub-piece. On any sub-interval [p, q] of one,
//   min A - max S <= L <= max A - min S,   with the extrema at the endpoints,
// a rigorous bound. A piece is searched left to right by bisection: a sub-interval whose bound
// has the sign of L at its left end is certified sign-constant; a sub-interval whose right end
// has the other sign contains the first crossing, and when A and S move in opposite directions on
// it L is monotone there, so that crossing is unique and refined by TOMS 748. Only a tangency
// (L touching zero) narrower than 1e-12 relative, or where both terms move the same way two
// crossings closer than 1e-7 relative (a near-tangency), can go unseen.
//
// Why the work is bounded (a few pieces, whatever the parameters). The envelope R - 2 is positive
// exactly on (x_low, x_high). Pieces inside it are certified without evaluation (R > 2 >= S). Every
// hump whose midpoint lies outside it has L(mid) = R(mid) - 2 < 0. Hence: with L > 0 after 0 the
// first negative point is at the latest the first midpoint outside the envelope, i.e. in hump 0 or
// 1, or, past a skip over the envelope, in the hump holding x_high or the next; with an early
// crossing, L(pi) = R(pi) > 0 puts w1 in hump 0 and the same argument bounds w2. At most about ten
// pieces are searched (kMaxPieces is a hard stop, never reached). When the skip lands beyond
// 1e11 periods (pi < 1e-11 x_high) the curve equals its envelope at the resolution of w: the exact
// crossing lies in (x_high, x_high + pi) (L > 0 up to x_high, L < 0 at the next midpoint), and
// w2 = (x_high + pi/2) / d is certified to pi/(2d), below 1e-10 relative (w2_uncertainty).
// ---------------------------------------------------------------------------------------------

namespace {

std::atomic<bool> g_second_order{true};

constexpr double kPi = std::numbers::pi;
constexpr double kHalfPi = std::numbers::pi / 2;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinRelWidth = 1e-12;
constexpr double kBracketRelWidth = 1e-7;
constexpr int kMaxDepth = 80;
constexpr int kMaxPieces = 64;
// The curve's dimensionless scales (g, B, X0, Q) must lie in [kScaleLo, kScaleHi]: the squares
// and products of two of them that its formulas form then neither overflow nor lose digits to
// underflow where they matter (checked term by term in Curve). Reported quantities (frequencies,
// the ks bound) must lie in [kRangeLo, kRangeHi].
constexpr double kScaleLo = 1e-120;
constexpr double kScaleHi = 1e120;
constexpr double kRangeLo = 1e-250;
constexpr double kRangeHi = 1e250;
// Ceiling of the terms A, A~ (whose true values may exceed the double range near x = 0): far above
// S <= 2, so the sign of L and the monotonicity of each term are kept.
constexpr double kTermCeiling = 1e300;
// Below this, R at a zero of sin has lost its digits (the sliver there is narrower than 1e-145).
constexpr double kTiny = 1e-290;
// Beyond this many periods the envelope answers w2 (see above).
constexpr double kEnvelopeShortcut = 1e11;

// m * 2^e with an exponent of any size: products and quotients of parameters from 1e-300 to
// 1e300 without overflow or underflow, converted to double only at the end.
struct Wide {
  double m = 0.0;
  long e = 0;
};
Wide wide(double v) noexcept {
  int e = 0;
  const double m = std::frexp(v, &e);
  return {m, e};
}
Wide norm(double m, long e) noexcept {
  int k = 0;
  const double mm = std::frexp(m, &k);
  return {mm, mm == 0.0 ? 0 : e + k};
}
Wide operator*(Wide a, Wide b) noexcept { return norm(a.m * b.m, a.e + b.e); }
Wide operator/(Wide a, Wide b) noexcept { return norm(a.m / b.m, a.e - b.e); }
Wide wsqrt(Wide a) noexcept {
  if (a.e % 2 != 0) {
    a.m *= 2.0;
    a.e -= 1;
  }
  return norm(std::sqrt(a.m), a.e / 2);
}
double to_double(Wide a) noexcept {
  if (a.m == 0.0) return 0.0;
  const long e = std::clamp(a.e, -4000L, 4000L);
  return std::ldexp(a.m, static_cast<int>(e));
}
double log10w(Wide a) noexcept { return a.m == 0.0 ? -kInf : std::log10(a.m) + static_cast<double>(a.e) * 0.30102999566398120; }
bool scale_in_range(Wide a) noexcept {
  const double l = log10w(a);
  return l >= -120.0 && l <= 120.0;
}
bool scale_in_range(double v) noexcept { return v >= kScaleLo && v <= kScaleHi; }
bool in_range(double v) noexcept { return v >= kRangeLo && v <= kRangeHi; }

// The curve's scales (see the comment above). w-space quantities are reported; x-space ones drive
// the search.
struct Scales {
  double g = 0, B = 0, X0 = 0, Q = 0, r = kInf;  // r = bm bs / (kp kf ks^2 d^2), inf for ks = 0
  double beta = 0, w0 = 0;                       // bs / ms, sqrt(ks / ms) [rad/s]
  int bad = -1;                                  // index into kScaleNames of a scale out of range
};
struct ScaleName {
  const char* what;
  const char* options;
};
constexpr ScaleName kScaleNames[] = {
    {"bm / (bs kp kf) (peak of the rational part over the delay term's amplitude)", "--bm, --bs, --kp, --kf"},
    {"bs d / ms (slave damping bandwidth times the delay)", "--bs, --ms, --delay"},
    {"sqrt(ks / ms) d (slave resonance times the delay)", "--ks, --ms, --delay"},
    {"sqrt(ks ms) / bs (slave quality factor)", "--ks, --ms, --bs"},
};

// Exact (wide-exponent) scales; `bad` names the first one outside [1e-120, 1e120] that the
// analysis needs (g and the envelope when kp kf > 0; B, X0, Q when also d > 0 and ks > 0).
Scales wide_scales(const PffParams& p) noexcept {
  Scales s;
  const Wide bm = wide(p.bm), ms = wide(p.ms), bs = wide(p.bs), ks = wide(p.ks), kp = wide(p.kp), kf = wide(p.kf),
             d = wide(p.d);
  const Wide kk = kp * kf;
  const bool coupled = kk.m != 0.0, delayed = p.d > 0.0, spring = p.ks > 0.0;
  const Wide g = coupled ? bm / (bs * kk) : Wide{};
  const Wide beta = bs / ms, w0 = wsqrt(ks / ms);
  const Wide B = beta * d, X0 = w0 * d, Q = wsqrt(ks * ms) / bs;
  s.g = to_double(g);
  s.beta = to_double(beta);
  s.w0 = to_double(w0);
  s.B = to_double(B);
  s.X0 = to_double(X0);
  s.Q = to_double(Q);
  if (spring && coupled && delayed) s.r = to_double((bm * bs) / (kk * ks * ks * d * d));
  if (coupled && !scale_in_range(g)) s.bad = 0;
  else if (coupled && delayed && !scale_in_range(B)) s.bad = 1;
  else if (coupled && delayed && spring && !scale_in_range(X0)) s.bad = 2;
  else if (coupled && delayed && spring && !scale_in_range(Q)) s.bad = 3;
  return s;
}

bool normal_all(std::initializer_list<double> v) noexcept {
  for (double x : v)
    if (!std::isnormal(x)) return false;
  return true;
}

// Fast path of wide_scales (plain doubles, every intermediate checked); falls back when any
// intermediate is not a normal number or a scale is out of range.
Scales scales(const PffParams& p) noexcept {
  const double kk = p.kp * p.kf;
  if (p.ks > 0.0 && kk > 0.0 && p.d > 0.0) {
    Scales s;
    const double bskk = p.bs * kk;
    s.g = p.bm / bskk;
    s.beta = p.bs / p.ms;
    const double ksms = p.ks / p.ms;
    s.w0 = std::sqrt(ksms);
    s.B = s.beta * p.d;
    s.X0 = s.w0 * p.d;
    const double ksxms = p.ks * p.ms;
    s.Q = std::sqrt(ksxms) / p.bs;
    const double P = s.X0 * s.Q;
    const double rp = s.g / P;
    s.r = rp / P;
    if (normal_all({kk, bskk, ksms, ksxms, P, rp, s.r, s.beta, s.w0}) && scale_in_range(s.g) &&
        scale_in_range(s.B) && scale_in_range(s.X0) && scale_in_range(s.Q))
      return s;
  }
  return wide_scales(p);
}

struct Envelope {
  double low = kInf, high = kInf;
};
// Roots of R = 2 kp kf (4.21) in the units of `scale` (w: beta, w0; x: B, X0): the envelope is
// positive where |t| < sqrt(g - 1), i.e. |w - w0^2 / w| < H = beta sqrt(g - 1), so
//   high = H/2 + sqrt(H^2/4 + w0^2),   low = w0^2 / high   (no cancellation, no overflow).
// g = 1 (to 1e-14) is a double root at w0.
Envelope envelope(double g, double beta, double w0) noexcept {
  Envelope e;
  if (!(g >= 1.0 - 1e-14) || !std::isfinite(g)) return e;
  const double h = 0.5 * beta * std::sqrt(std::max(0.0, g - 1.0));
  // hypot only when the squares could overflow (it is several times slower than sqrt).
  e.high = h + (h < 1e150 && w0 < 1e150 ? std::sqrt(h * h + w0 * w0) : std::hypot(h, w0));
  e.low = e.high > 0.0 ? w0 * (w0 / e.high) : 0.0;
  return e;
}

struct Curve {
  double g, B, X0, Q, r;
  int evals = 0;
  bool underflow = false;  // R lost its digits where S ~ 0 (a sliver below double range)
  bool overrun = false;    // kMaxPffEvaluations reached (never on a certified answer)
  // At the equality of (4.18) the w^2 coefficient is zero but rounding leaves A~(0) - B~(0) at
  // +-1e-16 relative; that residue is removed so the sign near 0 follows the w^4 term, as
  // pff_early_crossing decides.
  double offset0 = 0.0;

  double R(double x) const noexcept {
    if (x <= 0.0) return X0 > 0.0 ? 0.0 : 2.0 * g;
    // t = x/B - (X0/x) Q: an overflow only ever means |t| > 1e308, where R underflows anyway.
    // With the scales in [1e-120, 1e120], x/B and (X0/x) Q stay below 1e250 on the searched range.
    const double t = std::fabs(x / B - (X0 / x) * Q);
    if (t > 1e150) return 2.0 * ((g / t) / t);
    return 2.0 * g / (1.0 + t * t);  // <= 2g <= 2e120
  }
  // Hump-0 scaled terms (ks > 0, x <= X0 / 2): A~ = R / x^2 in the form that stays finite.
  double At(double x) const noexcept {
    const double P = X0 * Q;  // X0^2 / B
    double a;
    if (P >= 1.0) {
      // A~ = 2 r / ((x/P)^2 + (y^2 - 1)^2), y = x/X0, r = g/P^2 <= g (no overflow).
      const double y = x / X0, z = x / P;
      const double v = y * y - 1.0;
      a = 2.0 * r / (z * z + v * v);
    } else {
      // X0^2 / B = P X0 < X0: no overflow. When both squares underflow the true A~ exceeds 1e190.
      const double xt = (x * x - X0 * X0) / B;
      a = 2.0 * g / (x * x + xt * xt);
    }
    return std::min(a, kTermCeiling) - offset0;
  }
  static double Bt(double x) noexcept {
    if (x < 1e-4) {
      const double x2 = x * x;
      const double sinc = 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
      return 2.0 * sinc * sinc;
    }
    const double s = std::sin(x) / x;
    return 2.0 * s * s;
  }
};

struct Pt {
  double u, x, a, b;  // local coordinate, x = anchor + u, the two terms
  double f() const noexcept { return a - b; }
};

enum class Part { kScaled, kPlain };

// Second-order certification (near-tangent curves). On [p, q] with sign*L > 0 at both ends and
// sign*L'' <= K throughout, sign*L - (its chord) is a function vanishing at both ends with second
// derivative <= K, hence >= K/2 (x - p)(x - q) >= -K h^2/8 (h = q - p); so
//   sign*L >= min(sign*L(p), sign*L(q)) - max(K, 0) h^2/8   on [p, q].
// Near a tangency (L ~ delta + c (x - x*)^2) this certifies intervals of width ~sqrt(delta/c) at the
// touching point and ~|x - x*| away from it, so the work is O(log 1/delta) instead of the
// first-order bound's O(delta^-1/2). K comes from interval arithmetic on closed forms of the second
// derivatives, in u = x^2 with D(u) = B^2 u + (u - X0^2)^2 (so R = c u / D, A~ = R / x^2 = c / D,
// c = 2 g B^2, D' = dD/du = B^2 + 2 (u - X0^2)):
//   R''  = (2c / D^3) (D^2 - 5 u D D' - 4 u^2 D + 4 u^2 D'^2),
//   A~'' = (2c / D^3) (4 u (D'^2 - D) - D D'),
//   S = 2 sin^2 u_loc: S'' = 4 cos(2 u_loc);  B~ = 2 sinc^2 x = 2 int_{-1}^{1} (1 - |s|) cos(2 s x) ds:
//   |B~''| <= 8 int (1 - |s|) s^2 ds = 4/3.
// Every range is taken from the interval's ends (u, u - X0^2 and D' increase with x; D's minimum
// at D' = 0 is included when inside); the result is widened by 1e-9 of the magnitude of its terms
// (rounding), and any non-finite, underflowing or clamped quantity disables the test (the
// first-order search then proceeds as before). It only ever certifies; it never reports a crossing.
struct Ival {
  double lo, hi;
};
Ival operator+(Ival a, Ival b) noexcept { return {a.lo + b.lo, a.hi + b.hi}; }
Ival operator-(Ival a, Ival b) noexcept { return {a.lo - b.hi, a.hi - b.lo}; }
Ival operator*(Ival a, Ival b) noexcept {
  const double p1 = a.lo * b.lo, p2 = a.lo * b.hi, p3 = a.hi * b.lo, p4 = a.hi * b.hi;
  return {std::min(std::min(p1, p2), std::min(p3, p4)), std::max(std::max(p1, p2), std::max(p3, p4))};
}
Ival operator*(double k, Ival a) noexcept { return k >= 0 ? Ival{k * a.lo, k * a.hi} : Ival{k * a.hi, k * a.lo}; }
Ival sqr(Ival a) noexcept {
  const double l = a.lo * a.lo, h = a.hi * a.hi;
  if (a.lo <= 0.0 && a.hi >= 0.0) return {0.0, std::max(l, h)};
  return {std::min(l, h), std::max(l, h)};
}
double mag(Ival a) noexcept { return std::max(std::fabs(a.lo), std::fabs(a.hi)); }

// Range of R'' (plain) or A~'' (scaled) over x in [xl, xh] (0 < xl <= xh); false when it cannot be
// bounded reliably in double.
bool second_derivative_range(const Curve& c, bool scaled, double xl, double xh, Ival& out) noexcept {
  constexpr double kWiden = 4e-16;
  xl *= 1.0 - kWiden;
  xh *= 1.0 + kWiden;
  if (!(xl >= 0.0) || !std::isfinite(xh)) return false;
  const double B2 = c.B * c.B, X02 = c.X0 * c.X0, cc = 2.0 * c.g * B2;
  const Ival u{xl * xl, xh * xh};
  const Ival v{(xl - c.X0) * (xl + c.X0), (xh - c.X0) * (xh + c.X0)};  // u - X0^2, increasing
  const Ival Dp{B2 + 2.0 * v.lo, B2 + 2.0 * v.hi};
  auto Dof = [&](double uu, double vv) { return B2 * uu + vv * vv; };
  const double Da = Dof(u.lo, v.lo), Db = Dof(u.hi, v.hi);
  Ival D{std::min(Da, Db), std::max(Da, Db)};
  const double vstar = -0.5 * B2;  // D' = 0
  if (vstar > v.lo && vstar < v.hi) D.lo = std::min(D.lo, Dof(X02 + vstar, vstar));
  D.lo *= 1.0 - 1e-13;
  D.hi *= 1.0 + 1e-13;
  Ival E{}, terms[4];
  int nt = 0;
  if (scaled) {
    terms[nt++] = 4.0 * (u * sqr(Dp));
    terms[nt++] = -4.0 * (u * D);
    terms[nt++] = -1.0 * (D * Dp);
  } else {
    terms[nt++] = sqr(D);
    terms[nt++] = -5.0 * (u * (D * Dp));
    terms[nt++] = -4.0 * (sqr(u) * D);
    terms[nt++] = 4.0 * (sqr(u) * sqr(Dp));
  }
  double m = 0.0;
  for (int i = 0; i < nt; ++i) {
    E = E + terms[i];
    m = std::max(m, mag(terms[i]));
  }
  const double pad = 1e-9 * m;
  E.lo -= pad;
  E.hi += pad;
  const double D3lo = D.lo * D.lo * D.lo, D3hi = D.hi * D.hi * D.hi;
  constexpr double kNormal = 1e-280;
  if (!(D.lo > 0.0) || !(D3lo >= kNormal) || !std::isfinite(D3hi) || !(m >= kNormal) || !std::isfinite(m) ||
      !(cc >= kNormal) || !std::isfinite(cc) || !std::isfinite(E.lo) || !std::isfinite(E.hi))
    return false;
  // (2c) E / D^3 with D^3 in [D3lo, D3hi] > 0.
  const double k = 2.0 * cc;
  const double lo = E.lo >= 0.0 ? E.lo / D3hi : E.lo / D3lo;
  const double hi = E.hi >= 0.0 ? E.hi / D3lo : E.hi / D3hi;
  out = {k * lo * (lo < 0 ? 1.0 + 1e-12 : 1.0 - 1e-12), k * hi * (hi > 0 ? 1.0 + 1e-12 : 1.0 - 1e-12)};
  return std::isfinite(out.lo) && std::isfinite(out.hi);
}

struct Searcher {
  Curve& c;
  Part part;
  double anchor;    // x = anchor + u; S = 2 sin^2 u (sin(anchor) = 0)
  int sign;         // sign L has at the left end; we look for where it stops having it
  double min_width;
  double lo = 0, hi = 0;    // resulting bracket (local coordinates)
  double flo = 0, fhi = 0;  // L (in this part's scaling) at lo and hi, reused by refine()
  bool found = false;
  bool second_order = true;  // the second-order certificate (off: the first-order search alone)

  Pt eval(double u) noexcept {
    if (++c.evals > kMaxPffEvaluations) c.overrun = true;
    const double x = anchor + u;
    if (part == Part::kScaled) return {u, x, c.At(x), Curve::Bt(x)};
    const double s = std::sin(u);
    const double a = c.R(x), b = 2.0 * s * s;
    if (a < kTiny && b < kTiny) c.underflow = true;
    return {u, x, a, b};
  }
  bool changed(const Pt& q) const noexcept { return sign > 0 ? q.f() <= 0.0 : q.f() >= 0.0; }
  // Lower bound of sign*L on [p, q] (A, S monotone on it).
  double bound(const Pt& p, const Pt& q) const noexcept {
    if (sign > 0) return std::min(p.a, q.a) - std::max(p.b, q.b);
    return std::min(p.b, q.b) - std::max(p.a, q.a);
  }
  // Second-order certificate of sign*L > 0 on [p, q] (see above Ival): both ends of the sign.
  bool certified2(const Pt& p, const Pt& q) const noexcept {
    if (!second_order) return false;
    const double m = std::min(sign * p.f(), sign * q.f());
    if (!(m > 0.0)) return false;
    const double xl = p.x, xh = q.x;
    if (part == Part::kScaled && (std::max(p.a, q.a) >= kTermCeiling - c.offset0 - 1.0)) return false;
    Ival a2;
    if (!second_derivative_range(c, part == Part::kScaled, xl, xh, a2)) return false;
    // Range of the second derivative of the delay term.
    Ival s2;
    if (part == Part::kScaled) {
      s2 = {-4.0 / 3.0, 4.0 / 3.0};
    } else {
      // S'' = 4 cos(2 u), u within [-pi/2, pi/2]: cos(2u) decreases with |u|.
      const double ua = std::fabs(p.u), ub = std::fabs(q.u);
      const double amin = p.u <= 0.0 && q.u >= 0.0 ? 0.0 : std::min(ua, ub), amax = std::max(ua, ub);
      s2 = {4.0 * std::cos(2.0 * amax) - 1e-14, 4.0 * std::cos(2.0 * amin) + 1e-14};
    }
    const Ival l2 = a2 - s2;                     // L''
    const double K = sign > 0 ? l2.hi : -l2.lo;  // upper bound of (sign*L)''
    const double h = q.u - p.u;
    const double drop = std::max(K, 0.0) * h * h * (0.125 * (1.0 + 1e-12));
    const double eps = 1e-15 * std::max(std::max(std::fabs(p.a), std::fabs(p.b)), std::max(std::fabs(q.a), std::fabs(q.b)));
    return m - drop > eps;
  }
  // Returns true when the first sign change in (p.u, q.u] is bracketed in [lo, hi].
  bool run(const Pt& p, const Pt& q, int depth) noexcept {
    if (c.overrun) return false;
    if (changed(q)) {
      const bool monotone = (q.a - p.a) * (q.b - p.b) <= 0.0;
      // Where both terms move the same way a sign change is accepted once bracketed to
      // kBracketRelWidth: only two crossings closer than that (a near-tangency) could hide.
      if (monotone || depth >= kMaxDepth || q.u - p.u <= kBracketRelWidth * std::fabs(q.x)) {
        lo = p.u;
        hi = q.u;
        flo = p.f();
        fhi = q.f();
        found = true;
        return true;
      }
    } else {
      if (bound(p, q) > 0.0) return false;
      if (certified2(p, q)) return false;
      if (depth >= kMaxDepth || q.u - p.u <= min_width) return false;  // tangency
    }
    const Pt m = eval(0.5 * (p.u + q.u));
    if (run(p, m, depth + 1)) return true;
    return run(m, q, depth + 1);
  }
};

// Searches [ua, ub] (local coordinates about `anchor`) cut at the given break points (local);
// returns true with a bracket if L leaves sign `sign` somewhere in (ua, ub].
bool search_piece(Curve& c, Part part, double anchor, int sign, double ua, double ub, const double* breaks,
                  int nbreaks, double& lo, double& hi, double& flo, double& fhi) noexcept {
  Searcher s{c, part, anchor, sign, kMinRelWidth * std::max(std::fabs(anchor + ub), std::fabs(anchor + ua))};
  s.second_order = g_second_order.load(std::memory_order_relaxed);
  double cuts[6];
  int n = 0;
  cuts[n++] = ua;
  for (int i = 0; i < nbreaks; ++i)
    if (breaks[i] > ua && breaks[i] < ub) cuts[n++] = breaks[i];
  cuts[n++] = ub;
  for (int i = 2; i < n - 1; ++i)  // insertion sort of the (at most 2) interior cuts
    for (int j = i; j > 1 && cuts[j] < cuts[j - 1]; --j) std::swap(cuts[j], cuts[j - 1]);
  Pt p = s.eval(ua);
  for (int i = 1; i < n; ++i) {
    Pt q = s.eval(cuts[i]);
    if (s.run(p, q, 0)) {
      lo = s.lo;
      hi = s.hi;
      flo = s.flo;
      fhi = s.fhi;
      return true;
    }
    if (c.overrun) return false;
    p = q;
  }
  return false;
}

// Refines a bracket [lo, hi] (local coordinates) of the sign change, with L = flo, fhi at its
// ends (from the search: not evaluated again), to 1e-10 relative; returns the root and the right
// end of the final bracket (where L already has the new sign).
double refine(Curve& c, Part part, double anchor, double lo, double hi, double flo, double fhi,
              double* right) noexcept {
  auto f = [&](double u) {
    ++c.evals;
    const double x = anchor + u;
    if (part == Part::kScaled) return c.At(x) - Curve::Bt(x);
    const double s = std::sin(u);
    return c.R(x) - 2.0 * s * s;
  };
  if (flo == 0.0) {
    *right = lo;
    return lo;
  }
  if (fhi == 0.0 || (flo > 0) == (fhi > 0)) {
    *right = hi;
    return hi;
  }
  // A bracket ending at a zero of sin (u = 0) holds a sliver's edge: there S = 2 sin^2 u meets
  // R ~ R(anchor), at |u| ~ asin(sqrt(R(anchor)/2)), which may be 1e-140 while the bracket is
  // 1e-7 wide; tighten the bracket to [u/2, 2u] first, so TOMS 748 need not halve its way down.
  if (part == Part::kPlain && (lo == 0.0 || hi == 0.0)) {
    const double est = std::asin(std::sqrt(std::min(1.0, 0.5 * c.R(anchor))));
    const double side = lo == 0.0 ? 1.0 : -1.0;
    for (double k : {0.5, 2.0}) {
      const double u = side * est * k;
      if (!(u > lo && u < hi)) continue;
      const double fu = f(u);
      if (fu == 0.0) {
        *right = u;
        return u;
      }
      if ((fu > 0) == (flo > 0)) {
        lo = u;
        flo = fu;
      } else {
        hi = u;
        fhi = fu;
      }
    }
  }
  std::uintmax_t iters = 200;
  auto r = boost::math::tools::toms748_solve(f, lo, hi, flo, fhi, boost::math::tools::eps_tolerance<double>(35), iters);
  *right = r.second;
  return 0.5 * (r.first + r.second);
}

std::string pow10_text(double v) { return fmt::format("{:.3g}", v); }

}  // namespace

const char* to_string(Band b) {
  switch (b) {
    case Band::kBounded: return "bounded";
    case Band::kUnbounded: return "unbounded";
    case Band::kEmpty: return "empty";
  }
  return "?";
}

std::string PffParams::validate() const {
  struct Item {
    const char* name;
    double v;
    bool strict;
  } items[] = {{"mm", mm, true}, {"bm", bm, true}, {"km", km, false}, {"ms", ms, true},
               {"bs", bs, true}, {"ks", ks, false}, {"kp", kp, false}, {"kf", kf, false},
               {"delay", d, false}};
  for (const auto& it : items) {
    if (!std::isfinite(it.v)) return fmt::format("{} must be a finite number, got {}", it.name, it.v);
    if (it.strict && !(it.v > 0)) return fmt::format("{} must be > 0, got {}", it.name, it.v);
    if (!it.strict && !(it.v >= 0)) return fmt::format("{} must be >= 0, got {}", it.name, it.v);
  }
  return {};
}

double pff_rational(const PffParams& p, double w) noexcept {
  if (w <= 0.0) return p.ks > 0.0 ? 0.0 : 2.0 * p.bm / p.bs;
  // R = 2 (bm/bs) / (1 + t^2), t = (w ms - ks/w) / bs: no overflow of w^2 ms or ks^2.
  const double t = std::fabs((w * p.ms - p.ks / w) / p.bs);
  const double peak = 2.0 * (p.bm / p.bs);
  if (t > 1e150) return (peak / t) / t;
  return peak / (1.0 + t * t);
}

double pff_lambda(const PffParams& p, double w) noexcept {
  const double s = std::sin(w * p.d);
  return pff_rational(p, w) - 2.0 * p.kp * p.kf * s * s;
}

double pff_lambda_min(const PffParams& p, double w) noexcept {
  return pff_rational(p, w) - 2.0 * p.kp * p.kf;
}

double pff_ks_bound(const PffParams& p) noexcept {
  const double den = p.d * p.d * p.kf * p.kp;
  if (!(p.d > 0.0) || !(p.kp * p.kf > 0.0)) return kInf;
  if (std::isnormal(den) && std::isnormal(p.bm * p.bs)) return std::sqrt(p.bm * p.bs / den);
  return to_double(wsqrt((wide(p.bm) * wide(p.bs)) / (wide(p.d) * wide(p.d) * wide(p.kf) * wide(p.kp))));
}

EnvelopeRoots pff_envelope_roots(const PffParams& p) noexcept {
  EnvelopeRoots r;
  if (!(p.kp * p.kf > 0.0) && !(p.kp > 0.0 && p.kf > 0.0)) return r;
  const Scales s = scales(p);
  const Envelope e = envelope(s.g, s.beta, s.w0);
  r.low = e.low;
  r.high = e.high;
  return r;
}

namespace {
bool early_crossing(const PffParams& p, const Scales& s) noexcept {
  if (!(p.kp > 0.0 && p.kf > 0.0) || !(p.d > 0.0)) return false;
  if (!(p.ks > 0.0)) return false;  // Lambda(0+) = 2 bm / bs > 0
  // Lambda = 2 c2 w^2 + c4 w^4 + ..., c2 = kp kf d^2 (r - 1): r = bm bs / (kp kf ks^2 d^2).
  if (std::fabs(s.r - 1.0) > 1e-12 * std::max(s.r, 1.0)) return s.r < 1.0;
  // w^4 coefficient: R ~ (2 bs bm w^2 / ks^2)(1 - w^2 (bs^2 - 2 ks ms) / ks^2), and
  // -2 kk sin^2(wd) ~ -2 kk (d^2 w^2 - d^4 w^4 / 3); over 2 kk d^4, with (bs^2 - 2 ks ms) /
  // (ks^2 d^2) = (1/Q^2 - 2) / X0^2: c4 ~ 1/3 - r (1/Q^2 - 2) / X0^2.
  const double c4 = 1.0 / 3.0 - s.r * (1.0 / (s.Q * s.Q) - 2.0) / (s.X0 * s.X0);
  return c4 < 0.0;
}
}  // namespace

bool pff_early_crossing(const PffParams& p) noexcept { return early_crossing(p, scales(p)); }

void pff_set_second_order(bool on) noexcept { g_second_order.store(on, std::memory_order_relaxed); }
bool pff_second_order() noexcept { return g_second_order.load(std::memory_order_relaxed); }

std::string pff_range_check(const PffParams& p) {
  const Scales s = wide_scales(p);
  const std::string head = "cannot analyse these parameters in double precision: ";
  if (s.bad >= 0) {
    const Wide v = [&] {
      const Wide bm = wide(p.bm), ms = wide(p.ms), bs = wide(p.bs), ks = wide(p.ks), d = wide(p.d);
      switch (s.bad) {
        case 0: return bm / (bs * wide(p.kp) * wide(p.kf));
        case 1: return bs * d / ms;
        case 2: return wsqrt(ks / ms) * d;
        default: return wsqrt(ks * ms) / bs;
      }
    }();
    return fmt::format("{}{} = 1e{:.1f} is outside [1e-120, 1e120] (options {}): the Llewellyn curve's scales "
                       "span too many decades",
                       head, kScaleNames[s.bad].what, log10w(v), kScaleNames[s.bad].options);
  }
  if (!(p.kp * p.kf > 0.0) && !(p.kp > 0.0 && p.kf > 0.0)) return {};
  const Envelope e = envelope(s.g, s.beta, s.w0);
  if (std::isfinite(e.high) || !std::isfinite(s.beta)) {
    if (!(e.high <= kRangeHi) || (e.low > 0.0 && !(e.low >= kRangeLo)) || (p.ks > 0.0 && !(e.low > 0.0)))
      return fmt::format("{}the envelope crossings (4.21) w2_envelope = {} and w_envelope_low = {} rad/s fall "
                         "outside [1e-250, 1e250] rad/s (options --bm, --bs, --ms, --ks, --kp, --kf)",
                         head, pow10_text(e.high), pow10_text(e.low));
  }
  if (p.d > 0.0) {
    const double kb = pff_ks_bound(p);
    if (!in_range(kb))
      return fmt::format("{}the ks bound (4.19) sqrt(bm bs / (d^2 kp kf)) = {} N/m falls outside [1e-250, 1e250] "
                         "(options --bm, --bs, --delay, --kp, --kf)",
                         head, pow10_text(kb));
    const Envelope ex = envelope(s.g, s.B, s.X0);
    if (std::isfinite(e.high) && !(ex.high <= kRangeHi))
      return fmt::format("{}the envelope crossing lies {} periods pi/d of the delay term out, beyond 1e250 "
                         "(options --delay and those of w2_envelope)",
                         head, pow10_text(ex.high / kPi));
  }
  return {};
}

std::string pff_search_limit_message(const PffParams& p, const StabilityBand& b) {
  return fmt::format("numerical limit: {} ({} curve evaluations) at d = {} s, kp kf = {:.6g}: the Llewellyn curve "
                     "nearly touches zero (a near-tangency), where its sign cannot be certified within the bound; "
                     "the parameters are representable: move ks, bs or the delay slightly away from the tangency",
                     b.range_error ? b.range_error : "the crossing search met its bound", b.evaluations, p.d,
                     p.kp * p.kf);
}

std::string pff_range_message(const PffParams& p, const char* range_error) {
  std::string m = pff_range_check(p);
  if (!m.empty()) return m;
  return fmt::format("cannot analyse these parameters in double precision: {} (options --bm, --ms, --bs, --ks, "
                     "--kp, --kf, --delay)",
                     range_error ? range_error : "unknown reason");
}

StabilityBand analyze_pff(const PffParams& p) noexcept {
  StabilityBand out;
  const bool coupled = p.kp > 0.0 && p.kf > 0.0;
  const Scales sc = scales(p);
  if (sc.bad >= 0) {
    out.range_error = "a scale of the Llewellyn curve is outside [1e-120, 1e120]";
    return out;
  }
  if (coupled) {
    const Envelope e = envelope(sc.g, sc.beta, sc.w0);
    out.w2_envelope = e.high;
    out.w_envelope_low = e.low;
  }
  out.ks_bound = pff_ks_bound(p);
  if (!coupled || !(p.d > 0.0)) {
    out.band = Band::kUnbounded;
    out.envelope_conservative = true;
    if (std::isfinite(out.w2_envelope) && !(out.w2_envelope <= kRangeHi))
      out.range_error = "the envelope crossing is beyond 1e250 rad/s";
    return out;
  }
  out.early_crossing = early_crossing(p, sc);

  Curve c{sc.g, sc.B, sc.X0, sc.Q, sc.r};
  // Envelope roots in x = w d (the search's units).
  const Envelope env = envelope(sc.g, sc.B, sc.X0);
  if (std::isfinite(env.high) && !(env.high <= kRangeHi)) {
    out.range_error = "the envelope crossing is beyond 1e250 periods of the delay term";
    return out;
  }
  const bool spring = p.ks > 0.0;
  bool equality = false;
  if (spring) {
    equality = std::fabs(sc.r - 1.0) <= 1e-12 * std::max(sc.r, 1.0);
    if (equality) c.offset0 = c.At(0.0) - Curve::Bt(0.0);
  }
  const double X0 = sc.X0;
  // Peak of A~ = R/x^2 on hump 0: x*^2 = X0^2 - B^2/2 = X0^2 (1 - 1/(2 Q^2)).
  const double qa = 1.0 - 0.5 / (sc.Q * sc.Q);
  const double xA = spring && qa > 0.0 ? X0 * std::sqrt(qa) : 0.0;
  // End of the scaled part of hump 0: well inside the region where R and sin^2 both rise.
  const double xc = 0.5 * std::min(X0, kHalfPi);

  int sign = out.early_crossing ? -1 : +1;
  double resume_j = 0.0, resume_u = 0.0;  // the search resumes at u = resume_u in piece resume_j
  // At the equality of (4.18) L ~ c4 x^4 near 0, below rounding for tiny x: the sign there is the
  // x^4 term's (already decided), and the search starts at 1e-3 of the curve's first scale.
  if (equality) resume_u = 1e-3 * xc;
  bool have_w1 = !out.early_crossing;
  double w1_anchor = 0.0, w1_u = 0.0, w2_anchor = 0.0, w2_u = 0.0;
  bool done = false;
  int pieces = 0;
  double lo = 0, hi = 0, flo = 0, fhi = 0;

  for (double j = 0.0;; j += 1.0) {
    if (++pieces > kMaxPieces || c.overrun) break;
    const double xa0 = j * kHalfPi, xb0 = (j + 1.0) * kHalfPi;
    // Pieces inside the envelope's positive region are stable throughout (R > 2 >= S).
    if (sign > 0 && j >= 2.0 && xa0 >= env.low && xb0 <= env.high) {
      if (env.high > kEnvelopeShortcut * kPi) {
        // The period is below 1e-11 of x_high: w2 in (x_high, x_high + pi), see the comment above.
        w2_anchor = env.high;
        w2_u = kHalfPi;
        out.w2_uncertainty = kHalfPi / p.d;
        done = true;
        break;
      }
      const double jn = std::floor(env.high / kHalfPi);
      if (jn - 1.0 > j) j = jn - 1.0;
      continue;
    }
    const bool odd = j - 2.0 * std::floor(0.5 * j) != 0.0;  // j is an exact integer (< 2^53)
    const double anchor = (odd ? 0.5 * (j + 1.0) : 0.5 * j) * kPi;  // the zero of sin bounding the piece
    const double ua = odd ? -kHalfPi : 0.0, ub = odd ? 0.0 : kHalfPi;
    const double from = j == resume_j ? std::max(ua, resume_u) : ua;
    if (from >= ub) continue;
    bool hit = false;
    Part part = Part::kPlain;
    const double bX0[1] = {X0 - anchor};
    if (j == 0.0 && spring && from < xc) {
      // [0, xc] in the scaled form (the zero of L at x = 0 removed), the rest plain.
      const double br[1] = {xA};
      part = Part::kScaled;
      hit = search_piece(c, part, 0.0, sign, from, xc, br, 1, lo, hi, flo, fhi);
      if (!hit && !c.overrun) {
        part = Part::kPlain;
        hit = search_piece(c, part, 0.0, sign, xc, ub, bX0, 1, lo, hi, flo, fhi);
      }
    } else {
      hit = search_piece(c, part, anchor, sign, from, ub, bX0, 1, lo, hi, flo, fhi);
    }
    if (c.overrun) break;
    if (!hit) continue;
    double right = hi;
    const double root = refine(c, part, part == Part::kScaled ? 0.0 : anchor, lo, hi, flo, fhi, &right);
    const double ranchor = part == Part::kScaled ? 0.0 : anchor;
    if (!have_w1) {
      w1_anchor = ranchor;
      w1_u = root;
      have_w1 = true;
      sign = +1;
      resume_j = j;
      resume_u = right;  // L > 0 there; continue in the same piece
      j -= 1.0;
      continue;
    }
    w2_anchor = ranchor;
    w2_u = root;
    done = true;
    break;
  }
  out.evaluations = c.evals;
  if (!done) {
    out.range_error = c.overrun ? "the crossing search exceeded its evaluation bound"
                                : "the crossing search exceeded its bound on half-periods";
    out.search_limit = true;
    return out;
  }
  if (c.underflow) {
    out.range_error =
        "the rational part underflows at a zero of sin(w d): the stable sliver there is narrower than double "
        "precision can represent";
    return out;
  }
  out.w1 = out.early_crossing ? (w1_anchor + w1_u) / p.d : 0.0;
  out.w2 = (w2_anchor + w2_u) / p.d;
  out.band_width = out.early_crossing ? ((w2_anchor - w1_anchor) + (w2_u - w1_u)) / p.d : out.w2;
  if (!(out.w2 <= kRangeHi) || !(out.w1 <= kRangeHi) || (out.w1 > 0.0 && !(out.w1 >= kRangeLo)) ||
      !(out.w2 >= kRangeLo)) {
    out.range_error = "a crossing frequency falls outside [1e-250, 1e250] rad/s";
    return out;
  }
  out.band = Band::kBounded;
  out.envelope_conservative = !(out.w2 < out.w2_envelope);
  return out;
}

}  // namespace teletune::network
