#include "teletune/ident/presliding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "presliding_internal.hpp"

namespace teletune::ident {
namespace detail {

double median_or_zero(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double position_quantum(const std::vector<double>& q) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < q.size(); ++k) {
    const double a = std::abs(q[k] - q[k - 1]);
    if (a > 0) m = std::min(m, a);
  }
  return std::isfinite(m) ? m : 0.0;
}

std::vector<signed char> motion_direction(const std::vector<double>& q, const std::vector<double>& qd,
                                          double eps) {
  std::vector<signed char> dir(q.size(), 1);
  if (q.empty()) return dir;
  signed char d = !qd.empty() && qd[0] < 0 ? -1 : 1;
  double p = q[0];
  for (std::size_t k = 0; k < q.size(); ++k) {
    const double pn = std::clamp(p, q[k] - eps, q[k] + eps);
    if (pn > p) d = 1;  // q pulled the play up: moving up
    if (pn < p) d = -1;
    p = pn;
    dir[k] = d;
  }
  return dir;
}

std::vector<double> sample_steps(const FrictionData& d, double dt) {
  const std::size_t n = d.q.size();
  std::vector<double> h(n > 0 ? n - 1 : 0, dt);
  if (d.t.size() == n)
    for (std::size_t k = 0; k + 1 < n; ++k) h[k] = d.t[k + 1] - d.t[k];
  return h;
}

}  // namespace detail

using namespace detail;

PreslidingEstimate estimate_presliding(const control::FrictionModel& m, const FrictionData& d,
                                       double min_speed) {
  PreslidingEstimate e;
  const std::size_t n = d.q.size();
  if (n < 3 || d.qd.size() != n || d.tau_f.size() != n) return e;
  e.resolution = position_quantum(d.q);
  const auto [lo, hi] = std::minmax_element(d.q.begin(), d.q.end());
  e.range = *hi - *lo;
  if (!(e.range > 0)) return e;
  // Reversals at a coarse scale (1 % of the range): the velocity sign is noise near zero speed.
  const std::vector<signed char> dir = motion_direction(d.q, d.qd, 0.01 * e.range);
  std::vector<double> x0, sig, gap;
  std::size_t r = 0;  // index of the extreme q of the current direction
  for (std::size_t k = 1; k < n; ++k) {
    if (dir[k] == dir[k - 1]) {
      if ((dir[k] > 0 && d.q[k] > d.q[r]) || (dir[k] < 0 && d.q[k] < d.q[r])) r = k;
      continue;
    }
    // Reversal at r (into direction s); the previous motion must have been sliding.
    const int s = dir[k];
    bool slid = false;
    for (std::size_t i = r; i-- > 0 && i + 50 > r;)
      if (-s * d.qd[i] >= min_speed) {
        slid = true;
        break;
      }
    std::size_t rr = r;
    r = k;
    if (!slid) continue;
    int run = 0;
    for (std::size_t i = rr; i < n && i < rr + 100000; ++i) {
      if (i > rr && dir[i] != s && dir[i - 1] == s) break;  // the next reversal: not found
      double Mi = 0, Di = 0;
      branch_mid_gap(m, d.q[i], d.qd[i], Mi, Di);
      run = s * (d.tau_f[i] - Mi) * (Di >= 0 ? 1 : -1) > 0 ? run + 1 : 0;
      if (run == 3) {
        const std::size_t i0 = i - 2;
        double M0 = 0, D0 = 0;
        branch_mid_gap(m, d.q[i0], d.qd[i0], M0, D0);
        x0.push_back(std::max(std::abs(d.q[i0] - d.q[rr]), 0.5 * e.resolution));
        gap.push_back(std::abs(D0));
        sig.push_back(std::log(2.0) * gap.back() / x0.back());
        break;
      }
    }
  }
  e.transitions = x0.size();
  if (x0.empty()) {  // no transition: the typical gap only
    std::vector<double> all(n);
    for (std::size_t k = 0; k < n; ++k) {
      double Mk = 0, Dk = 0;
      branch_mid_gap(m, d.q[k], d.qd[k], Mk, Dk);
      all[k] = std::abs(Dk);
    }
    e.g = median_or_zero(std::move(all));
    return e;
  }
  e.displacement = median_or_zero(x0);
  e.g = median_or_zero(gap);
  e.sigma0 = median_or_zero(sig);  // per transition, with the gap |D| at its crossing
  return e;
}

