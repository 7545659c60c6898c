// Z-width of a sampled haptic display: the passivity test of zwidth.hpp on a theta grid, and the
// closed-loop spectral radius. Derivation of P(theta) (Colgate-Schenkel's argument, extended to a
// filter after the ZOH):
//   1. Energy the device absorbs from the human: int f_h x' = [m x'^2/2] + int (b x'^2 + f_a x').
//      Passive iff int (b x'^2 + f_a x') is bounded below over every motion.
//   2. f_a on [kT, (k+1)T) depends only on the samples x_j, j <= k. For fixed samples, minimising
//      int_k (b x'^2 + f_a x') subject to int_k x' = dx_k gives x' = dx_k/T + (fbar_k - f_a)/(2b)
//      (pointwise, the problem is convex), value b dx_k^2/T + fbar_k dx_k - int_k (f_a - fbar_k)^2/(4b).
//   3. Parseval for x_k = X z^k (z = e^{j theta}): dx = (z - 1) X, fbar = Gbar C X, the ripple's
//      energy rho |C X|^2; a sum over all k is >= 0 for every l2 sequence iff, for every theta,
//      (b/T)|z - 1|^2 + Re{Gbar C X conj((z - 1) X)} - rho |C X|^2 / (4b) >= 0, i.e. (|z-1|^2 =
//      2(1 - cos theta), conj(z - 1) = -(1 - e^{-j theta})) P(theta) >= 0 of zwidth.hpp.
//   With Gbar = 1, rho = 0, C = K + B (1 - z^-1)/T: Re{C (1 - e^{-j theta})} = (1 - cos theta)
//   (K - 2 (B/T) cos theta), so b >= K T/2 - B cos theta for all theta: b >= K T/2 + |B|.
//
// Quantisation (after Abbott and Okamura 2005). The controller reads q_k = Delta floor(x_k/Delta)
// = x_k - Delta/2 - e_k with |e_k| <= Delta/2, and the device has Coulomb friction fc, so a sample
// absorbs at least b dx_k^2/T + fc |dx_k| + fbar_k dx_k (the ripple term as above). fbar =
// h * (x - Delta/2 - e) with h = K gk + B gb (position to averaged force; a constant offset only
// shifts the storage, e.g. K (x - Delta/2)^2 / 2 for the spring). The linear part in x is the
// condition above; the rest is sum_k [fc |dx_k| - (h * e)_k dx_k] >= 0 for every motion when
// fc >= sup |(h * e)_k| = (Delta/2) ||h||_1: the Coulomb condition (sufficient). Necessary: x
// alternating across one count at the Nyquist rate, dx_k -> 0 (viscous loss O(dx^2)), gives
// e_k = +-Delta/2 alternately and extracts (Delta/2) H(-1) - fc per unit travel, H = Gbar C:
// fc >= (Delta/2) Gbar(-1) C(-1). For the backward difference without delay, h = (K + B/T, -B/T)
// and both are fc >= (Delta/2)(K + 2B/T) for B >= 0; with B = 0, Abbott and Okamura's fc > K Delta/2.
#include "teletune/haptic/zwidth.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "loop.hpp"

namespace teletune::haptic {
namespace {

using detail::Actuation;
using detail::cplx;
using detail::SampledLoop;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

void check(const HapticDevice& dev) {
  if (std::string e = dev.validate(); !e.empty()) throw std::invalid_argument("HapticDevice: " + e);
}

// {t : a0 + a1 t + a2 t^2 >= 0}, a2 <= 0: an interval [lo, hi] (lo > hi when empty).
struct Interval {
  double lo = -kInf, hi = kInf;
};
Interval feasible(double a0, double a1, double a2) {
  if (a2 == 0.0) {
    if (a1 == 0.0) return a0 >= 0 ? Interval{} : Interval{kInf, -kInf};
    const double t = -a0 / a1;
    return a1 < 0 ? Interval{-kInf, t} : Interval{t, kInf};
  }
  const double disc = a1 * a1 - 4.0 * a2 * a0;
  if (disc < 0) return {kInf, -kInf};
  const double q = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));
  if (q == 0.0) return {0.0, 0.0};
  const double r1 = q / a2, r2 = a0 / q;
  return {std::min(r1, r2), std::max(r1, r2)};
}

