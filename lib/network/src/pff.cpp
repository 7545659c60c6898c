#include "teletune/network/pff.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <boost/math/tools/toms748_solve.hpp>
#include <fmt/format.h>

namespace teletune::network {

// ---------------------------------------------------------------------------------------------
// How the crossing search cannot miss a sign change (the guarantee promised in pff.hpp).
//
// Write Lambda = A - B with A = R (unimodal: increasing up to w0 = sqrt(ks/ms), decreasing after,
// since w ms - ks/w is increasing) and B = 2 kp kf sin^2(w d). The zeros of sin(w d), w_k = k pi/d,
// split (0, inf) into "humps"; at every w_k (k >= 1) Lambda = R(w_k) > 0, so every negative region
// lies strictly inside one hump and the humps can be searched one after the other, in order.
// On hump 0 the curve is divided by w^2 > 0 (same sign), so that the start w = 0 is not a root:
//   A~ = R / w^2 = 2 bs bm / (ks^2 + w^2 (bs^2 - 2 ks ms) + w^4 ms^2)   (unimodal in w),
//   B~ = 2 kp kf d^2 sinc^2(w d)                                       (decreasing on [0, pi/d]).
// Every hump is cut at the break points of A and B (w0 or the peak of A~, the hump's midpoint),
// so that A and B are both monotone on each piece. On any sub-interval [p, q] of a piece,
//   min A - max B <= Lambda <= max A - min B,   with the extrema at the endpoints,
// a rigorous bound. The piece is searched left to right by bisection: a sub-interval whose bound
// has the sign of Lambda at its left end is certified sign-constant; a sub-interval whose right end
// has the other sign contains the first crossing, and when A and B move in opposite directions on
// it Lambda is monotone there, so that crossing is unique and refined by TOMS 748. Only a tangency
// (Lambda touching zero) narrower than 1e-12 relative, or where both terms move the same way two
// crossings closer than 1e-7 relative (a near-tangency), can go unseen. Humps lying inside the
// envelope's positive region (A > 2 kp kf >= B) are certified without evaluation, and the first
// hump whose midpoint lies beyond the envelope's upper root has Lambda(mid) < 0, so the search
// ends there: the work is a few humps whatever the delay (grid derived from the curve's scales d,
// w0, and the envelope roots).
// ---------------------------------------------------------------------------------------------

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinRelWidth = 1e-12;
constexpr double kBracketRelWidth = 1e-7;
constexpr int kMaxDepth = 80;

struct Curve {
  double bm, ms, bs, ks, kpkf, d;
  int evals = 0;
  // At the equality of (4.18) the w^2 coefficient is zero but rounding leaves A~(0) - B~(0) at
  // +-1e-16 relative; that residue is removed so the sign near 0 follows the w^4 term, as
  // pff_early_crossing decides.
  double offset0 = 0.0;

  double R(double w) const noexcept {
    if (w <= 0.0) return ks > 0.0 ? 0.0 : 2.0 * bm / bs;
    const double t = w * ms - ks / w;
    return 2.0 * bs * bm / (bs * bs + t * t);
  }
  double S(double w) const noexcept {
    const double s = std::sin(w * d);
    return 2.0 * kpkf * s * s;
  }
  // Hump-0 scaled terms (ks > 0).
  double At(double w) const noexcept {
    const double u = w * w;
    return 2.0 * bs * bm / (ks * ks + u * (bs * bs - 2.0 * ks * ms) + u * u * ms * ms) - offset0;
  }
  double Bt(double w) const noexcept {
    const double x = w * d;
    if (x < 1e-4) {
      const double x2 = x * x;
      const double sinc = 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
      return 2.0 * kpkf * d * d * sinc * sinc;
    }
    const double s = std::sin(x) / w;
    return 2.0 * kpkf * s * s;
  }
};

struct Pt {
  double w, a, b;
  double f() const noexcept { return a - b; }
};

enum class Part { kScaled, kPlain };

struct Searcher {
  Curve& c;
  Part part;
  int sign;         // sign Lambda has at the left end; we look for where it stops having it
  double min_width;
  double lo = 0, hi = 0;    // resulting bracket
  double flo = 0, fhi = 0;  // Lambda (in this part's scaling) at lo and hi, reused by refine()
  bool found = false;