double MaxwellSlipModel::stiffness(double g) const {
  double k = 0;
  for (std::size_t i = 0; i < delta.size() && i < weight.size(); ++i) k += weight[i] * g / delta[i];
  return k;
}

namespace {

// Columns phi_i(k) = D_k u_i(k) of the Maxwell-slip elements and the reduced target
// y'(k) = tau_f - M_k; calls f(k, y', phi) for every sample.
template <class F>
void maxwell_slip_columns(const control::FrictionModel& m, const std::vector<double>& delta,
                          const FrictionData& d, F&& f) {
  const std::size_t n = d.q.size(), M = delta.size();
  std::vector<double> u(M, 0.0), phi(M);
  if (n == 0) return;
  const bool have_tau = d.tau_f.size() == n;
  if (have_tau) {
    double M0 = 0, D0 = 0;
    branch_mid_gap(m, d.q[0], d.qd[0], M0, D0);
    const double u0 = std::clamp((d.tau_f[0] - M0) / (D0 >= 0 ? gap_floor(D0) : -gap_floor(D0)), -1.0, 1.0);
    std::fill(u.begin(), u.end(), u0);
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      const double dq = d.q[k] - d.q[k - 1];
      for (std::size_t i = 0; i < M; ++i) u[i] = std::clamp(u[i] + dq / delta[i], -1.0, 1.0);
    }
    double Mk = 0, Dk = 0;
    branch_mid_gap(m, d.q[k], d.qd[k], Mk, Dk);
    for (std::size_t i = 0; i < M; ++i) phi[i] = Dk * u[i];
    f(k, have_tau ? d.tau_f[k] - Mk : -Mk, phi);
  }
}

std::vector<double> geometric(double d1, double ratio, int M) {
  std::vector<double> v(static_cast<std::size_t>(M));
  for (int i = 0; i < M; ++i) v[static_cast<std::size_t>(i)] = d1 * std::pow(ratio, i);
  return v;
}

void check_data(const FrictionData& d, const char* who) {
  const std::size_t n = d.q.size();
  if (n < 3) throw std::invalid_argument(fmt::format("{}: at least 3 samples needed", who));
  if (d.qd.size() != n || (!d.tau_f.empty() && d.tau_f.size() != n) || (!d.t.empty() && d.t.size() != n))
    throw std::invalid_argument(fmt::format("{}: q, qd, tau_f and t sizes differ", who));
}

}  // namespace

std::vector<double> maxwell_slip_friction(const control::FrictionModel& m, const MaxwellSlipModel& g,
                                          const FrictionData& d) {
  check_data(d, "maxwell_slip_friction");
  if (g.delta.empty() || g.delta.size() != g.weight.size())
    throw std::invalid_argument("maxwell_slip_friction: delta and weight need the same, non-zero size");
  for (std::size_t i = 0; i < g.delta.size(); ++i)
    if (!(g.delta[i] > 0) || !(g.weight[i] >= 0))
      throw std::invalid_argument("maxwell_slip_friction: delta > 0 and weight >= 0 needed");
  std::vector<double> out(d.q.size());
  maxwell_slip_columns(m, g.delta, d, [&](std::size_t k, double, const std::vector<double>& phi) {
    double Mk = 0, Dk = 0;
    branch_mid_gap(m, d.q[k], d.qd[k], Mk, Dk);
    double f = Mk;
    for (std::size_t i = 0; i < phi.size(); ++i) f += g.weight[i] * phi[i];
    out[k] = f;
  });
  return out;
}

