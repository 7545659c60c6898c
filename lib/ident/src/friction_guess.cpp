// Step 1 of fit_friction: the initial guess by the physical procedure of B.4 (lines on the
// high-speed data, per-cycle stiction peaks, inverse Stribeck velocity, eta from a sweep log or the
// position dependence of the residual), and the simplified model (6.13).
#include <algorithm>
#include <cmath>

#include "friction_internal.hpp"
#include "streaming_lsq.hpp"

namespace teletune::ident {
using namespace detail;
namespace {

// Step 1 for one side in mirrored coordinates v = sigma qd > 0, y' = sigma tau_f.
// Returns the side in signed (thesis) form.
control::FrictionSide guess_side(const SideSamples& S, const SideSamples* E, double sigma,
                                 double q_o, const FrictionFitOptions& opt) {
  control::FrictionSide out;
  const std::size_t n = S.qd.size();
  if (n < opt.min_samples) return out;
  // Mirrored coordinates v = sigma qd, y = sigma tau_f, Q = q + q_o, formed on the fly: the guess
  // reads the side's samples in three passes (max speed; the high-speed lines; the low-speed
  // stiction peaks and Stribeck bins) and allocates nothing of their size.
  const double* qd = S.qd.data();
  const double* qs = S.q.data();
  const double* ys = S.y.data();
  double vmax = 0;
  for (std::size_t i = 0; i < n; ++i) vmax = std::max(vmax, sigma * qd[i]);
  // (B.5)-(B.6): line on the high-speed data, where exp(-alpha |qd|) ~ 0. One streaming QR of
  // [1, v, Q | y] over those samples gives every line fit below exactly: for a fixed e, the line
  // of y - e Q on [1, v] is min |R [c; k; e] - z| over (c, k) (the QR's residual identity).
  StreamingLeastSquares ls(3);
  double qlo = kInf, qhi = -kInf;
  std::size_t nh = 0;
  const double vhi = opt.high_speed_fraction * vmax;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = sigma * qd[i];
    if (!(v >= vhi)) continue;
    const double Q = qs[i] + q_o;
    const double row[3] = {1.0, v, Q};
    ls.add(row, sigma * ys[i]);
    qlo = std::min(qlo, Q), qhi = std::max(qhi, Q);
    ++nh;
  }
  Eigen::MatrixXd R;
  Eigen::VectorXd z;
  ls.factor(R, z);
  // Line [1, v] for y - e Q: (c, k) from the first two columns of R against z - R_col3 e.
  auto line = [&](double e, double& c, double& k) {
    if (nh < 2) return false;
    const Eigen::VectorXd rhs = z - R.col(2) * e;
    const Eigen::MatrixXd A = R.leftCols(2);
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
    if (qr.rank() < 2) return false;
    const Eigen::VectorXd b = qr.solve(rhs);
    if (!b.allFinite()) return false;
    c = b(0), k = b(1);
    return true;
  };
  double c = 0, k = 0, e = 0;
  const bool have_elastic = E && E->qd.size() >= opt.min_samples;
  // Position spread of the high-speed data: eta is estimable from it if not negligible.
  const bool eta_from_residual = !have_elastic && (qhi - qlo) > 1e-6;
  for (int iter = 0; iter < (have_elastic ? 4 : 1); ++iter) {
    if (!line(e, c, k)) break;
    if (have_elastic) {
      // B.3: constant-speed sweep, tau_f - kappa qd is a straight line in q of slope eta.
      const auto ne = static_cast<Eigen::Index>(E->qd.size());
      Eigen::MatrixXd XE(ne, 2);
      Eigen::VectorXd YE(ne);
      for (Eigen::Index r = 0; r < ne; ++r) {
        const auto i = static_cast<std::size_t>(r);
        XE(r, 0) = 1.0;
        XE(r, 1) = E->q[i] + q_o;
        YE(r) = sigma * E->y[i] - k * sigma * E->qd[i];
      }
      Eigen::VectorXd be = lstsq(XE, YE);
      if (be.allFinite()) e = be(1);
    }
  }
  if (eta_from_residual && nh >= 3) {
    // Position dependence of the residual of the line: solved jointly with the line (the fixed
    // point of alternating the two least-squares fits).
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(R);
    if (qr.rank() == 3) {
      const Eigen::VectorXd b = qr.solve(z);
      if (b.allFinite()) c = b(0), k = b(1), e = b(2);
    }
  }
  // Stiction: per-cycle peaks of the excess over the line near zero speed (Fig. B.8), and the
  // excess binned by speed for alpha, in one pass over the samples.
  const double window = opt.stiction_window > 0 ? opt.stiction_window : 0.2 * vmax;
  constexpr int kBins = 40;
  std::vector<std::vector<double>> bins(kBins);
  std::vector<double> peaks;
  std::size_t next_run = 0;
  double peak = -kInf;
  for (std::size_t i = 0; i < n; ++i) {
    if (next_run < S.run_start.size() && S.run_start[next_run] == i) {
      if (std::isfinite(peak)) peaks.push_back(peak);
      peak = -kInf;
      ++next_run;
    }
    const double v = sigma * qd[i];
    if (!(v < window)) continue;
    const double excess = sigma * ys[i] - c - k * v - e * (qs[i] + q_o);
    peak = std::max(peak, excess);
    const int b = std::min(kBins - 1, static_cast<int>(v / window * kBins));
    bins[static_cast<std::size_t>(b)].push_back(excess);
  }
  if (std::isfinite(peak)) peaks.push_back(peak);
  double delta = 0;
  if (!peaks.empty()) delta = median_of(peaks);
  // alpha: inverse of the speed where the excess falls to delta/e (inverse Stribeck velocity),
  // from binned medians of the excess over the window.
  double alpha = 1.0 / std::max(window, 1e-12);
  if (delta > 0) {
    double prev_v = 0, prev_x = delta;
    for (int b = 0; b < kBins; ++b) {
      auto& bin = bins[static_cast<std::size_t>(b)];
      if (bin.empty()) continue;
      const double vb = (b + 0.5) * window / kBins;
      const double xb = median_of(std::move(bin));
      if (xb < delta / std::exp(1.0)) {
        const double target = delta / std::exp(1.0);
        const double t = prev_x > xb ? (prev_x - target) / (prev_x - xb) : 1.0;
        const double vs = prev_v + std::clamp(t, 0.0, 1.0) * (vb - prev_v);
        if (vs > 0) alpha = 1.0 / vs;
        break;
      }
      prev_v = vb;
      prev_x = xb;
    }
  }
  out.kappa = std::max(0.0, k);
  out.tau_c = sigma * std::max(0.0, c);
  out.tau_s = sigma * std::max(0.0, c + std::max(0.0, delta));
  out.alpha = alpha;
  out.eta = sigma * e;
  return out;
}

}  // namespace

