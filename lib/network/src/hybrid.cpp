#include "teletune/network/hybrid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <Eigen/Dense>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/toms748_solve.hpp>
#include <fmt/format.h>
#include <unsupported/Eigen/Polynomials>

#include "teletune/core/error.hpp"

namespace teletune::network {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

std::vector<double> trimmed(const std::vector<double>& c) {
  std::size_t i = 0;
  while (i + 1 < c.size() && c[i] == 0.0) ++i;
  return std::vector<double>(c.begin() + static_cast<long>(i), c.end());
}

cplx polyval(const std::vector<double>& c, cplx s) {
  cplx r = 0.0;
  for (double a : c) r = r * s + a;
  return r;
}

cplx polyder_val(const std::vector<double>& c, cplx s) {
  cplx r = 0.0;
  const std::size_t n = c.size();
  for (std::size_t i = 0; i + 1 < n; ++i) r = r * s + c[i] * static_cast<double>(n - 1 - i);
  return r;
}

std::vector<cplx> roots_of(const std::vector<double>& desc) {
  std::vector<double> c = trimmed(desc);
  if (c.size() <= 1) return {};
  // Roots at zero: strip trailing zeros (exact zeros, which the companion solver blurs).
  std::vector<cplx> out;
  while (c.size() > 1 && c.back() == 0.0) {
    out.emplace_back(0.0, 0.0);
    c.pop_back();
  }
  if (c.size() <= 1) return out;
  Eigen::VectorXd asc(static_cast<long>(c.size()));
  for (std::size_t i = 0; i < c.size(); ++i) asc[static_cast<long>(i)] = c[c.size() - 1 - i];
  Eigen::PolynomialSolver<double, Eigen::Dynamic> solver;
  solver.compute(asc);
  for (long i = 0; i < solver.roots().size(); ++i) out.push_back(solver.roots()[i]);
  return out;
}

double root_scale(const std::vector<cplx>& r) {
  double s = 0;
  for (auto z : r) s = std::max(s, std::abs(z));
  return std::max(s, 1.0);
}

}  // namespace

cplx RationalTF::at(double w) const noexcept {
  const cplx s(0.0, w);
  cplx v = polyval(num, s) / polyval(den, s);
  if (delay != 0.0) v *= std::exp(cplx(0.0, -w * delay));
  return v;
}

bool RationalTF::is_zero() const {
  return std::all_of(num.begin(), num.end(), [](double a) { return a == 0.0; });
}

std::string RationalTF::validate() const {
  if (num.empty()) return "num is empty: expected an array of coefficients (descending powers of s)";
  if (den.empty()) return "den is empty: expected an array of coefficients (descending powers of s)";
  for (double a : num)
    if (!std::isfinite(a)) return "num has a non-finite coefficient";
  for (double a : den)
    if (!std::isfinite(a)) return "den has a non-finite coefficient";
  if (!std::isfinite(delay) || delay < 0) return fmt::format("delay must be >= 0 s, got {}", delay);
  std::vector<double> d = trimmed(den);
  if (d.size() == 1 && d[0] == 0.0) return "all-zero denominator";
  std::vector<double> n = trimmed(num);
  const long degn = (n.size() == 1 && n[0] == 0.0) ? 0 : static_cast<long>(n.size()) - 1;
  const long degd = static_cast<long>(d.size()) - 1;
  if (degn > degd + 1)
    return fmt::format("improper entry: numerator degree {} exceeds denominator degree {} by more than 1 "
                       "(a mechanical immittance grows at most like a mass, m s)", degn, degd);
  return {};
}

std::vector<cplx> RationalTF::poles() const { return roots_of(den); }

cplx RationalTF::residue(cplx p) const {
  std::vector<double> d = trimmed(den);
  cplx v = polyval(num, p) / polyder_val(d, p);
  if (delay != 0.0) v *= std::exp(-delay * p);
  return v;
}

HybridMatrix HybridMatrix::from_pff(const PffParams& p) {
  HybridMatrix h;
  h.h11 = {{p.mm, p.bm, p.km}, {1.0, 0.0}, 0.0};   // (4.6) s mm + bm + km / s
  h.h12 = {{p.kf}, {1.0}, p.d};                    // (4.7) kf e^{-ds}
  h.h21 = {{-p.kp}, {1.0}, p.d};                   // (4.8) -kp e^{-ds}
  h.h22 = {{1.0, 0.0}, {p.ms, p.bs, p.ks}, 0.0};   // (4.9) s / (ms s^2 + bs s + ks)
  return h;
}

