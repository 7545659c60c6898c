#include "teletune/ident/friction_select.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace teletune::ident {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

FrictionHoldout friction_holdout_split(const FrictionData& d, double fraction, double min_speed,
                                       std::size_t min_samples) {
  FrictionHoldout h;
  const std::size_t n = d.size();
  if (d.qd.size() != n) throw std::invalid_argument("friction_holdout_split: sizes differ");
  if (!(fraction > 0 && fraction < 1)) {
    h.how = "no held-out split (fraction 0)";
    return h;
  }
  // Prefix counts of the moving samples per direction.
  std::vector<std::size_t> cp(n + 1, 0), cn(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    cp[i + 1] = cp[i] + (d.qd[i] >= min_speed);
    cn[i + 1] = cn[i] + (d.qd[i] <= -min_speed);
  }
  const bool want_p = cp[n] >= 2 * min_samples, want_n = cn[n] >= 2 * min_samples;
  if (!want_p && !want_n) {
    h.how = fmt::format("no held-out split: fewer than 2 x {} moving samples in either direction", min_samples);
    return h;
  }
  auto side = [&](std::size_t i) { return d.qd[i] >= min_speed ? 1 : (d.qd[i] <= -min_speed ? -1 : 0); };
  const double N = static_cast<double>(n);
  double best_gap = kInf;
  for (std::size_t i = 1; i < n; ++i) {
    const int s = side(i);
    if (s == 0 || s == side(i - 1)) continue;  // not the start of a motion run
    const double f = static_cast<double>(n - i) / N;
    if (f < 0.5 * fraction || f > 0.5) continue;
    const std::size_t ep = cp[i], en = cn[i], vp = cp[n] - cp[i], vn = cn[n] - cn[i];
    if (want_p && (ep < min_samples || vp < min_samples)) continue;
    if (want_n && (en < min_samples || vn < min_samples)) continue;
    const double gap = std::abs(f - fraction);
    if (gap < best_gap) {
      best_gap = gap;
      h.first = i, h.fraction = f, h.estimation_pos = ep, h.estimation_neg = en, h.validation_pos = vp,
      h.validation_neg = vn;
    }
  }
  const char* dirs = want_p && want_n ? "both directions" : (want_p ? "the positive direction" : "the negative direction");
  if (h.first == 0) {
    h.how = fmt::format("no held-out split: no start of a motion run leaves a tail of {:g} to 50 % of the log with "
                        ">= {} moving samples in {} on both sides of the split",
                        50 * fraction, min_samples, dirs);
    return h;
  }
  h.how = fmt::format("the last {:.1f} % of the log (target {:g} %), from the start of a motion run at sample {}, "
                      "so that estimation and validation both hold >= {} moving samples in {}",
                      100 * h.fraction, 100 * fraction, h.first, min_samples, dirs);
  return h;
}

FrictionData friction_slice(const FrictionData& d, std::size_t a, std::size_t b) {
  b = std::min(b, d.size());
  a = std::min(a, b);
  auto cut = [&](const std::vector<double>& v) {
    return v.size() == d.size() ? std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(a),
                                                      v.begin() + static_cast<std::ptrdiff_t>(b))
                                : std::vector<double>{};
  };
  FrictionData s;
  s.q = cut(d.q), s.qd = cut(d.qd), s.tau_f = cut(d.tau_f), s.qdd = cut(d.qdd), s.t = cut(d.t);
  return s;
}

double friction_fit_percent(const std::vector<double>& pred, const std::vector<double>& y) {
  if (pred.size() != y.size()) throw std::invalid_argument("friction_fit_percent: sizes differ");
  if (y.empty()) return std::numeric_limits<double>::quiet_NaN();
  double m = 0;
  for (double v : y) m += v;
  m /= static_cast<double>(y.size());
  double se = 0, sv = 0;
  for (std::size_t i = 0; i < y.size(); ++i) se += (y[i] - pred[i]) * (y[i] - pred[i]), sv += (y[i] - m) * (y[i] - m);
  if (!(sv > 0)) return std::numeric_limits<double>::quiet_NaN();
  return 100.0 * (1.0 - std::sqrt(se / sv));
}

