#include "teletune/network/transparency.hpp"

#include <cmath>

namespace teletune::network {

cplx transmitted_impedance(const HybridMatrix& h, const Environment& e, double w) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  const cplx Ze = e.at(w);
  return H11 - H12 * Ze * H21 / (1.0 + H22 * Ze);
}

cplx force_fidelity(const HybridMatrix& h, const Environment& e, double w) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  const cplx Ze = e.at(w);
  return H12 - (H11 / H21) * (H22 + 1.0 / Ze);
}

cplx zt_max(const HybridMatrix& h, double w) noexcept {
  cplx H11, H12, H21, H22;
  h.at(w, H11, H12, H21, H22);
  return H11 - H12 * H21 / H22;
}

cplx zt_min(const HybridMatrix& h, double w) noexcept { return h.h11.at(w); }

double z_width(const HybridMatrix& h, const std::vector<double>& w) {
  if (w.size() < 2) return 0.0;
  auto g = [&](double x) {
    return std::fabs(std::log10(std::abs(zt_max(h, x))) - std::log10(std::abs(zt_min(h, x))));
  };
  double acc = 0.0, gp = g(w[0]);
  for (std::size_t i = 1; i < w.size(); ++i) {
    const double gi = g(w[i]);
    acc += 0.5 * (gp + gi) * (w[i] - w[i - 1]);
    gp = gi;
  }
  return acc / (w.back() - w.front());
}

TransparencyResponse transparency_response(const HybridMatrix& h, const Environment& e, const std::vector<double>& w) {
  TransparencyResponse r;
  r.w = w;
  for (double x : w) {
    r.zt.push_back(transmitted_impedance(h, e, x));
    r.kt.push_back(force_fidelity(h, e, x));
    r.zt_max.push_back(zt_max(h, x));
    r.zt_min.push_back(zt_min(h, x));
    r.ze.push_back(e.at(x));
  }
  return r;
}

FrdData to_frd(const TransparencyResponse& r) {
  FrdData d;
  d.sample_time = 0.0;  // a continuous-time model's response
  d.omega = r.w;
  d.response = r.zt;
  d.description = "Zt, transmitted impedance (4.28) [N s/m], operator force per master velocity";
  d.extra = {{"Kt", "force fidelity (4.31) [-], the environment force per operator force", r.kt},
             {"Zt_max", "transmitted impedance for Ze -> inf (2.2) [N s/m]", r.zt_max},
             {"Zt_min", "transmitted impedance for Ze -> 0 (2.2) [N s/m]", r.zt_min},
             {"Ze", "environment impedance be + ke/s [N s/m]", r.ze}};
  return d;
}

}  // namespace teletune::network