HybridMatrix HybridMatrix::ideal(double d) {
  HybridMatrix h;
  h.h11 = {{0.0}, {1.0}, 0.0};
  h.h12 = {{1.0}, {1.0}, d};
  h.h21 = {{-1.0}, {1.0}, d};
  h.h22 = {{0.0}, {1.0}, 0.0};
  return h;
}

void HybridMatrix::at(double w, cplx& H11, cplx& H12, cplx& H21, cplx& H22) const noexcept {
  H11 = h11.at(w);
  H12 = h12.at(w);
  H21 = h21.at(w);
  H22 = h22.at(w);
}

double HybridMatrix::max_delay() const noexcept {
  return std::max({h11.delay, h22.delay, h12.delay + h21.delay, h12.delay, h21.delay});
}

namespace {
PoleCheck check_entry_poles(const RationalTF& tf, const char* name, bool require_real_positive) {
  PoleCheck pc;
  if (tf.is_zero()) return pc;
  std::vector<cplx> ps = tf.poles();
  const double scale = root_scale(ps);
  const double tol = 1e-9 * scale;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const cplx p = ps[i];
    if (p.real() > tol) {
      pc.ok = false;
      pc.reason = fmt::format("{} has a pole in the right half plane at {:.6g}{:+.6g}j", name, p.real(), p.imag());
      return pc;
    }
    if (std::fabs(p.real()) <= tol) {
      for (std::size_t j = 0; j < ps.size(); ++j)
        if (j != i && std::abs(ps[j] - p) <= 1e-6 * scale) {
          pc.ok = false;
          pc.reason = fmt::format("{} has a repeated pole on the imaginary axis at {:+.6g}j", name, p.imag());
          return pc;
        }
      const cplx r = tf.residue(cplx(0.0, p.imag()));
      if (require_real_positive &&
          (std::fabs(r.imag()) > 1e-9 * std::max(1.0, std::abs(r)) || r.real() < 0.0)) {
        pc.ok = false;
        pc.reason = fmt::format("{} has the imaginary-axis pole {:+.6g}j with residue {:.6g}{:+.6g}j "
                                "(must be real and >= 0)", name, p.imag(), r.real(), r.imag());
        return pc;
      }
    }
  }
  return pc;
}
}  // namespace

PoleCheck llewellyn_pole_conditions(const HybridMatrix& h) {
  PoleCheck a = check_entry_poles(h.h11, "H11", true);
  if (!a.ok) return a;
  return check_entry_poles(h.h22, "H22", true);
}

PoleCheck raisbeck_pole_conditions(const HybridMatrix& h) {
  for (auto [tf, name, rp] : {std::tuple{&h.h11, "H11", true}, std::tuple{&h.h22, "H22", true},
                              std::tuple{&h.h12, "H12", false}, std::tuple{&h.h21, "H21", false}}) {
    PoleCheck c = check_entry_poles(*tf, name, rp);
    if (!c.ok) return c;
  }
  // Residue condition R11 R22 - |R12|^2 >= 0 at common imaginary-axis poles of H12/H21.
  for (const cplx p : h.h12.is_zero() ? std::vector<cplx>{} : h.h12.poles()) {
    if (std::fabs(p.real()) > 1e-9 * root_scale({p})) continue;
    const cplx s(0.0, p.imag());
    auto res = [&](const RationalTF& tf) -> cplx {
      if (tf.is_zero()) return 0.0;
      for (const cplx q : tf.poles())
        if (std::abs(q - p) <= 1e-6 * root_scale({p})) return tf.residue(s);
      return 0.0;
    };
    const cplx r11 = res(h.h11), r22 = res(h.h22), r12 = res(h.h12);
    if (r11.real() * r22.real() - std::norm(r12) < -1e-12) {
      PoleCheck c;
      c.ok = false;
      c.reason = fmt::format("residues at the imaginary-axis pole {:+.6g}j violate R11 R22 - |R12|^2 >= 0", p.imag());
      return c;
    }
  }
  return {};
}

double llewellyn_eta(const HybridMatrix& h, double w) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  const cplx P = H12 * H21;
  return 2.0 * H11.real() * H22.real() - P.real() - std::abs(P);
}