// The terms of P(theta)/(1 - cos theta) that do not depend on K and B.
struct Terms {
  double s = 0;       // 1 - cos theta
  double ge = 0;      // Re{Gbar (1 - e^{-j theta})} / s
  double gve = 0;     // Re{Gbar V (1 - e^{-j theta})} / s
  double rho = 0;     // rho / (4 b s)
  double vr = 0, v2 = 0;  // Re V, |V|^2
};

class Passivity {
 public:
  explicit Passivity(const HapticDevice& dev) : loop_(dev), b2T_(2.0 * dev.damping / dev.sample_time) {
    const auto& a = dev.actuator;
    const std::size_t taps = static_cast<std::size_t>(dev.compute_delay + a.dead_samples) + a.fir_taps.size();
    const std::size_t n = std::min<std::size_t>(65536, 2048 + 64 * taps);
    theta_.push_back(1e-6 * kPi / static_cast<double>(n));
    for (std::size_t i = 1; i <= n; ++i) theta_.push_back(kPi * static_cast<double>(i) / static_cast<double>(n));
    for (double th : theta_) terms_.push_back(terms(th));
    if (dev.quantum > 0) {
      loop_.position_impulse(gk_, gb_);
      gb_.resize(std::max(gk_.size(), gb_.size()), 0.0);
      gk_.resize(gb_.size(), 0.0);
    }
  }
  // Quantisation condition fc - (Delta/2) ||K gk + B gb||_1 >= 0 [N] (+inf without quantisation).
  double quantisation_margin(double K, double B) const {
    const HapticDevice& d = loop_.device();
    if (!(d.quantum > 0)) return kInf;
    double l1 = 0.0;
    for (std::size_t i = 0; i < gk_.size(); ++i) l1 += std::fabs(K * gk_[i] + B * gb_[i]);
    return d.coulomb_friction - 0.5 * d.quantum * l1;
  }
  // Largest t >= 0 with margin(t) >= 0 on [0, t], for margin concave in t (an interval); -1 when
  // margin(0) < 0. Bisection to relative 1e-14 from an upper bound where the margin is negative.
  template <class M>
  static double quantisation_end(M margin) {
    if (margin(0.0) < 0) return -1.0;
    double lo = 0.0, hi = 1.0;
    while (margin(hi) >= 0) {
      lo = hi;
      hi *= 2.0;
      if (hi > 1e300) return kInf;
    }
    for (int it = 0; it < 200 && hi - lo > 1e-14 * hi; ++it) {  // lo may stay 0 (an empty interval)
      const double mid = 0.5 * (lo + hi);
      (margin(mid) >= 0 ? lo : hi) = mid;
    }
    return lo;
  }
  double k_quantisation(double B) const {
    return quantisation_end([&](double K) { return quantisation_margin(K, B); });
  }
  double b_quantisation(double K) const {
    return quantisation_end([&](double B) { return quantisation_margin(K, B); });
  }
  Terms terms(double th) const {
    const Actuation a = loop_.at(th);
    const double sh = std::sin(0.5 * th);
    Terms t;
    t.s = 2.0 * sh * sh;
    const cplx e(t.s, std::sin(th));  // 1 - e^{-j theta}
    t.ge = (a.gbar * e).real() / t.s;
    t.gve = (a.gbar * a.v * e).real() / t.s;
    t.rho = a.rho / (4.0 * loop_.device().damping * t.s);
    t.vr = a.v.real();
    t.v2 = std::norm(a.v);
    return t;
  }
  double value(const Terms& t, double K, double B) const {
    return b2T_ - K * t.ge - B * t.gve - t.rho * (K * K + 2 * K * B * t.vr + B * B * t.v2);
  }
  Interval in_k(const Terms& t, double B) const {
    return feasible(b2T_ - B * t.gve - t.rho * B * B * t.v2, -t.ge - 2 * t.rho * B * t.vr, -t.rho);
  }
  Interval in_b(const Terms& t, double K) const {
    return feasible(b2T_ - K * t.ge - t.rho * K * K, -t.gve - 2 * t.rho * K * t.vr, -t.rho * t.v2);
  }
  // Minimum over theta of f(Terms) (f: the value, or the upper end of an interval), on the grid,
  // refined by golden section between the grid neighbours of the worst point.
  template <class F>
  double minimise(F f) const {
    std::size_t best = 0;
    double fb = kInf;
    for (std::size_t i = 0; i < theta_.size(); ++i) {
      const double v = f(terms_[i]);
      if (v < fb || std::isnan(v)) {
        fb = v;
        best = i;
        if (std::isnan(v)) return v;
      }
    }
    if (!std::isfinite(fb)) return fb;
    double a = theta_[best > 0 ? best - 1 : 0], c = theta_[std::min(best + 1, theta_.size() - 1)];
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = c - g * (c - a), x2 = a + g * (c - a);
    double f1 = f(terms(x1)), f2 = f(terms(x2));
    for (int it = 0; it < 80 && c - a > 1e-15 * c; ++it) {
      if (f1 < f2) {
        c = x2; x2 = x1; f2 = f1; x1 = c - g * (c - a); f1 = f(terms(x1));
      } else {
        a = x1; x1 = x2; f1 = f2; x2 = a + g * (c - a); f2 = f(terms(x2));
      }
    }
    return std::min({fb, f1, f2});
  }
  template <class F>
  double maximise(F f) const {
    return -minimise([&](const Terms& t) { return -f(t); });
  }