std::vector<double> nnls_normal(const std::vector<double>& AtA, const std::vector<double>& Atb, int n) {
  using Eigen::Index;
  const Eigen::Map<const Eigen::MatrixXd> A(AtA.data(), n, n);
  const Eigen::Map<const Eigen::VectorXd> b(Atb.data(), n);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(static_cast<std::size_t>(n), false);
  const double tol = 1e-12 * std::max(1.0, A.diagonal().cwiseAbs().maxCoeff());
  auto solve_passive = [&](Eigen::VectorXd& s) {
    std::vector<Index> P;
    for (Index j = 0; j < n; ++j)
      if (passive[static_cast<std::size_t>(j)]) P.push_back(j);
    s = Eigen::VectorXd::Zero(n);
    if (P.empty()) return;
    Eigen::MatrixXd App(static_cast<Index>(P.size()), static_cast<Index>(P.size()));
    Eigen::VectorXd bp(static_cast<Index>(P.size()));
    for (std::size_t a = 0; a < P.size(); ++a) {
      bp(static_cast<Index>(a)) = b(P[a]);
      for (std::size_t c = 0; c < P.size(); ++c) App(static_cast<Index>(a), static_cast<Index>(c)) = A(P[a], P[c]);
    }
    const Eigen::VectorXd sp = App.ldlt().solve(bp);
    for (std::size_t a = 0; a < P.size(); ++a) s(P[a]) = sp(static_cast<Index>(a));
  };
  for (int outer = 0; outer < 3 * n + 10; ++outer) {
    const Eigen::VectorXd w = b - A * x;
    Index jmax = -1;
    double wmax = tol;
    for (Index j = 0; j < n; ++j)
      if (!passive[static_cast<std::size_t>(j)] && w(j) > wmax) wmax = w(j), jmax = j;
    if (jmax < 0) break;
    passive[static_cast<std::size_t>(jmax)] = true;
    Eigen::VectorXd s;
    for (int inner = 0; inner < 3 * n + 10; ++inner) {
      solve_passive(s);
      double alpha = 1.0;
      bool feasible = true;
      for (Index j = 0; j < n; ++j)
        if (passive[static_cast<std::size_t>(j)] && s(j) <= 0) {
          feasible = false;
          const double den = x(j) - s(j);
          if (den > 0) alpha = std::min(alpha, x(j) / den);
        }
      if (feasible) break;
      x += alpha * (s - x);
      for (Index j = 0; j < n; ++j)
        if (passive[static_cast<std::size_t>(j)] && x(j) <= tol) passive[static_cast<std::size_t>(j)] = false, x(j) = 0;
    }
    x = s;
  }
  return {x.data(), x.data() + n};
}

std::string MaxwellSlipFitOptions::validate() const {
  if (elements < 1 || elements > 16) return fmt::format("elements must be in 1..16, got {}", elements);
  if (!(ratio > 1) || !std::isfinite(ratio)) return fmt::format("ratio must be > 1, got {}", ratio);
  if (grid < 3) return fmt::format("grid must be >= 3, got {}", grid);
  if (!(delta_min >= 0) || !(delta_max >= 0) || !std::isfinite(delta_min) || !std::isfinite(delta_max))
    return "delta_min and delta_max must be >= 0 [rad] (0 = from the data)";
  if (!(min_speed > 0)) return "min_speed must be > 0 [rad/s]";
  return {};
}