FrictionModelScore score_friction_prediction(const std::string& name, std::size_t k,
                                             const std::vector<double>& pred, const FrictionData& d,
                                             double th, std::vector<double> edges) {
  if (pred.size() != d.size() || d.tau_f.size() != d.size() || d.qd.size() != d.size())
    throw std::invalid_argument("score_friction_prediction: sizes differ");
  if (edges.empty()) {
    const double e = th > 0 ? th : 1e-3;
    edges = {-kInf, -1.0, -0.1, -0.01, -e, e, 0.01, 0.1, 1.0, kInf};
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  }
  if (!std::is_sorted(edges.begin(), edges.end()) || edges.size() < 2)
    throw std::invalid_argument("score_friction_prediction: bin edges must be increasing");
  FrictionModelScore s;
  s.name = name;
  s.parameters = k;
  s.samples = d.size();
  s.bins.resize(edges.size() - 1);
  for (std::size_t b = 0; b + 1 < edges.size(); ++b) s.bins[b].lo = edges[b], s.bins[b].hi = edges[b + 1];
  std::vector<double> sq(s.bins.size(), 0), sum(s.bins.size(), 0);
  double ss = 0, ssm = 0;
  std::size_t nm = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double e = d.tau_f[i] - pred[i];
    ss += e * e;
    s.max_abs = std::max(s.max_abs, std::abs(e));
    if (std::abs(d.qd[i]) >= th) ssm += e * e, ++nm;
    auto it = std::upper_bound(edges.begin(), edges.end(), d.qd[i]);
    if (it == edges.begin() || it == edges.end()) continue;
    const auto b = static_cast<std::size_t>(it - edges.begin() - 1);
    ++s.bins[b].count;
    sq[b] += e * e;
    sum[b] += e;
    s.bins[b].max_abs = std::max(s.bins[b].max_abs, std::abs(e));
  }
  const double N = static_cast<double>(std::max<std::size_t>(1, d.size()));
  s.rms = std::sqrt(ss / N);
  s.fit_percent = friction_fit_percent(pred, d.tau_f);
  s.rms_moving = nm ? std::sqrt(ssm / static_cast<double>(nm)) : 0.0;
  const double rss = std::max(ss, 1e-300);
  s.aic = N * std::log(rss / N) + 2.0 * static_cast<double>(k);
  s.bic = N * std::log(rss / N) + static_cast<double>(k) * std::log(N);
  for (std::size_t b = 0; b < s.bins.size(); ++b)
    if (s.bins[b].count) {
      const double c = static_cast<double>(s.bins[b].count);
      s.bins[b].rms = std::sqrt(sq[b] / c);
      s.bins[b].mean = sum[b] / c;
    }
  return s;
}