 private:
  SampledLoop loop_;
  double b2T_;
  std::vector<double> theta_;
  std::vector<Terms> terms_;
  std::vector<double> gk_, gb_;  // position -> sample-averaged force impulse responses (quantisation)
};

double spectral_radius(const SampledLoop& loop, double K, double B) {
  const Eigen::MatrixXd A = loop.closed_loop(K, B);
  if (!A.allFinite()) return kInf;
  return A.eigenvalues().cwiseAbs().maxCoeff();
}

// The smallest stiffness standing for "K -> 0+" in the stability criterion (K = 0 leaves the
// device's integrator pole at z = 1).
double k_eps(const HapticDevice& dev) { return 1e-6 * 2.0 * dev.damping / dev.sample_time; }

// Largest t with ok(t') for all t' in (t0, t], scanning t0*1.1^j up to tmax, then bisecting.
template <class Ok>
double first_loss(Ok ok, double t_start, double t_max) {
  if (!ok(t_start)) return -kInf;
  double lo = t_start, hi = t_start;
  while (true) {
    hi = lo * 1.1;
    if (hi > t_max) return kInf;
    if (!ok(hi)) break;
    lo = hi;
  }
  while (hi - lo > 1e-12 * hi) {
    const double mid = 0.5 * (lo + hi);
    (ok(mid) ? lo : hi) = mid;
  }
  return lo;
}

double k_max_stability(const SampledLoop& loop, double B) {
  const HapticDevice& d = loop.device();
  const double ref = 2.0 * d.damping / d.sample_time;
  const double r = first_loss([&](double K) { return spectral_radius(loop, K, B) < 1.0; }, k_eps(d), 1e8 * ref);
  return r == -kInf ? 0.0 : r;
}
double b_max_stability(const SampledLoop& loop, double K) {
  const HapticDevice& d = loop.device();
  const double Ke = std::max(K, k_eps(d));
  auto ok = [&](double B) { return spectral_radius(loop, Ke, B) < 1.0; };
  if (!ok(0.0)) return -1.0;
  const double ref = d.damping + d.mass / d.sample_time;
  const double r = first_loss(ok, 1e-9 * ref, 1e8 * ref);
  return r == -kInf ? 0.0 : r;
}

