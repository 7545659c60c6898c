#include "teletune/control_io/stability_check.hpp"

#include <cmath>

#include <fmt/format.h>

#include "teletune/control_io/tuning.hpp"

namespace teletune::tuning_file {
namespace {

// 4 significant digits without float noise or an exponent's padding: 1e6, 2309, 0.104, 1.5e-5.
std::string short_num(double v) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "nan");
  std::string s = fmt::format("{:.4g}", v);
  const auto e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mant = s.substr(0, e), ex = s.substr(e + 1);
  const bool neg = ex[0] == '-';
  ex = ex.substr(ex[0] == '-' || ex[0] == '+' ? 1 : 0);
  while (ex.size() > 1 && ex[0] == '0') ex.erase(0, 1);
  return mant + "e" + (neg ? "-" : "") + ex;
}

ProfileStability analyse(const Tuning& t, const SlaveProfile& s, const char* name, double d_eff) {
  ProfileStability r;
  r.name = name;
  network::PffParams& p = r.params;
  p.mm = t.master.mm;
  p.bm = t.master.bm;
  p.km = t.master.km;
  p.ms = s.ms;
  p.bs = s.bs;
  p.ks = s.ks;
  p.kp = t.kp;
  p.kf = t.kf;
  p.d = d_eff;
  if (std::string e = p.validate(); !e.empty()) {
    r.reason = "parameters invalid for the analysis: " + e;
    return r;
  }
  r.band = network::analyze_pff(p);
  r.stable_from_zero = !r.band.early_crossing && r.band.w1 == 0.0;
  if (r.stable_from_zero) return r;
  if (r.band.early_crossing) {
    // (4.18): Lambda's w^2 coefficient is 2 (bm bs / ks^2 - kp kf d^2), negative iff ks > (4.19).
    if (p.ks > r.band.ks_bound)
      r.reason = fmt::format("early crossing: ks = {} > bound {} N/m of (4.19)", short_num(p.ks),
                             short_num(r.band.ks_bound));
    else
      r.reason = fmt::format("early crossing: ks = {} at the bound {} N/m of (4.19), the w^4 term of (4.18) is "
                             "negative", short_num(p.ks), short_num(r.band.ks_bound));
  } else {
    r.reason = fmt::format("unstable from w = 0 to w1 = {} rad/s", short_num(r.band.w1));
  }
  return r;
}

}  // namespace

StabilityCheck check_stability(const Tuning& t) {
  StabilityCheck c;
  c.d_eff = t.design_delay + t.sample_time;
  c.L = analyse(t, t.L, "L", c.d_eff);
  c.H = analyse(t, t.H, "H", c.d_eff);
  return c;
}

std::string stability_message(const StabilityCheck& c, const ProfileStability& p, const std::string& file,
                              bool refused) {
  if (p.stable_from_zero) return {};
  std::string m = fmt::format("{}: profiles.{} is not absolutely stable from w = 0 at d + T = {} s ({})", file,
                              p.name, fmt::format("{:.6g}", c.d_eff), p.reason);
  if (refused) return m + "; refused";
  if (std::string(p.name) == "H")
    return m + "; reported, not refused: profile H is not meant to be stable under delay in contact (4.5)";
  return m;
}

}  // namespace teletune::tuning_file