MaxwellSlipFitResult fit_maxwell_slip(const control::FrictionModel& m, const FrictionData& d,
                                      const MaxwellSlipFitOptions& o) {
  if (const std::string why = o.validate(); !why.empty())
    throw std::invalid_argument("MaxwellSlipFitOptions: " + why);
  check_data(d, "fit_maxwell_slip");
  if (d.tau_f.size() != d.q.size()) throw std::invalid_argument("fit_maxwell_slip: tau_f needed");
  const int M = o.elements;
  const std::size_t n = d.q.size();
  const double quantum = position_quantum(d.q);
  const auto [qlo, qhi] = std::minmax_element(d.q.begin(), d.q.end());
  const double range = *qhi - *qlo;
  if (!(range > 0)) throw std::invalid_argument("fit_maxwell_slip: the position does not move");
  const double dmin = o.delta_min > 0 ? o.delta_min : std::max(0.5 * quantum, 1e-9 * range);
  const double dmax = o.delta_max > 0 ? o.delta_max : 0.25 * range;
  const double span = std::pow(o.ratio, M - 1);
  double lmin = std::log(dmin), lmax = std::log(dmax / span);
  if (!(lmax > lmin)) lmax = lmin + std::log(o.ratio);

  MaxwellSlipFitResult res;
  double yy = 0;
  maxwell_slip_columns(m, std::vector<double>{1.0}, d, [&](std::size_t, double y, const std::vector<double>&) { yy += y * y; });
  // SSE of the NNLS weights for delta_1 = exp(l).
  auto sse = [&](double l, std::vector<double>* w_out) {
    const std::vector<double> delta = geometric(std::exp(l), o.ratio, M);
    std::vector<double> AtA(static_cast<std::size_t>(M * M), 0.0), Atb(static_cast<std::size_t>(M), 0.0);
    maxwell_slip_columns(m, delta, d, [&](std::size_t, double y, const std::vector<double>& phi) {
      for (int a = 0; a < M; ++a) {
        Atb[static_cast<std::size_t>(a)] += phi[static_cast<std::size_t>(a)] * y;
        for (int b = 0; b <= a; ++b) AtA[static_cast<std::size_t>(a * M + b)] += phi[static_cast<std::size_t>(a)] * phi[static_cast<std::size_t>(b)];
      }
    });
    for (int a = 0; a < M; ++a)
      for (int b = a + 1; b < M; ++b) AtA[static_cast<std::size_t>(a * M + b)] = AtA[static_cast<std::size_t>(b * M + a)];
    const std::vector<double> w = nnls_normal(AtA, Atb, M);
    double s = yy;
    for (int a = 0; a < M; ++a) {
      s -= 2 * w[static_cast<std::size_t>(a)] * Atb[static_cast<std::size_t>(a)];
      for (int b = 0; b < M; ++b)
        s += w[static_cast<std::size_t>(a)] * AtA[static_cast<std::size_t>(a * M + b)] * w[static_cast<std::size_t>(b)];
    }
    ++res.evaluations;
    if (w_out) *w_out = w;
    return std::max(s, 0.0);
  };
  // Grid on log delta_1, then golden section between the neighbours of the best point.
  std::vector<double> ls(static_cast<std::size_t>(o.grid)), f(ls.size());
  std::size_t best = 0;
  for (std::size_t i = 0; i < ls.size(); ++i) {
    ls[i] = lmin + (lmax - lmin) * static_cast<double>(i) / static_cast<double>(ls.size() - 1);
    f[i] = sse(ls[i], nullptr);
    if (f[i] < f[best]) best = i;
  }
  res.at_bound = best == 0 || best + 1 == ls.size();
  double a = ls[best == 0 ? 0 : best - 1], b = ls[std::min(best + 1, ls.size() - 1)];
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - gr * (b - a), e = a + gr * (b - a);
  double fc = sse(c, nullptr), fe = sse(e, nullptr);
  for (int it = 0; it < 40 && b - a > 1e-6; ++it) {
    if (fc < fe) {
      b = e, e = c, fe = fc;
      c = b - gr * (b - a);
      fc = sse(c, nullptr);
    } else {
      a = c, c = e, fc = fe;
      e = a + gr * (b - a);
      fe = sse(e, nullptr);
    }
  }
  double lbest = fc < fe ? c : e;
  if (f[best] < std::min(fc, fe)) lbest = ls[best];
  const double s = sse(lbest, &res.model.weight);
  res.model.delta = geometric(std::exp(lbest), o.ratio, M);
  res.rms = std::sqrt(s / static_cast<double>(n));
  double ss = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = d.tau_f[k] - control::friction_torque(m, d.q[k], d.qd[k]);
    ss += r * r;
  }
  res.rms_static = std::sqrt(ss / static_cast<double>(n));
  for (double w : res.model.weight) res.weight_sum += w;
  res.stiffness = res.model.stiffness(estimate_presliding(m, d, o.min_speed).g);
  res.message = fmt::format("{} elements, delta_1 = {:.4g} rad (ratio {:g}), search [{:.3g}, {:.3g}] rad{}", M,
                            res.model.delta.front(), o.ratio, dmin, dmax,
                            res.at_bound ? "; delta_1 ended at the end of its search range" : "");
  return res;
}

}  // namespace teletune::ident