// Both conditions (linear P(theta) >= 0 and, with quantisation, the Coulomb condition) define
// convex regions containing their end points' intervals: the bound is the smaller end.
double k_max_passivity(const Passivity& p, double B) {
  const double hi = p.minimise([&](const Terms& t) { return p.in_k(t, B).hi; });
  const double lo = p.maximise([&](const Terms& t) { return p.in_k(t, B).lo; });
  if (!(hi >= 0) || lo > 0 || lo > hi) return 0.0;
  const double q = p.k_quantisation(B);
  if (q < 0) return 0.0;
  return std::min(hi, q);
}
double b_max_passivity(const Passivity& p, double K) {
  const double hi = p.minimise([&](const Terms& t) { return p.in_b(t, K).hi; });
  const double lo = p.maximise([&](const Terms& t) { return p.in_b(t, K).lo; });
  if (lo > 0 || !(hi >= 0) || lo > hi) return -1.0;
  const double q = p.b_quantisation(K);
  if (q < 0) return -1.0;
  return std::min(hi, q);
}

// B_i = i Bu' / (n - 1) printed to 12 significant digits and read back, Bu' = Bu rounded down to 6
// significant digits: the grid prints as decimals (0.3, not 0.30000000000000004), and its end
// stays <= Bu (so it is rendered when Bu is the criterion's b_max).
double grid_value(double bu, int i, int n) {
  if (i == 0 || !(bu > 0)) return 0.0;
  const double q = std::pow(10.0, std::floor(std::log10(bu)) - 5);
  double b6 = std::floor(bu / q * (1 + 1e-12)) * q;  // 1.0 / 1e-5 is 99999.99999999999
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", b6);
  b6 = std::min(bu, std::strtod(buf, nullptr));
  std::snprintf(buf, sizeof buf, "%.12g", b6 * i / (n - 1));
  return std::min(b6, std::strtod(buf, nullptr));
}

}  // namespace

const char* to_string(Criterion c) { return c == Criterion::kPassivity ? "passivity" : "stability"; }

double passivity_function(const HapticDevice& dev, double K, double B, double theta) {
  check(dev);
  if (!(theta > 0 && theta <= kPi)) throw std::invalid_argument("passivity_function: theta must be in (0, pi]");
  const Passivity p(dev);
  return p.value(p.terms(theta), K, B);
}

double passivity_margin(const HapticDevice& dev, double K, double B) {
  check(dev);
  const Passivity p(dev);
  return p.minimise([&](const Terms& t) { return p.value(t, K, B); });
}

double closed_loop_spectral_radius(const HapticDevice& dev, double K, double B) {
  check(dev);
  return spectral_radius(SampledLoop(dev), K, B);
}

double quantisation_margin(const HapticDevice& dev, double K, double B) {
  check(dev);
  return Passivity(dev).quantisation_margin(K, B);
}

bool renders(const HapticDevice& dev, double K, double B, Criterion c) {
  if (c == Criterion::kStability) return closed_loop_spectral_radius(dev, K, B) < 1;
  return passivity_margin(dev, K, B) >= 0 && quantisation_margin(dev, K, B) >= 0;
}

double k_max(const HapticDevice& dev, double B, Criterion c) {
  check(dev);
  if (c == Criterion::kPassivity) return k_max_passivity(Passivity(dev), B);
  return k_max_stability(SampledLoop(dev), B);
}

double b_max(const HapticDevice& dev, double K, Criterion c) {
  check(dev);
  if (c == Criterion::kPassivity) return b_max_passivity(Passivity(dev), K);
  return b_max_stability(SampledLoop(dev), K);
}