double llewellyn_margin(const HybridMatrix& h, double w) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  const cplx P = H12 * H21;
  const double eta = 2.0 * H11.real() * H22.real() - P.real() - std::abs(P);
  return std::min({H11.real(), H22.real(), eta});
}

double llewellyn_envelope(const HybridMatrix& h, double w) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  return 2.0 * H11.real() * H22.real() - 2.0 * std::abs(H12 * H21);
}

double raisbeck_margin(const HybridMatrix& h, double w) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  const double a = H12.real() + H21.real();
  const double b = H12.imag() - H21.imag();
  return std::min({H11.real(), H22.real(), 4.0 * H11.real() * H22.real() - a * a - b * b});
}

double scattering_gain(const HybridMatrix& h, double w, double b0) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  Eigen::Matrix2cd Hn;
  Hn << H11 / b0, H12, H21, H22 * b0;
  const Eigen::Matrix2cd I = Eigen::Matrix2cd::Identity();
  const Eigen::Matrix2cd M = Hn + I;
  if (std::abs(M.determinant()) < 1e-300) return kInf;
  Eigen::Matrix2cd S = (Hn - I) * M.inverse();
  S.row(1) *= -1.0;
  Eigen::JacobiSVD<Eigen::Matrix2cd> svd(S);
  return svd.singularValues()(0);
}

namespace {
void scales(const HybridMatrix& h, double& lo, double& hi) {
  lo = kInf;
  hi = 0;
  for (const RationalTF* tf : {&h.h11, &h.h12, &h.h21, &h.h22}) {
    for (const auto& r : {roots_of(tf->num), roots_of(tf->den)})
      for (cplx z : r) {
        const double m = std::abs(z);
        if (m > 0) {
          lo = std::min(lo, m);
          hi = std::max(hi, m);
        }
      }
  }
  if (!(hi > 0)) {
    lo = 1.0;
    hi = 1.0;
  }
}

/// Longest frequency scan accepted: a point of the passivity scan (Raisbeck margin and the
/// scattering SVD) costs about 1 us, so 1.5e6 points bound every scan to about 1.5 s (issue 18:
/// every analysis answers or refuses within 2 s).
constexpr double kMaxScanPoints = 1.5e6;

struct Scan {
  double wmin, wmax, ratio, max_step;
  double next(double w) const { return std::min({w * ratio, w + max_step, wmax}); }
};

Scan make_scan(const HybridMatrix& h, const GridOptions& g) {
  double lo, hi;
  scales(h, lo, hi);
  const double dmax = h.max_delay();
  Scan s;
  s.wmin = g.wmin > 0 ? g.wmin : 1e-3 * lo;
  s.wmax = g.wmax > 0 ? g.wmax : std::max(1e3 * hi, dmax > 0 ? 20.0 * kPi / dmax : 0.0);
  if (!(s.wmax > s.wmin))
    throw UsageError(fmt::format("frequency grid: wmax ({}) must exceed wmin ({})", s.wmax, s.wmin));
  s.ratio = std::pow(10.0, 1.0 / std::max(1, g.points_per_decade));
  s.max_step = dmax > 0 ? (2.0 * kPi / dmax) / std::max(4, g.samples_per_delay_period) : kInf;
  // Upper bound of the scan's length: logarithmic steps plus the linear steps the delay period
  // forces. Past kMaxScanPoints the scan would run for minutes (or forever): refuse up front.
  const double n_log = std::log(s.wmax / s.wmin) / std::log(s.ratio);
  const double n_lin = std::isfinite(s.max_step) ? (s.wmax - s.wmin) / s.max_step : 0.0;
  if (!(n_log + n_lin <= kMaxScanPoints))
    throw UsageError(fmt::format(
        "frequency grid: scanning [{:.4g}, {:.4g}] rad/s needs about {:.3g} points ({} per decade{}), more than "
        "the limit of {:.0e}; the parameters' scales span too far for a grid scan: give --wmin/--wmax to "
        "bound the band of interest",
        s.wmin, s.wmax, n_log + n_lin, g.points_per_decade,
        std::isfinite(s.max_step) ? fmt::format(" and one every {:.3g} rad/s for the largest delay term, {:.3g} s", s.max_step, dmax)
                                  : std::string(),
        kMaxScanPoints));
  return s;
}

template <class F>
double refine_root(F f, double lo, double hi, double flo, double fhi) {
  if (flo == 0.0) return lo;
  if (fhi == 0.0) return hi;
  std::uintmax_t it = 200;
  auto r = boost::math::tools::toms748_solve(f, lo, hi, flo, fhi, boost::math::tools::eps_tolerance<double>(35), it);
  return 0.5 * (r.first + r.second);
}
}  // namespace