FrictionModelSelection select_friction_model(const FrictionFitResult& fit, const FrictionData& d,
                                             const DynamicFrictionFits& dyn) {
  const std::size_t n = d.size();
  if (d.qd.size() != n || d.tau_f.size() != n) throw std::invalid_argument("select_friction_model: sizes differ");
  std::size_t k_static = 0;
  for (const auto& p : fit.params)
    if (p.status != Identifiability::kFixed && p.status != Identifiability::kNoData &&
        p.status != Identifiability::kRankDeficient)
      ++k_static;
  const double th = fit.model.qd_threshold;
  FrictionModelSelection sel;
  std::vector<double> pred(n);
  for (std::size_t i = 0; i < n; ++i) pred[i] = control::friction_torque(fit.model, d.q[i], d.qd[i]);
  sel.models.push_back(score_friction_prediction("static_b4", k_static, pred, d, th));
  for (std::size_t i = 0; i < n; ++i) pred[i] = control::friction_torque_simplified(fit.simple, d.qd[i]);
  sel.models.push_back(score_friction_prediction("simplified_613", 4, pred, d, th));
  // The dynamic models run over history + d (when history is given) and are scored on d's samples.
  FrictionData joined;
  std::size_t skip = 0;
  if (dyn.history && dyn.history->size() > 0) {
    const FrictionData& h = *dyn.history;
    auto cat = [&](const std::vector<double>& a, const std::vector<double>& b, std::size_t na, std::size_t nb) {
      if (a.size() != na || b.size() != nb) return std::vector<double>{};  // a column one of them lacks
      std::vector<double> c(a);
      c.insert(c.end(), b.begin(), b.end());
      return c;
    };
    joined.q = cat(h.q, d.q, h.size(), n), joined.qd = cat(h.qd, d.qd, h.size(), n);
    joined.tau_f = cat(h.tau_f, d.tau_f, h.size(), n), joined.qdd = cat(h.qdd, d.qdd, h.size(), n);
    joined.t = cat(h.t, d.t, h.size(), n);
    if (joined.q.size() != h.size() + n || joined.qd.size() != joined.q.size())
      throw std::invalid_argument("select_friction_model: history without q and qd");
    skip = h.size();
  }
  const FrictionData& run = skip ? joined : d;
  auto scored = [&](std::vector<double> p) {
    p.erase(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(skip));
    return p;
  };
  if (dyn.lugre)
    sel.models.push_back(score_friction_prediction(
        "lugre", k_static + 2, scored(lugre_friction_position(fit.model, *dyn.lugre, run, dyn.dt)), d, th));
  if (dyn.maxwell_slip)
    sel.models.push_back(score_friction_prediction("maxwell_slip", k_static + dyn.maxwell_slip->delta.size() + 1,
                                                   scored(maxwell_slip_friction(fit.model, *dyn.maxwell_slip, run)),
                                                   d, th));
  if (dyn.lugre_joint)
    sel.models.push_back(score_friction_prediction(
        "lugre_joint", static_cast<std::size_t>(dyn.lugre_joint->parameters),
        scored(lugre_friction_position(dyn.lugre_joint->model, dyn.lugre_joint->lugre, run, dyn.dt)), d, th));
  if (dyn.maxwell_slip_joint)
    sel.models.push_back(score_friction_prediction(
        "maxwell_slip_joint", static_cast<std::size_t>(dyn.maxwell_slip_joint->parameters),
        scored(maxwell_slip_friction(dyn.maxwell_slip_joint->model, dyn.maxwell_slip_joint->maxwell_slip, run)), d,
        th));
  if (dyn.memory_joint)
    sel.models.push_back(score_friction_prediction(
        "frictional_memory", static_cast<std::size_t>(dyn.memory_joint->parameters),
        scored(memory_friction(dyn.memory_joint->model, dyn.memory_joint->memory_time, run, dyn.dt)), d, th));
  std::stable_sort(sel.models.begin(), sel.models.end(),
                   [](const FrictionModelScore& a, const FrictionModelScore& b) { return a.rms < b.rms; });
  sel.best = sel.models.front().name;
  auto by = [&](auto key) {
    return std::min_element(sel.models.begin(), sel.models.end(), [&](const auto& a, const auto& b) { return key(a) < key(b); })->name;
  };
  sel.best_aic = by([](const FrictionModelScore& s) { return s.aic; });
  sel.best_bic = by([](const FrictionModelScore& s) { return s.bic; });
  return sel;
}

FrictionConsistency friction_consistency(const FrictionFitResult& a, const FrictionFitResult& b, double z_flag) {
  FrictionConsistency c;
  for (int k = 0; k < kKappaNeg + 5; ++k) {
    const auto& pa = a.params[static_cast<std::size_t>(k)];
    const auto& pb = b.params[static_cast<std::size_t>(k)];
    ParameterSpread s;
    s.name = param_name(k);
    s.a = pa.value, s.b = pb.value, s.difference = pb.value - pa.value;
    const double sd = std::sqrt(pa.std * pa.std + pb.std * pb.std);
    s.z = std::isfinite(sd) && sd > 0 ? std::abs(s.difference) / sd : std::numeric_limits<double>::quiet_NaN();
    c.params.push_back(s);
  }
  std::vector<std::string> why;
  for (int side : {kEtaPos, kEtaNeg}) {
    const auto& s = c.params[static_cast<std::size_t>(side)];
    if (std::isfinite(s.a) && std::isfinite(s.b) && s.a * s.b < 0)
      why.push_back(fmt::format("{} changes sign between the logs ({:.4g}, {:.4g})", s.name, s.a, s.b));
    else if (std::isfinite(s.z) && s.z > z_flag)
      why.push_back(fmt::format("{} differs by {:.1f} std between the logs ({:.4g}, {:.4g})", s.name, s.z, s.a, s.b));
  }
  for (const FrictionFitResult* f : {&a, &b}) {
    const double ep = f->params[kEtaPos].value, en = f->params[kEtaNeg].value;
    if (std::isfinite(ep) && std::isfinite(en) && ep * en < 0) {
      why.push_back(fmt::format("eta+ = {:.4g} and eta- = {:.4g} have opposite signs in one fit", ep, en));
      break;
    }
  }
  c.position_term_suspect = !why.empty();
  for (const auto& w : why) c.reason += (c.reason.empty() ? "" : "; ") + w;
  if (c.position_term_suspect)
    c.reason += ": a spring of the joint would be the same in both directions and on every log; the position "
                "term more likely absorbs a rigid-body-model error (gravity, inertia or payload in tau - J qdd - g)";
  return c;
}

}  // namespace teletune::ident
