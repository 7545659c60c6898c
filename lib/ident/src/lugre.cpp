#include "teletune/ident/lugre.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <ceres/ceres.h>
#include <fmt/format.h>

#include "bounded_solve.hpp"
#include "presliding_internal.hpp"
#include "teletune/ident/presliding.hpp"

namespace teletune::ident {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// g(qd) > 0 of (B.3): the Stribeck curve magnitude on the side of qd's sign.
inline double g_of(const control::FrictionModel& m, double qd) noexcept {
  const control::FrictionSide& s = qd >= 0 ? m.positive : m.negative;
  const double sg = qd >= 0 ? 1.0 : -1.0;
  const double g = sg * (s.tau_c + (s.tau_s - s.tau_c) * std::exp(-s.alpha * std::abs(qd)));
  return std::max(g, 1e-12);
}
inline const control::FrictionSide& side_of(const control::FrictionModel& m, double qd) noexcept {
  return qd >= 0 ? m.positive : m.negative;
}
// z' of (B.3).
inline double zdot(const control::FrictionModel& m, const LugreParams& p, double z, double qd) noexcept {
  return qd - p.sigma0 * std::abs(qd) * z / g_of(m, qd);
}
inline double tau_lugre(const control::FrictionModel& m, const LugreParams& p, double z, double q,
                        double qd) noexcept {
  const control::FrictionSide& s = side_of(m, qd);
  return p.sigma1 * zdot(m, p, z, qd) + p.sigma0 * z + s.kappa * qd + s.eta * (q + m.q_o);
}
// Exact update of z over h with qd held: z -> z_ss + (z - z_ss) exp(-lambda h).
inline double z_step(const control::FrictionModel& m, const LugreParams& p, double z, double qd,
                     double h) noexcept {
  if (qd == 0) return z;
  const double g = g_of(m, qd);
  const double lambda = p.sigma0 * std::abs(qd) / g;
  const double zss = (qd > 0 ? g : -g) / p.sigma0;
  return zss + (z - zss) * std::exp(-lambda * h);
}

}  // namespace

LugreStability lugre_stability(const control::FrictionModel& stat, const LugreParams& p,
                               const std::vector<double>& qd, double dt) {
  LugreStability s;
  for (double v : qd) s.lambda_max = std::max(s.lambda_max, p.sigma0 * std::abs(v) / g_of(stat, v));
  s.dt_max_euler = s.lambda_max > 0 ? 2.0 / s.lambda_max : std::numeric_limits<double>::infinity();
  s.euler_stable = dt < s.dt_max_euler;
  return s;
}

std::vector<double> lugre_friction(const control::FrictionModel& m, const LugreParams& p,
                                   const std::vector<double>& q, const std::vector<double>& qd,
                                   double dt, int substeps, double tau_f0) {
  if (!(dt > 0)) throw std::invalid_argument("lugre_friction: dt must be > 0");
  if (q.size() != qd.size()) throw std::invalid_argument("lugre_friction: q and qd sizes differ");
  if (!(p.sigma0 > 0) || !(p.sigma1 >= 0)) throw std::invalid_argument("lugre_friction: sigma0 > 0, sigma1 >= 0 needed");
  substeps = std::max(1, substeps);
  std::vector<double> out(q.size());
  if (q.empty()) return out;
  const double band_p = std::abs(m.positive.tau_s), band_n = std::abs(m.negative.tau_s);
  double z = std::clamp(tau_f0, -band_n, band_p) / p.sigma0;
  const double h = dt / substeps;
  for (std::size_t k = 0; k < q.size(); ++k) {
    out[k] = tau_lugre(m, p, z, q[k], qd[k]);
    if (k + 1 == q.size()) break;
    for (int j = 0; j < substeps; ++j) {
      const double a = (j + 0.5) / substeps;
      z = z_step(m, p, z, qd[k] + a * (qd[k + 1] - qd[k]), h);
    }
  }
  return out;
}

