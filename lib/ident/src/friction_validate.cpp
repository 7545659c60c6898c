// Validation of an identified friction model on a second log (B.5): error overall, while moving,
// of the simplified model (6.13), and by speed bin.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "friction_internal.hpp"

namespace teletune::ident {
using namespace detail;

FrictionValidation validate_friction(const control::FrictionModel& model,
                                     const control::FrictionModel& simple, const FrictionData& data,
                                     std::vector<double> edges) {
  FrictionValidation v;
  if (edges.empty()) {
    const double th = model.qd_threshold > 0 ? model.qd_threshold : 1e-3;
    edges = {-kInf, -1.0, -0.1, -0.01, -th, th, 0.01, 0.1, 1.0, kInf};
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  }
  if (!std::is_sorted(edges.begin(), edges.end()) || edges.size() < 2)
    throw std::invalid_argument("validate_friction: bin edges must be increasing");
  v.bins.resize(edges.size() - 1);
  for (std::size_t b = 0; b + 1 < edges.size(); ++b) v.bins[b].lo = edges[b], v.bins[b].hi = edges[b + 1];
  std::vector<double> sq(v.bins.size(), 0), sum(v.bins.size(), 0);
  double ss = 0, ssm = 0, sss = 0;
  std::size_t nm = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const double e = data.tau_f[i] - control::friction_torque(model, data.q[i], data.qd[i]);
    const double es = data.tau_f[i] - control::friction_torque_simplified(simple, data.qd[i]);
    ss += e * e;
    sss += es * es;
    v.max_abs = std::max(v.max_abs, std::abs(e));
    v.max_abs_simple = std::max(v.max_abs_simple, std::abs(es));
    if (std::abs(data.qd[i]) >= model.qd_threshold) ssm += e * e, ++nm;
    auto it = std::upper_bound(edges.begin(), edges.end(), data.qd[i]);
    if (it == edges.begin() || it == edges.end()) continue;
    const auto b = static_cast<std::size_t>(it - edges.begin() - 1);
    SpeedBin& bin = v.bins[b];
    ++bin.count;
    sq[b] += e * e;
    sum[b] += e;
    bin.max_abs = std::max(bin.max_abs, std::abs(e));
  }
  v.samples = data.size();
  const double N = static_cast<double>(std::max<std::size_t>(1, data.size()));
  v.rms = std::sqrt(ss / N);
  v.rms_simple = std::sqrt(sss / N);
  v.rms_moving = nm ? std::sqrt(ssm / static_cast<double>(nm)) : 0.0;
  for (std::size_t b = 0; b < v.bins.size(); ++b)
    if (v.bins[b].count) {
      const double c = static_cast<double>(v.bins[b].count);
      v.bins[b].rms = std::sqrt(sq[b] / c);
      v.bins[b].mean = sum[b] / c;
    }
  return v;
}

}  // namespace teletune::ident