ZWidth z_width(const HapticDevice& dev, const ZWidthOptions& opt) {
  check(dev);
  if (opt.points < 2 || opt.points > 100000) throw std::invalid_argument("ZWidthOptions.points must be in [2, 100000]");
  if (!(opt.b_upper >= 0) || !std::isfinite(opt.b_upper))
    throw std::invalid_argument("ZWidthOptions.b_upper must be finite and >= 0");
  ZWidth z;
  z.criterion = opt.criterion;
  std::function<double(double)> kmax, bmax;
  if (opt.criterion == Criterion::kPassivity) {
    auto p = std::make_shared<Passivity>(dev);
    kmax = [p](double B) { return k_max_passivity(*p, B); };
    bmax = [p](double K) { return b_max_passivity(*p, K); };
  } else {
    auto l = std::make_shared<SampledLoop>(dev);
    kmax = [l](double B) { return k_max_stability(*l, B); };
    bmax = [l](double K) { return b_max_stability(*l, K); };
  }
  z.k_max_at_b0 = kmax(0.0);
  z.b_max_at_k0 = bmax(0.0);
  double bu = opt.b_upper;
  if (bu == 0) bu = std::isfinite(z.b_max_at_k0) && z.b_max_at_k0 > 0 ? z.b_max_at_k0 : 10.0 * dev.damping;
  for (int i = 0; i < opt.points; ++i) {
    const double B = grid_value(bu, i, opt.points);
    z.boundary.emplace_back(B, i == 0 ? z.k_max_at_b0 : kmax(B));
  }
  return z;
}

CutoffOptimum best_velocity_cutoff(const HapticDevice& dev, double K, Criterion c, double lo, double hi,
                                   int scan_points) {
  check(dev);
  if (!(lo > 0) || !(hi > lo) || !std::isfinite(hi))
    throw std::invalid_argument("best_velocity_cutoff: need 0 < lo < hi < inf");
  if (scan_points < 3 || scan_points > 10000) throw std::invalid_argument("best_velocity_cutoff: scan_points in [3, 10000]");
  if (!(K >= 0) || !std::isfinite(K)) throw std::invalid_argument("best_velocity_cutoff: K must be finite and >= 0");
  CutoffOptimum r;
  r.k = K;
  r.lo = lo;
  r.hi = hi;
  HapticDevice bd = dev;
  bd.velocity = VelocityEstimate::kBackwardDifference;
  r.b_max_backward = b_max(bd, K, c);
  auto f = [&](double lw) {
    HapticDevice d = dev;
    d.velocity = VelocityEstimate::kDirtyDerivative;
    d.velocity_cutoff = std::exp(lw);
    return b_max(d, K, c);
  };
  const double l0 = std::log(lo), l1 = std::log(hi);
  std::vector<double> lw(static_cast<std::size_t>(scan_points)), fv(lw.size());
  std::size_t best = 0;
  for (std::size_t i = 0; i < lw.size(); ++i) {
    lw[i] = l0 + (l1 - l0) * static_cast<double>(i) / static_cast<double>(lw.size() - 1);
    fv[i] = f(lw[i]);
    if (fv[i] > fv[best]) best = i;
  }
  double bx = lw[best], bf = fv[best];
  if (best > 0 && best + 1 < lw.size()) {
    double a = lw[best - 1], cc = lw[best + 1];
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = cc - g * (cc - a), x2 = a + g * (cc - a), f1 = f(x1), f2 = f(x2);
    while (cc - a > 1e-6) {
      if (f1 > f2) {
        cc = x2; x2 = x1; f2 = f1; x1 = cc - g * (cc - a); f1 = f(x1);
      } else {
        a = x1; x1 = x2; f1 = f2; x2 = a + g * (cc - a); f2 = f(x2);
      }
    }
    if (f1 > bf) { bf = f1; bx = x1; }
    if (f2 > bf) { bf = f2; bx = x2; }
  } else {
    r.at_bound = true;
  }
  r.cutoff = std::exp(bx);
  r.b_max = bf;
  return r;
}

}  // namespace teletune::haptic