std::vector<double> analysis_grid(const HybridMatrix& h, const GridOptions& g) {
  Scan s = make_scan(h, g);
  std::vector<double> w;
  for (double x = s.wmin;; x = s.next(x)) {
    w.push_back(x);
    if (x >= s.wmax || w.size() > 20'000'000) break;
  }
  return w;
}

HybridStability analyze_hybrid(const HybridMatrix& h, const GridOptions& g) {
  HybridStability out;
  Scan s = make_scan(h, g);
  out.wmin = s.wmin;
  out.wmax = s.wmax;
  out.poles = llewellyn_pole_conditions(h);
  if (!out.poles.ok) {
    out.band = Band::kEmpty;
    out.w1 = kInf;
    out.w2 = kInf;
  } else {
    auto f = [&](double w) { return llewellyn_margin(h, w); };
    double w = s.wmin, fw = f(w);
    bool in_band = fw >= 0.0;
    bool have_w1 = in_band;
    out.w1 = in_band ? 0.0 : kInf;
    bool done = false;
    while (w < s.wmax && !done) {
      check_interrupted();
      const double wn = s.next(w);
      const double fn = f(wn);
      if (!have_w1 && fn >= 0.0) {
        out.w1 = refine_root(f, w, wn, fw, fn);
        have_w1 = true;
      } else if (have_w1 && fn < 0.0) {
        out.w2 = refine_root(f, w, wn, fw, fn);
        done = true;
      }
      w = wn;
      fw = fn;
    }
    if (!have_w1) {
      out.band = Band::kEmpty;
    } else {
      out.band = done ? Band::kBounded : Band::kUnbounded;
    }
  }
  // Envelope: upper end of its first non-negative region.
  {
    auto f = [&](double w) { return llewellyn_envelope(h, w); };
    double w = s.wmin, fw = f(w);
    bool seen_pos = fw >= 0.0;
    while (w < s.wmax) {
      const double wn = s.next(w);
      const double fn = f(wn);
      if (!seen_pos && fn >= 0.0) seen_pos = true;
      else if (seen_pos && fn < 0.0) {
        out.w2_envelope = refine_root(f, w, wn, fw, fn);
        break;
      }
      w = wn;
      fw = fn;
    }
  }
  out.envelope_conservative = !(out.w2 < out.w2_envelope);
  return out;
}

PassivityResult analyze_passivity(const HybridMatrix& h, double b0, const GridOptions& g) {
  PassivityResult out;
  Scan s = make_scan(h, g);
  out.wmin = s.wmin;
  out.wmax = s.wmax;
  out.poles = raisbeck_pole_conditions(h);
  double worst = kInf, worst_w = s.wmin, smax = -1, smax_w = s.wmin;
  double prev_w = s.wmin, best_lo = s.wmin, best_hi = s.wmin;
  bool pending_hi = false;
  std::size_t n = 0;
  for (double w = s.wmin;; w = s.next(w)) {
    if ((++n & 0xFFF) == 0) check_interrupted();
    const double r = raisbeck_margin(h, w);
    if (r < worst) {
      worst = r;
      worst_w = w;
    }
    if (pending_hi) {
      best_hi = w;
      pending_hi = false;
    }
    const double sg = scattering_gain(h, w, b0);
    if (sg > smax) {
      smax = sg;
      smax_w = w;
      best_lo = prev_w;
      best_hi = w;
      pending_hi = true;
    }
    prev_w = w;
    if (w >= s.wmax) break;
  }
  // Refine the scattering peak with Brent's method between its grid neighbours.
  if (best_hi > best_lo && std::isfinite(smax)) {
    std::uintmax_t it = 100;
    auto r = boost::math::tools::brent_find_minima([&](double x) { return -scattering_gain(h, x, b0); },
                                                   best_lo, best_hi, 40, it);
    if (-r.second > smax) {
      smax = -r.second;
      smax_w = r.first;
    }
  }
  out.raisbeck_worst_w = worst_w;
  out.raisbeck_worst_value = worst;
  out.raisbeck_ok = worst >= -1e-12;
  out.scattering_norm = smax;
  out.scattering_worst_w = smax_w;
  out.passive = out.poles.ok && out.raisbeck_ok;
  return out;
}

}  // namespace teletune::network