  Pt eval(double w) noexcept {
    ++c.evals;
    if (part == Part::kScaled) return {w, c.At(w), c.Bt(w)};
    return {w, c.R(w), c.S(w)};
  }
  bool changed(const Pt& q) const noexcept { return sign > 0 ? q.f() <= 0.0 : q.f() >= 0.0; }
  // Lower bound of sign*Lambda on [p, q] (A, B monotone on it).
  double bound(const Pt& p, const Pt& q) const noexcept {
    if (sign > 0) return std::min(p.a, q.a) - std::max(p.b, q.b);
    return std::min(p.b, q.b) - std::max(p.a, q.a);
  }
  // Returns true when the first sign change in (p.w, q.w] is bracketed in [lo, hi].
  bool run(const Pt& p, const Pt& q, int depth) noexcept {
    if (changed(q)) {
      const bool monotone = (q.a - p.a) * (q.b - p.b) <= 0.0;
      // Where both terms move the same way a sign change is accepted once bracketed to
      // kBracketRelWidth: only two crossings closer than that (a near-tangency) could hide.
      if (monotone || depth >= kMaxDepth || q.w - p.w <= kBracketRelWidth * q.w) {
        lo = p.w;
        hi = q.w;
        flo = p.f();
        fhi = q.f();
        found = true;
        return true;
      }
    } else {
      if (bound(p, q) > 0.0) return false;
      if (depth >= kMaxDepth || q.w - p.w <= min_width) return false;  // tangency
    }
    const Pt m = eval(0.5 * (p.w + q.w));
    if (run(p, m, depth + 1)) return true;
    return run(m, q, depth + 1);
  }
};

// Searches [a, b] cut at the given sorted break points; returns true with a bracket if Lambda
// leaves sign `sign` somewhere in (a, b].
bool search_hump(Curve& c, Part part, int sign, double a, double b, const double* breaks, int nbreaks,
                 double& lo, double& hi, double& flo, double& fhi) noexcept {
  Searcher s{c, part, sign, kMinRelWidth * b};
  double cuts[6];
  int n = 0;
  cuts[n++] = a;
  for (int i = 0; i < nbreaks; ++i)
    if (breaks[i] > a && breaks[i] < b) cuts[n++] = breaks[i];
  cuts[n++] = b;
  for (int i = 2; i < n - 1; ++i)  // insertion sort of the (at most 2) interior cuts
    for (int j = i; j > 1 && cuts[j] < cuts[j - 1]; --j) std::swap(cuts[j], cuts[j - 1]);
  Pt p = s.eval(a);
  for (int i = 1; i < n; ++i) {
    Pt q = s.eval(cuts[i]);
    if (s.run(p, q, 0)) {
      lo = s.lo;
      hi = s.hi;
      flo = s.flo;
      fhi = s.fhi;
      return true;
    }
    p = q;
  }
  return false;
}

// Refines a bracket [lo, hi] of the sign change, with Lambda = flo, fhi at its ends (from the
// search: not evaluated again), to 1e-10 relative; returns the root and the right end of the
// final bracket (where Lambda already has the new sign).
double refine(Curve& c, Part part, double lo, double hi, double flo, double fhi, double* right = nullptr) noexcept {
  auto f = [&](double w) {
    ++c.evals;
    if (part == Part::kScaled) return c.At(w) - c.Bt(w);
    return c.R(w) - c.S(w);
  };
  if (flo == 0.0) {
    if (right) *right = lo;
    return lo;
  }
  if (fhi == 0.0 || (flo > 0) == (fhi > 0)) {
    if (right) *right = hi;
    return hi;
  }
  std::uintmax_t iters = 200;
  auto r = boost::math::tools::toms748_solve(f, lo, hi, flo, fhi,
                                             boost::math::tools::eps_tolerance<double>(35), iters);
  if (right) *right = r.second;
  return 0.5 * (r.first + r.second);
}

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
  Curve c{p.bm, p.ms, p.bs, p.ks, p.kp * p.kf, p.d};
  return c.R(w);
}

double pff_lambda(const PffParams& p, double w) noexcept {
  Curve c{p.bm, p.ms, p.bs, p.ks, p.kp * p.kf, p.d};
  return c.R(w) - c.S(w);
}

double pff_lambda_min(const PffParams& p, double w) noexcept {
  return pff_rational(p, w) - 2.0 * p.kp * p.kf;
}

double pff_ks_bound(const PffParams& p) noexcept {
  const double den = p.d * p.d * p.kf * p.kp;
  if (!(den > 0.0)) return kInf;
  return std::sqrt(p.bm * p.bs / den);
}

EnvelopeRoots pff_envelope_roots(const PffParams& p) noexcept {
  // (4.21): a u^2 + b u + c = 0, u = w^2; the envelope is positive between the roots.
  const double kk = p.kp * p.kf;
  EnvelopeRoots r;
  if (!(kk > 0.0)) return r;
  const double a = kk * p.ms * p.ms;
  const double b = kk * p.bs * p.bs - 2.0 * kk * p.ks * p.ms - p.bs * p.bm;
  const double c = kk * p.ks * p.ks;
  double disc = b * b - 4.0 * a * c;
  // disc = 0: the envelope touches zero at one frequency (a double root); rounding may make an
  // exact touch slightly negative.
  if (disc < 0.0 && disc >= -1e-14 * b * b) disc = 0.0;
  if (!(b < 0.0) || !(disc >= 0.0)) return r;
  const double q = 0.5 * (-b + std::sqrt(disc));  // > 0, no cancellation
  r.high = std::sqrt(q / a);
  r.low = std::sqrt(c / q);
  return r;
}