namespace detail {
control::FrictionModel guess_from_sides(const SideSamples side[2], const SideSamples eside[2],
                                        bool elastic, const FrictionFitOptions& opt) {
  control::FrictionModel m;
  m.q_o = opt.q_o;
  m.qd_threshold = opt.qd_threshold;
  m.positive = guess_side(side[0], elastic ? &eside[0] : nullptr, 1.0, opt.q_o, opt);
  m.negative = guess_side(side[1], elastic ? &eside[1] : nullptr, -1.0, opt.q_o, opt);
  return m;
}
}  // namespace detail

control::FrictionModel initial_friction_guess(const FrictionData& data, const FrictionData* elastic,
                                              const FrictionFitOptions& opt) {
  SideSamples side[2], eside[2];
  std::size_t stuck = 0;
  split_sides(data, opt.min_speed, 0, side[0], side[1], stuck);
  if (elastic) split_sides(*elastic, opt.min_speed, 1u << 30, eside[0], eside[1], stuck);
  return guess_from_sides(side, eside, elastic != nullptr, opt);
}

namespace {
// Least-squares lines of (6.13) per side from the sums over samples (qd, tau_f) given by `each`.
template <class Each>
control::FrictionModel simple_lines(double th, Each&& each) {
  control::FrictionModel m;
  m.qd_threshold = th;
  for (double sigma : {1.0, -1.0}) {
    double n = 0, sv = 0, svv = 0, sy = 0, svy = 0;
    each([&](double qd, double tau_f) {
      const double v = sigma * qd;
      if (!(v > th) || v <= 0) return;
      const double y = sigma * tau_f;
      n += 1, sv += v, svv += v * v, sy += y, svy += v * y;
    });
    double c = 0, k = 0;
    const double det = n * svv - sv * sv;
    if (n >= 2 && det > 0) {
      k = (n * svy - sv * sy) / det;
      c = (sy - k * sv) / n;
    }
    control::FrictionSide& side = sigma > 0 ? m.positive : m.negative;
    side.kappa = k;
    side.tau_c = sigma * c;
    side.tau_s = side.tau_c;
  }
  return m;
}
}  // namespace

control::FrictionModel fit_simple_friction(const FrictionData& data, double th) {
  return simple_lines(th, [&](auto&& f) {
    for (std::size_t i = 0; i < data.size(); ++i) f(data.qd[i], data.tau_f[i]);
  });
}

namespace detail {
control::FrictionModel simple_from_sides(const SideSamples side[2], double th) {
  // The same sums in the same order as fit_simple_friction on the concatenated sides.
  return simple_lines(th, [&](auto&& f) {
    for (int s = 0; s < 2; ++s)
      for (std::size_t i = 0; i < side[s].qd.size(); ++i) f(side[s].qd[i], side[s].y[i]);
  });
}
}  // namespace detail

}  // namespace teletune::ident