SynthFrictionLog synth_lugre_log(const SynthJoint& joint, const LugreParams& p,
                                 const SynthFrictionOptions& o, int joint_index) {
  if (const std::string why = o.validate(); !why.empty())
    throw std::invalid_argument("SynthFrictionOptions: " + why);
  if (o.experiment != SynthExperiment::kTorque)
    throw std::invalid_argument("synth_lugre_log: only the torque experiment is a forward simulation");
  if (!(p.sigma0 > 0) || !(p.sigma1 >= 0)) throw std::invalid_argument("LugreParams: sigma0 > 0, sigma1 >= 0 needed");
  const control::FrictionModel& m = joint.model;
  const double J = joint.inertia;
  const double T = o.duration > 0 ? o.duration : 10.0 / o.frequency;
  const auto n = static_cast<std::size_t>(std::llround(T / o.dt)) + 1;
  const double w1 = 2 * M_PI * o.frequency, w2 = 2 * M_PI * o.frequency2;
  auto torque = [&](double t) { return joint.amplitude * std::sin(w1 * t) + joint.amplitude2 * std::sin(w2 * t); };
  // Substeps: RK4 needs h lambda < 2.78 for the z equation and h omega < 2.8 for the bristle
  // oscillation omega = sqrt(sigma0 / J); speeds bounded by the viscous limit.
  const double kmin = std::max(1e-6, std::min(m.positive.kappa, m.negative.kappa));
  const double vmax = (std::abs(joint.amplitude) + std::abs(joint.amplitude2)) / kmin;
  const double gmin = std::min(g_of(m, vmax), g_of(m, -vmax));
  const double rate = std::max(p.sigma0 * vmax / gmin, std::sqrt(p.sigma0 / J)) + p.sigma1 / J;
  const int sub = std::max(o.substeps, static_cast<int>(std::ceil(o.dt * rate / 1.0)));
  const double h = o.dt / sub;
  auto deriv = [&](double t, double q, double v, double z, double& dq, double& dv, double& dz) {
    dz = zdot(m, p, z, v);
    const control::FrictionSide& s = side_of(m, v);
    const double f = p.sigma1 * dz + p.sigma0 * z + s.kappa * v + s.eta * (q + m.q_o);
    dq = v;
    dv = (torque(t) - f) / J;
  };
  SynthFrictionLog L;
  double q = 0, v = 0, z = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * o.dt;
    const double f = tau_lugre(m, p, z, q, v);
    L.t.push_back(t);
    L.q.push_back(q);
    L.qd.push_back(v);
    L.qdd.push_back((torque(t) - f) / J);
    L.tau.push_back(torque(t));
    L.tau_f.push_back(f);
    for (int j = 0; j < sub; ++j) {
      const double ts = t + j * h;
      double a1, b1, c1, a2, b2, c2, a3, b3, c3, a4, b4, c4;
      deriv(ts, q, v, z, a1, b1, c1);
      deriv(ts + h / 2, q + h / 2 * a1, v + h / 2 * b1, z + h / 2 * c1, a2, b2, c2);
      deriv(ts + h / 2, q + h / 2 * a2, v + h / 2 * b2, z + h / 2 * c2, a3, b3, c3);
      deriv(ts + h, q + h * a3, v + h * b3, z + h * c3, a4, b4, c4);
      q += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
      v += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
      z += h / 6 * (c1 + 2 * c2 + 2 * c3 + c4);
    }
  }
  if (o.noise_tau > 0) {
    std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(joint_index) * 7919u + 17u);
    auto uni = [&] { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; };
    for (double& x : L.tau)
      x += o.noise_tau * std::sqrt(-2 * std::log(uni())) * std::cos(2 * M_PI * uni());
  }
  return L;
}

const char* to_string(BristleDrive d) { return d == BristleDrive::kPosition ? "position" : "velocity"; }

