#include "teletune/network/margin.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

namespace teletune::network {

// ---------------------------------------------------------------------------------------------
// How d* = inf over (0, W] of D(w) is certified (the guarantee of margin.hpp).
//
// Dimensionless form: kk = kp kf, g = bm / (bs kk); with ks > 0, w = w0 v, w0 = sqrt(ks / ms),
// Q = sqrt(ks ms) / bs, R(w) / (2 kk) = y(v)^2 with
//   y(v) = sqrt(g) / sqrt(1 + Q^2 (v - 1/v)^2)      (increasing on (0, 1], decreasing on [1, inf)),
// and with ks = 0 (w0 = bs / ms) y(v) = sqrt(g) / sqrt(1 + v^2) (decreasing). Write y = v E,
//   E(v) = sqrt(g / P(v)),  P(v) = v^2 + Q^2 (v^2 - 1)^2   (ks = 0: P = v^2 + v^4),
// P convex in u = v^2 in both cases. Then, where y <= 1,
//   D(w) = asin(y) / (w0 v) = E(v) h(y(v)) / w0,   h(y) = asin(y) / y  (increasing, h(0) = 1).
// On an interval [p, q] inside one monotone piece of y: P (convex in u) is largest at an endpoint,
// so E >= min(E(p), E(q)); y >= min(y(p), y(q)) = y_lo; hence for every point with y <= 1,
//   D >= min(E(p), E(q)) h(y_lo) / w0,
// and no point has a finite D when y_lo > 1. This is a rigorous lower bound that tightens to D as
// the interval shrinks, finite at p = 0 (E(0) = sqrt(g) / Q, y(0) = 0: D(0+) = sqrt(g) / (Q w0) =
// sqrt(bm bs / kk) / ks). Branch and bound: the best evaluated D is an upper bound U of d*; an
// interval is dropped once its lower bound reaches U (1 - rel_tol); the smallest dropped bound is
// the certified lower bound. Only rounding (1e-16 relative) is not accounted for.
// ---------------------------------------------------------------------------------------------

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxEvaluations = 2000000;

struct Dimless {
  double g = 0, Q = 0, w0 = 1;
  bool spring = true;
  double sg = 0;  // sqrt(g)

  double E(double v) const noexcept {
    if (v <= 0.0) return spring ? sg / Q : kInf;
    if (spring) return sg / std::hypot(v, Q * (v * v - 1.0));
    return sg / (v * std::sqrt(1.0 + v * v));
  }
  double y(double v) const noexcept {
    if (v <= 0.0) return spring ? 0.0 : sg;
    if (spring) return sg / std::hypot(1.0, Q * (v - 1.0 / v));
    return sg / std::sqrt(1.0 + v * v);
  }
};

double h(double y) noexcept {
  if (y < 1e-4) {
    const double y2 = y * y;
    return 1.0 + y2 / 6.0 + 3.0 * y2 * y2 / 40.0;
  }
  return std::asin(std::min(y, 1.0)) / y;
}

struct Pt {
  double v, E, y, D;
};

}  // namespace

const char* to_string(MarginMechanism m) {
  switch (m) {
    case MarginMechanism::kNone: return "none";
    case MarginMechanism::kEarlyCrossing: return "early_crossing";
    case MarginMechanism::kBandEnd: return "band_end";
  }
  return "?";
}

std::string MarginOptions::validate() const {
  if (!std::isfinite(band) || !(band >= 0.0)) return fmt::format("band must be a finite number >= 0 rad/s, got {}", band);
  if (!(rel_tol >= 1e-14 && rel_tol <= 1e-2)) return fmt::format("rel_tol must be in [1e-14, 1e-2], got {}", rel_tol);
  return {};
}

double pff_first_unstable_delay(const PffParams& p, double w) noexcept {
  const double kk = p.kp * p.kf;
  if (!(kk > 0.0) || !(w > 0.0)) return kInf;
  const double y2 = pff_rational(p, w) / (2.0 * kk);
  if (y2 > 1.0) return kInf;
  return std::asin(std::sqrt(y2)) / w;
}