bool pff_early_crossing(const PffParams& p) noexcept {
  const double kk = p.kp * p.kf;
  if (!(kk > 0.0) || !(p.d > 0.0)) return false;
  if (!(p.ks > 0.0)) return false;  // Lambda(0+) = 2 bm / bs > 0
  // Lambda = 2 c2 w^2 + c4 w^4 + ...
  const double t1 = p.bm * p.bs / (p.ks * p.ks);
  const double t2 = kk * p.d * p.d;
  const double c2 = t1 - t2;
  if (std::fabs(c2) > 1e-12 * std::max(t1, t2)) return c2 < 0.0;
  // w^4 coefficient: R ~ (2 bs bm w^2 / ks^2)(1 - w^2 (bs^2 - 2 ks ms) / ks^2), and
  // -2 kk sin^2(wd) ~ -2 kk (d^2 w^2 - d^4 w^4 / 3).
  const double c4 = -2.0 * t1 * (p.bs * p.bs - 2.0 * p.ks * p.ms) / (p.ks * p.ks) +
                    2.0 * kk * p.d * p.d * p.d * p.d / 3.0;
  return c4 < 0.0;
}

StabilityBand analyze_pff(const PffParams& p) noexcept {
  StabilityBand out;
  const double kk = p.kp * p.kf;
  const EnvelopeRoots env = pff_envelope_roots(p);
  out.w2_envelope = env.high;
  out.w_envelope_low = env.low;
  out.ks_bound = pff_ks_bound(p);
  if (!(kk > 0.0) || !(p.d > 0.0)) {
    out.band = Band::kUnbounded;
    out.envelope_conservative = true;
    return out;
  }
  out.early_crossing = pff_early_crossing(p);

  Curve c{p.bm, p.ms, p.bs, p.ks, kk, p.d};
  bool equality = false;
  if (p.ks > 0.0) {
    const double t1 = p.bm * p.bs / (p.ks * p.ks), t2 = kk * p.d * p.d;
    equality = std::fabs(t1 - t2) <= 1e-12 * std::max(t1, t2);
    if (equality) c.offset0 = c.At(0.0) - c.Bt(0.0);
  }
  const double period = kPi / p.d;
  const double w0 = p.ks > 0.0 ? std::sqrt(p.ks / p.ms) : 0.0;
  // Peak of A~ = R/w^2 on hump 0: u* = (2 ks ms - bs^2) / (2 ms^2).
  const double ustar = (2.0 * p.ks * p.ms - p.bs * p.bs) / (2.0 * p.ms * p.ms);
  const double wA = ustar > 0.0 ? std::sqrt(ustar) : 0.0;
  const Part part0 = p.ks > 0.0 ? Part::kScaled : Part::kPlain;
  // End of the scaled part of hump 0: well inside the region where R and sin^2 both rise.
  const double wc = 0.5 * std::min(w0, 0.5 * period);

  int sign = out.early_crossing ? -1 : +1;
  double start = 0.0;  // search resumes here (within hump k)
  // At the equality of (4.18) Lambda ~ c4 w^4 near 0, below rounding for tiny w: the sign there is
  // the w^4 term's (already decided), and the search starts at 1e-3 of the curve's first scale.
  if (equality) start = 1e-3 * wc;
  double lo = 0, hi = 0, flo = 0, fhi = 0;
  bool have_w1 = !out.early_crossing;
  out.w1 = 0.0;

  for (long k = 0;; ++k) {
    const double a = static_cast<double>(k) * period;
    const double b = static_cast<double>(k + 1) * period;
    if (b <= start) continue;
    const double from = std::max(a, start);
    // Humps inside the envelope's positive region are stable throughout (R > 2 kk >= S).
    if (sign > 0 && k >= 1 && a >= env.low && b <= env.high) {
      const long jump = static_cast<long>(std::floor(env.high / period)) - 1;
      if (jump > k) k = jump;
      continue;
    }
    bool hit = false;
    Part part = Part::kPlain;
    if (k == 0 && part0 == Part::kScaled && from < wc) {
      // [0, wc] in the scaled form (the zero of Lambda at w = 0 removed), the rest plain:
      // plain pieces past w0 on the rising side of sin^2 are opposite-direction (a unique root).
      const double br[1] = {wA};
      part = Part::kScaled;
      hit = search_hump(c, part, sign, from, wc, br, 1, lo, hi, flo, fhi);
      if (!hit) {
        part = Part::kPlain;
        const double br2[2] = {w0, 0.5 * (a + b)};
        hit = search_hump(c, part, sign, wc, b, br2, 2, lo, hi, flo, fhi);
      }
    } else {
      const double br[2] = {w0, 0.5 * (a + b)};
      hit = search_hump(c, part, sign, from, b, br, 2, lo, hi, flo, fhi);
    }
    if (!hit) continue;
    double right = hi;
    const double root = refine(c, part, lo, hi, flo, fhi, &right);
    if (!have_w1) {
      out.w1 = root;
      have_w1 = true;
      sign = +1;
      start = right;  // Lambda > 0 there
      // continue in the same hump from `right`
      --k;
      continue;
    }
    out.w2 = root;
    break;
  }
  out.band = Band::kBounded;
  out.envelope_conservative = !(out.w2 < out.w2_envelope);
  out.evaluations = c.evals;
  return out;
}

}  // namespace teletune::network