std::vector<double> lugre_friction_position(const control::FrictionModel& m, const LugreParams& p,
                                            const FrictionData& d, double dt) {
  const std::size_t n = d.q.size();
  if (d.qd.size() != n || (!d.tau_f.empty() && d.tau_f.size() != n) || (!d.t.empty() && d.t.size() != n))
    throw std::invalid_argument("lugre_friction_position: q, qd, tau_f and t sizes differ");
  if (!(dt > 0) && d.t.size() != n) throw std::invalid_argument("lugre_friction_position: dt must be > 0");
  if (!(p.sigma0 > 0) || !(p.sigma1 >= 0))
    throw std::invalid_argument("lugre_friction_position: sigma0 > 0, sigma1 >= 0 needed");
  std::vector<double> out(n);
  if (n == 0) return out;
  const auto h = detail::sample_steps(d, dt);
  // The runtime feed-forward itself (control::PositionLugre), stepped over the log from the bristle
  // state the first logged torque implies.
  control::PositionLugre lugre(m, p.sigma0, p.sigma1, dt > 0 ? dt : 0.0);
  double s0 = 0.0;
  if (!d.tau_f.empty()) {
    double M0 = 0, D0 = 0;
    detail::branch_mid_gap(m, d.q[0], d.qd[0], M0, D0);
    s0 = std::clamp((d.tau_f[0] - M0) / (D0 >= 0 ? 1.0 : -1.0) / detail::gap_floor(D0), -1.0, 1.0);
  }
  lugre.reset(s0);
  for (std::size_t k = 0; k < n; ++k) out[k] = lugre.step(d.q[k], d.qd[k], k == 0 ? 0.0 : h[k - 1]);
  return out;
}

namespace {
// x = {log sigma0, sigma1 / sigma1_ref}.
struct LugreResidual {
  const control::FrictionModel* m;
  const FrictionData* d;
  double dt;
  int substeps;
  BristleDrive drive;
  double sigma1_ref;
  std::vector<double> eval(const double* x) const {
    const LugreParams p{std::exp(x[0]), std::max(0.0, x[1]) * sigma1_ref};
    if (drive == BristleDrive::kPosition) return lugre_friction_position(*m, p, *d, dt);
    return lugre_friction(*m, p, d->q, d->qd, dt, substeps, d->tau_f.empty() ? 0.0 : d->tau_f.front());
  }
  bool operator()(double const* const* x, double* r) const {
    const auto f = eval(x[0]);
    for (std::size_t i = 0; i < f.size(); ++i) r[i] = f[i] - d->tau_f[i];
    return true;
  }
};
}  // namespace

