#include "teletune/tuning/profiles.hpp"

#include <cmath>

#include <fmt/format.h>

#include "teletune/core/error.hpp"
#include "teletune/core/grid.hpp"

namespace teletune::tuning {

ProfileMetrics profile_metrics(const network::PffParams& p, const ProfileOptions& o) {
  ProfileMetrics m;
  network::PffParams p0 = p;
  p0.d = 0.0;  // transparency without delay (4.3)
  const network::HybridMatrix h = network::HybridMatrix::from_pff(p0);
  const std::vector<double> w = logspace(o.wlo, o.whi, static_cast<std::size_t>(o.points));
  for (double x : w) {
    const double zt = std::abs(network::transmitted_impedance(h, o.env, x));
    const double kt = std::abs(network::force_fidelity(h, o.env, x));
    const double ze = std::abs(o.env.at(x));
    m.zt_deviation_db = std::max(m.zt_deviation_db, std::fabs(20 * std::log10(zt / (p.kp * p.kf * ze))));
    m.kt_deviation_db = std::max(m.kt_deviation_db, std::fabs(20 * std::log10(kt / p.kf)));
  }
  m.z_width = network::z_width(h, w);
  m.band = network::analyze_pff(p);
  return m;
}

ProfilesResult make_profiles(const network::PffParams& L, const ProfileOptions& o) {
  if (!(o.wlo > 0) || !(o.whi > o.wlo)) throw UsageError("--band must be WLO:WHI with 0 < WLO < WHI");
  if (!(o.tolerance_db > 0)) throw UsageError("--tolerance-db must be > 0");
  if (!(o.scale_max >= 1)) throw UsageError("--scale-max must be >= 1");
  if (o.scale && !(*o.scale > 0)) throw UsageError("--scale must be > 0");
  ProfilesResult r;
  r.L = L;
  auto scaled = [&](double s) {
    network::PffParams h = L;
    h.ms *= s;
    h.bs *= s;
    h.ks *= s;
    return h;
  };
  r.metrics_L = profile_metrics(L, o);
  auto dev = [&](double s) { return profile_metrics(scaled(s), o).zt_deviation_db; };
  if (o.scale) {
    r.scale = *o.scale;
    r.target_met = dev(r.scale) <= o.tolerance_db;
  } else {
    // Smallest factor meeting the target: log scan, then bisection on the first success.
    const int n = 200;
    double prev = 1.0;
    bool found = dev(1.0) <= o.tolerance_db;
    double s_ok = 1.0;
    if (!found) {
      for (int i = 1; i < n; ++i) {
        const double s = std::pow(o.scale_max, double(i) / (n - 1));
        if (dev(s) <= o.tolerance_db) {
          double lo = prev, hi = s;
          for (int k = 0; k < 60 && hi - lo > 1e-10 * hi; ++k) {
            const double mid = std::sqrt(lo * hi);
            (dev(mid) <= o.tolerance_db ? hi : lo) = mid;
          }
          s_ok = hi;
          found = true;
          break;
        }
        prev = s;
      }
    }
    r.target_met = found;
    r.scale = found ? s_ok : o.scale_max;
  }
  r.H = scaled(r.scale);
  r.metrics_H = profile_metrics(r.H, o);
  return r;
}

}  // namespace teletune::tuning