DelayMargin pff_delay_margin(const PffParams& p, const MarginOptions& o) {
  DelayMargin out;
  out.band = o.band;
  const double kk = p.kp * p.kf;
  if (!(kk > 0.0)) return out;  // no delay term: stable at every delay
  Dimless s;
  s.spring = p.ks > 0.0;
  s.g = p.bm / p.bs / kk;
  s.sg = std::sqrt(s.g);
  s.w0 = s.spring ? std::sqrt(p.ks / p.ms) : p.bs / p.ms;
  s.Q = s.spring ? std::sqrt(p.ks) * std::sqrt(p.ms) / p.bs : 1.0;
  const double V = o.band / s.w0;
  auto bad = [](double x) { return !(x >= 1e-120 && x <= 1e120); };
  if (bad(s.g) || bad(s.w0) || bad(s.Q) || !(std::isnormal(kk))) {
    out.range_error = "a scale of the delay-margin problem (bm / (bs kp kf), the slave's resonance or damping "
                      "bandwidth, or its quality factor) is outside [1e-120, 1e120]";
    return out;
  }
  if (!(V <= 1e100) || (s.spring && !(s.Q * V * V <= 1e250))) {
    out.range_error = "the band W is too far above the slave's resonance for double precision";
    return out;
  }

  auto eval = [&](double v) {
    ++out.evaluations;
    Pt t{v, s.E(v), s.y(v), kInf};
    if (v > 0.0 && t.y <= 1.0) t.D = t.E * h(t.y) / s.w0;
    return t;
  };
  double U = kInf, best_v = kInf;
  if (s.spring) {
    out.early_crossing_delay = s.E(0.0) / s.w0;
    U = out.early_crossing_delay;
    best_v = 0.0;
  }
  double L = kInf;  // smallest lower bound of a dropped interval
  struct Iv {
    Pt a, b;
  };
  std::vector<Iv> stack;
  if (V > 0.0) {
    const Pt a = eval(0.0);
    if (s.spring && V > 1.0) {
      const Pt m = eval(1.0), b = eval(V);
      stack.push_back({m, b});
      stack.push_back({a, m});
    } else {
      stack.push_back({a, eval(V)});
    }
    for (const Iv& iv : stack)
      for (const Pt& t : {iv.a, iv.b})
        if (t.D < U) {
          U = t.D;
          best_v = t.v;
        }
  }
  while (!stack.empty()) {
    if (out.evaluations > kMaxEvaluations) {
      out.range_error = "the delay-margin search exceeded its evaluation bound";
      return out;
    }
    const Iv iv = stack.back();
    stack.pop_back();
    const double ylo = std::min(iv.a.y, iv.b.y);
    const double lb = ylo > 1.0 ? kInf : std::min(iv.a.E, iv.b.E) * h(ylo) / s.w0;
    const bool narrow = iv.b.v - iv.a.v <= 4e-16 * iv.b.v;
    if (lb >= U * (1.0 - o.rel_tol) || narrow) {
      L = std::min(L, lb);
      continue;
    }
    const double pa = iv.a.v, qb = iv.b.v;
    const double mid = pa == 0.0 ? 0.5 * qb : (qb > 4.0 * pa ? std::sqrt(pa * qb) : 0.5 * (pa + qb));
    const Pt m = eval(mid);
    if (m.D < U) {
      U = m.D;
      best_v = m.v;
    }
    stack.push_back({m, iv.b});
    stack.push_back({iv.a, m});
  }
  out.delay_margin = U;
  out.lower_bound = std::min(L, U);
  if (!std::isfinite(U)) {
    out.mechanism = MarginMechanism::kNone;
    return out;
  }
  if (!(U >= 1e-250 && U <= 1e250)) {
    out.range_error = "the delay margin falls outside [1e-250, 1e250] s";
    return out;
  }
  out.mechanism = best_v == 0.0 ? MarginMechanism::kEarlyCrossing : MarginMechanism::kBandEnd;
  out.frequency = std::min(best_v * s.w0, o.band);  // v * w0 may round above W
  return out;
}

}  // namespace teletune::network