LugreFitResult fit_lugre_sigmas(const control::FrictionModel& stat, const FrictionData& data, double dt,
                                const LugreFitOptions& o) {
  if (!(dt > 0)) throw std::invalid_argument("fit_lugre_sigmas: dt must be > 0");
  if (data.size() < 3) throw std::invalid_argument("fit_lugre_sigmas: at least 3 samples needed");
  if (data.qd.size() != data.size() || data.tau_f.size() != data.size())
    throw std::invalid_argument("fit_lugre_sigmas: q, qd and tau_f sizes differ");
  if (!(o.start.sigma0 > 0) || !(o.start.sigma1 > 0))
    throw std::invalid_argument("fit_lugre_sigmas: start sigma0 and sigma1 must be > 0");
  if (o.scan_points < 2) throw std::invalid_argument("fit_lugre_sigmas: scan_points must be >= 2");
  LugreFitResult res;
  res.drive = o.drive;
  const double N = static_cast<double>(data.size());
  // Scales from the data: break-away level g, presliding range, rms speed.
  const PreslidingEstimate pe = estimate_presliding(stat, data);
  const double g = pe.g > 0 ? pe.g : 1.0;
  double v2 = 0;
  for (double v : data.qd) v2 += v * v;
  const double vrms = std::max(std::sqrt(v2 / N), 1e-9);
  const double sigma1_ref = g / vrms;  // sigma1 of this size changes the torque by ~g at rms speed
  double s0lo = o.sigma0_min, s0hi = o.sigma0_max;
  const bool position = o.drive == BristleDrive::kPosition;
  if (!(s0lo > 0)) s0lo = position && pe.range > 0 ? g / (0.25 * pe.range) : 1e-6;
  if (!(s0hi > 0)) s0hi = position && pe.resolution > 0 ? g / (0.5 * pe.resolution) : 1e9;
  if (!(s0hi > s0lo)) s0hi = 10 * s0lo;
  res.sigma0_min = s0lo;
  res.sigma0_max = s0hi;
  res.sigma0_transitions = pe.sigma0;
  LugreResidual fun{&stat, &data, dt, o.substeps, o.drive, sigma1_ref};
  auto sse_of = [&](const double* x) {
    const auto f = fun.eval(x);
    double s = 0;
    for (std::size_t i = 0; i < f.size(); ++i) s += (f[i] - data.tau_f[i]) * (f[i] - data.tau_f[i]);
    return s;
  };
  double x[2] = {std::log(std::clamp(o.start.sigma0, s0lo, s0hi)), o.start.sigma1 / sigma1_ref};
  if (o.scan) {
    // Candidates: the start, the transition estimate, a log grid over the bounds (all with the
    // start's sigma1 and with sigma1 = 0); the best one starts the refinement.
    std::vector<double> cand = {o.start.sigma0};
    if (pe.sigma0 > 0) cand.push_back(pe.sigma0);
    for (int i = 0; i < o.scan_points; ++i)
      cand.push_back(s0lo * std::pow(s0hi / s0lo, static_cast<double>(i) / (o.scan_points - 1)));
    double best = std::numeric_limits<double>::infinity();
    for (double c : cand)
      for (double s1 : {0.0, o.start.sigma1 / sigma1_ref}) {
        const double xc[2] = {std::log(std::clamp(c, s0lo, s0hi)), s1};
        const double s = sse_of(xc);
        if (s < best) best = s, x[0] = xc[0], x[1] = xc[1];
      }
  }
  res.sigma0_initial = std::exp(x[0]);
  auto* cost = new ceres::DynamicNumericDiffCostFunction<LugreResidual, ceres::CENTRAL>(new LugreResidual(fun));
  cost->AddParameterBlock(2);
  cost->SetNumResiduals(static_cast<int>(data.size()));
  ceres::Problem prob;
  prob.AddResidualBlock(cost, nullptr, x);
  prob.SetParameterLowerBound(x, 0, std::log(s0lo));
  prob.SetParameterUpperBound(x, 0, std::log(s0hi));
  prob.SetParameterLowerBound(x, 1, 0.0);
  prob.SetParameterUpperBound(x, 1, 1e6);
  const ceres::Solver::Summary sum = detail::solve_dense(prob, o.max_iterations);  // prob: covariance below
  res.converged = sum.termination_type == ceres::CONVERGENCE;
  res.message = sum.BriefReport();
  res.params = {std::exp(x[0]), std::max(0.0, x[1]) * sigma1_ref};
  res.rms = std::sqrt(2.0 * sum.final_cost / N);
  res.at_bound = std::abs(x[0] - std::log(s0lo)) < 1e-9 || std::abs(x[0] - std::log(s0hi)) < 1e-9;
  double ss = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const double e = data.tau_f[i] - control::friction_torque(stat, data.q[i], data.qd[i]);
    ss += e * e;
  }
  res.rms_static = std::sqrt(ss / N);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x, x}};
  res.std_sigma0 = res.std_sigma1 = kNaN;
  if (!res.at_bound && cov.Compute(blocks, &prob)) {
    double c[4];
    cov.GetCovarianceBlock(x, x, c);
    const double s2 = 2.0 * sum.final_cost / std::max(1.0, N - 2);
    res.std_sigma0 = res.params.sigma0 * std::sqrt(std::max(0.0, c[0] * s2));
    res.std_sigma1 = sigma1_ref * std::sqrt(std::max(0.0, c[3] * s2));
  }
  if (res.at_bound)
    res.message += fmt::format("; sigma0 ended on its bound [{:.3g}, {:.3g}] N m/rad: not determined by this log",
                               s0lo, s0hi);
  res.stability = lugre_stability(stat, res.params, data.qd, dt);
  return res;
}

}  // namespace teletune::ident
