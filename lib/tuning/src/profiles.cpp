#include "teletune/tuning/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>

#include <boost/math/tools/minima.hpp>
#include <fmt/format.h>

#include "teletune/core/error.hpp"
#include "teletune/core/grid.hpp"

namespace teletune::tuning {
namespace {

using cplx = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// z0 and c of |Kt/kf| = |z0 + c / S| (profiles.hpp).
struct KtTerms {
  cplx z0, c;
};

KtTerms kt_terms(const network::PffParams& L, const ProfileOptions& o, double w) noexcept {
  const cplx s(0.0, w);
  const cplx H11 = L.mm * s + L.bm + L.km / s;
  const cplx Zs = L.ms * s + L.bs + L.ks / s;
  const cplx Ze = o.env.at(w);
  const double kk = L.kp * L.kf;
  const cplx rot = o.fidelity == FidelityModel::kDelayed ? std::polar(1.0, 2.0 * w * L.d) : cplx(1.0);
  return {1.0 + rot * H11 / (kk * Ze), rot * H11 / (kk * Zs)};
}

// Smallest factor from which every larger one meets the tolerance at w (0 t = 1/S form: returns
// S_w = 1/t_w; +inf when even S = inf misses it).
double scale_at(const network::PffParams& L, const ProfileOptions& o, double w) noexcept {
  const KtTerms k = kt_terms(L, o, w);
  const double hi2 = std::pow(10.0, o.tolerance_db / 10.0), lo2 = 1.0 / hi2;
  const double n0 = std::norm(k.z0);
  if (!(n0 <= hi2 && n0 >= lo2)) return kInf;
  const double A = std::norm(k.c);
  if (!(A > 0.0)) return 0.0;
  const double B = 2.0 * std::real(k.z0 * std::conj(k.c));
  // |z0 + c t|^2 = hi2: one positive root (the constant term is <= 0), in cancellation-free form.
  const double Dh = B * B + 4.0 * A * (hi2 - n0);
  double t = 2.0 * (hi2 - n0) / (B + std::sqrt(Dh));
  // |z0 + c t|^2 = lo2: positive roots only when the line heads towards the origin.
  const double Dl = B * B - 4.0 * A * (n0 - lo2);
  if (B < 0.0 && Dl >= 0.0) t = std::min(t, 2.0 * (n0 - lo2) / (-B + std::sqrt(Dl)));
  return t > 0.0 ? 1.0 / t : kInf;
}

// max over the band of f(w): log grid, then Brent on the best cell. Returns {max, argmax}.
template <class F>
std::pair<double, double> band_max(const ProfileOptions& o, F f) {
  const int n = std::max(o.points, 2);
  const double a = std::log(o.wlo), b = std::log(o.whi);
  int ib = 0;
  double fb = -kInf;
  for (int i = 0; i < n; ++i) {
    const double v = f(std::exp(a + (b - a) * i / (n - 1)));
    if (std::isnan(v)) return {v, 0.0};
    if (v > fb) {
      fb = v;
      ib = i;
    }
  }
  double wb = std::exp(a + (b - a) * ib / (n - 1));
  if (!std::isfinite(fb)) return {fb, wb};
  std::uintmax_t it = 100;
  auto r = boost::math::tools::brent_find_minima([&](double x) { return -f(std::exp(x)); },
                                                 a + (b - a) * std::max(0, ib - 1) / (n - 1),
                                                 a + (b - a) * std::min(n - 1, ib + 1) / (n - 1), 50, it);
  if (-r.second > fb) {
    fb = -r.second;
    wb = std::exp(r.first);
  }
  return {fb, wb};
}

network::PffParams scaled(const network::PffParams& L, double s) {
  network::PffParams h = L;
  h.ms *= s;
  h.bs *= s;
  h.ks *= s;
  return h;
}

}  // namespace

const char* to_string(FidelityModel m) { return m == FidelityModel::kDelayed ? "delayed" : "delay-free"; }

std::string ProfileOptions::validate() const {
  if (!(wlo > 0) || !(whi > wlo) || !std::isfinite(whi) || wlo < 1e-6 || whi > 1e6)
    return fmt::format("--band must be WLO:WHI with 1e-6 <= WLO < WHI <= 1e6 rad/s, got {}:{}", wlo, whi);
  if (!(tolerance_db > 0) || tolerance_db > 60) return fmt::format("--tolerance-db must be in (0, 60] dB, got {}", tolerance_db);
  if (!(scale_max >= 1) || scale_max > 1e12) return fmt::format("--scale-max must be in [1, 1e12], got {}", scale_max);
  auto lim = [](const char* n, double v) -> std::string {
    if (v == kNone) return {};
    if (!(v > 0) || !std::isfinite(v)) return fmt::format("--{} must be > 0 and finite, got {}", n, v);
    return {};
  };
  for (auto [n, v] : {std::pair{"ks-max", ks_max}, std::pair{"ms-max", ms_max}, std::pair{"force-max", force_max},
                      std::pair{"penetration-max", penetration_max}})
    if (std::string e = lim(n, v); !e.empty()) return e;
  if ((force_max == kNone) != (penetration_max == kNone))
    return "--force-max and --penetration-max go together (ks <= force_max / penetration_max)";
  if (scale && (!(*scale > 0) || !std::isfinite(*scale) || *scale > 1e12))
    return fmt::format("--scale must be in (0, 1e12], got {}", *scale);
  if (!(env.be >= 0) || !std::isfinite(env.be) || env.be > 1e12) return fmt::format("--be must be in [0, 1e12], got {}", env.be);
  if (!(env.ke > 0) || !std::isfinite(env.ke) || env.ke > 1e15) return fmt::format("--ke must be in (0, 1e15], got {}", env.ke);
  return {};
}

double kt_over_kf(const network::PffParams& L, double S, const ProfileOptions& o, double w) noexcept {
  const KtTerms k = kt_terms(L, o, w);
  return std::abs(k.z0 + k.c / S);
}

double required_scale(const network::PffParams& L, const ProfileOptions& o) {
  return band_max(o, [&](double w) { return scale_at(L, o, w); }).first;
}

ProfileMetrics profile_metrics(const network::PffParams& p, const ProfileOptions& o) {
  ProfileMetrics m;
  auto [dev, wdev] = band_max(o, [&](double w) { return std::fabs(20.0 * std::log10(kt_over_kf(p, 1.0, o, w))); });
  m.kt_deviation_db = dev;
  m.kt_worst_w = wdev;
  network::PffParams p0 = p;
  p0.d = 0.0;  // transmitted impedance and Z-width without delay (4.3)
  const network::HybridMatrix h = network::HybridMatrix::from_pff(p0);
  m.zt_deviation_db = band_max(o, [&](double w) {
                        const double zt = std::abs(network::transmitted_impedance(h, o.env, w));
                        return std::fabs(20.0 * std::log10(zt / (p.kp * p.kf * std::abs(o.env.at(w)))));
                      }).first;
  m.z_width = network::z_width(h, logspace(o.wlo, o.whi, static_cast<std::size_t>(o.points)));
  m.band = network::analyze_pff(p);
  return m;
}

ProfilesResult make_profiles(const network::PffParams& L, const ProfileOptions& o) {
  if (std::string e = o.validate(); !e.empty()) throw UsageError(e);
  ProfilesResult r;
  r.L = L;
  r.scale_cap = o.scale_max;
  r.limited_by = "--scale-max";
  auto cap = [&](double c, const char* name, const char* what, double l_value) {
    if (c == ProfileOptions::kNone) return;
    if (c / l_value < 1.0)
      throw UsageError(fmt::format("{} = {:.6g} is below profile L's {} = {:.6g}: profile H scales L by S >= 1",
                                   name, c, what, l_value));
    if (c / l_value < r.scale_cap) {
      r.scale_cap = c / l_value;
      r.limited_by = name;
    }
  };
  cap(o.ks_max, "--ks-max", "ks", L.ks);
  cap(o.ms_max, "--ms-max", "ms", L.ms);
  if (o.force_max != ProfileOptions::kNone) cap(o.force_max / o.penetration_max, "--force-max / --penetration-max", "ks", L.ks);
  auto dev = [&](double s) {
    return band_max(o, [&](double w) { return std::fabs(20.0 * std::log10(kt_over_kf(L, s, o, w))); }).first;
  };
  r.scale_required = required_scale(L, o);
  if (o.scale) {
    r.user_scale = true;
    r.scale = *o.scale;
    r.target_met = dev(r.scale) <= o.tolerance_db * (1 + 1e-12);
  } else if (r.scale_required <= r.scale_cap) {
    r.scale = std::max(1.0, r.scale_required);
    r.target_met = true;
  } else {
    // Out of reach within the limits: the factor in [1, cap] with the smallest deviation.
    const int n = 41;
    const double b = std::log(r.scale_cap);
    int ib = n - 1;
    double fb = kInf;
    for (int i = n - 1; i >= 0; --i) {
      const double v = dev(std::exp(b * i / (n - 1)));
      if (v < fb) {
        fb = v;
        ib = i;
      }
    }
    double ls = b * ib / (n - 1);
    if (ib > 0 && ib < n - 1) {
      std::uintmax_t it = 60;
      auto m = boost::math::tools::brent_find_minima([&](double x) { return dev(std::exp(x)); }, b * (ib - 1) / (n - 1),
                                                     b * (ib + 1) / (n - 1), 40, it);
      if (m.second < fb) ls = m.first;
    }
    r.scale = ib == n - 1 ? r.scale_cap : std::exp(ls);
    r.target_met = false;
  }
  r.H = scaled(L, r.scale);
  r.metrics_L = profile_metrics(L, o);
  r.metrics_H = profile_metrics(r.H, o);
  return r;
}

}  // namespace teletune::tuning
