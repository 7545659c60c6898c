#include "teletune/ident/fir.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "teletune/core/error.hpp"
#include "streaming_lsq.hpp"

namespace teletune::ident {

double FirModel::dc_gain() const {
  double s = 0;
  for (double h : taps) s += h;
  return s;
}

std::vector<double> FirModel::simulate(const std::vector<double>& u) const {
  const long n = static_cast<long>(u.size());
  std::vector<double> y(u.size(), 0.0);
  for (long k = 0; k < n; ++k) {
    double acc = 0;
    for (long i = 0; i < static_cast<long>(taps.size()); ++i) {
      const long j = k - delay - i;
      if (j >= 0) acc += taps[static_cast<std::size_t>(i)] * u[static_cast<std::size_t>(j)];
    }
    y[static_cast<std::size_t>(k)] = acc;
  }
  return y;
}

std::vector<std::complex<double>> FirModel::response(const std::vector<double>& omega,
                                                     double sample_time) const {
  std::vector<std::complex<double>> out;
  out.reserve(omega.size());
  for (double w : omega) {
    std::complex<double> acc = 0;
    for (std::size_t i = 0; i < taps.size(); ++i)
      acc += taps[i] * std::polar(1.0, -w * sample_time * static_cast<double>(delay + static_cast<int>(i)));
    out.push_back(acc);
  }
  return out;
}

FirModel fit_fir(const std::vector<double>& u, const std::vector<double>& y, int delay, int taps) {
  if (taps < 1) throw UsageError(fmt::format("FIR taps {} must be at least 1", taps));
  if (delay < 0) throw UsageError(fmt::format("delay {} must be non-negative", delay));
  if (u.size() != y.size())
    throw InputError({}, fmt::format("input and output lengths differ ({} and {})", u.size(), y.size()));
  const long first = delay + taps - 1;
  const long n = static_cast<long>(u.size());
  const long rows = n - first;
  if (rows < 2L * taps)
    throw InputError({}, fmt::format("{} samples are too few for a {}-tap FIR with delay {}", n,
                                     taps, delay));
  // Streamed: memory of a taps x taps factor, not of the rows x taps regressor matrix.
  detail::StreamingLeastSquares lsq(taps);
  std::vector<double> a(static_cast<std::size_t>(taps));
  for (long r = 0; r < rows; ++r) {
    const long k = first + r;
    for (long i = 0; i < taps; ++i) a[static_cast<std::size_t>(i)] = u[static_cast<std::size_t>(k - delay - i)];
    lsq.add(a.data(), y[static_cast<std::size_t>(k)]);
  }
  Eigen::Index rank = 0;
  const Eigen::VectorXd h = lsq.solve(rank);
  if (rank < taps)
    throw ComputationError(fmt::format(
        "FIR regressors are rank deficient (rank {} < {} taps): the input is not exciting enough",
        rank, taps));
  FirModel m;
  m.delay = delay;
  m.taps.assign(h.data(), h.data() + h.size());
  double sse = 0;
  const std::vector<double> yhat = m.simulate(u);
  for (long k = first; k < n; ++k) {
    const double e = y[static_cast<std::size_t>(k)] - yhat[static_cast<std::size_t>(k)];
    sse += e * e;
  }
  const double s2 = sse / static_cast<double>(rows - taps);
  const Eigen::MatrixXd C = lsq.inverse_normal_matrix();
  for (long i = 0; i < taps; ++i) m.tap_std.push_back(std::sqrt(s2 * std::max(0.0, C(i, i))));
  return m;
}

int FirModel::first_significant_lag(double z) const {
  for (std::size_t i = 0; i < taps.size() && i < tap_std.size(); ++i)
    if (std::abs(taps[i]) > z * tap_std[i]) return delay + static_cast<int>(i);
  return -1;
}

FirGainCheck fir_gain_check(const FirModel& m, const std::vector<double>& omega,
                            const std::vector<double>& Sxx, double Ts, double power_fraction,
                            double mean_density) {
  if (omega.size() != Sxx.size() || omega.size() < 2)
    throw UsageError(fmt::format("FIR gain check: {} frequencies and {} densities (expected the same number, >= 2)",
                                 omega.size(), Sxx.size()));
  if (!(power_fraction > 0 && power_fraction <= 1))
    throw UsageError(fmt::format("FIR gain check: power fraction {} must be in (0, 1]", power_fraction));
  if (!(Ts > 0) || !std::isfinite(Ts)) throw UsageError(fmt::format("sample time {} s must be positive", Ts));
  if (!(mean_density >= 0) || !std::isfinite(mean_density))
    throw UsageError(fmt::format("FIR gain check: mean density {} is not a finite non-negative number", mean_density));
  for (double v : Sxx)
    if (!(v >= 0) || !std::isfinite(v))
      throw UsageError(fmt::format("FIR gain check: input density {} is not a finite non-negative number", v));
  const std::size_t bins = omega.size(), nb = bins - 1;
  // The excited band: the largest bins first (ties by frequency) until they hold the fraction.
  // The total is summed in the same order, so power_fraction = 1 reaches it exactly.
  std::vector<std::size_t> order(bins);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return Sxx[a] > Sxx[b]; });
  double total = 0;
  for (std::size_t k : order) total += Sxx[k];
  if (!(total > 0)) throw UsageError("FIR gain check: the input density has no power");
  FirGainCheck c;
  std::vector<char> in_band(bins, 0);
  double acc = 0, weakest = 0;
  for (std::size_t k : order) {
    in_band[k] = 1;
    acc += Sxx[k];
    weakest = Sxx[k];
    if (acc >= power_fraction * total) break;
  }
  c.power_fraction = acc / total;
  if (mean_density > 0 && mean_density >= weakest) in_band[0] = 1;  // the mean excites the DC gain
  const double dw = (omega.back() - omega.front()) / static_cast<double>(nb);
  for (std::size_t k = 0; k < bins; ++k) {
    if (!in_band[k]) continue;
    const double lo = std::max(omega.front(), omega[k] - dw / 2), hi = std::min(omega.back(), omega[k] + dw / 2);
    if (k > 0 && in_band[k - 1])
      c.excited_band.back().second = hi;
    else
      c.excited_band.emplace_back(lo, hi);
  }
  for (double h : m.taps) c.l1_norm += std::abs(h);
  // |H| on the grid: s points per bin interval, (n - 1) delta / 2 <= 0.02 with delta = dw T / s.
  const double n1 = m.taps.empty() ? 0.0 : static_cast<double>(m.taps.size() - 1);
  const auto s = static_cast<std::size_t>(std::max(16.0, std::ceil(n1 * dw * Ts / 0.04)));
  for (std::size_t j = 0; j <= nb * s; ++j) {
    const double w = omega.front() + dw * static_cast<double>(j) / static_cast<double>(s);
    const std::complex<double> z = std::polar(1.0, -w * Ts);
    std::complex<double> H = 0;  // Horner: sum_i h_i z^i
    for (std::size_t i = m.taps.size(); i-- > 0;) H = H * z + m.taps[i];
    const double g = std::abs(H);
    // The point lies in bin round(j / s)'s interval, on a boundary (j = (k + 1/2) s) in both.
    const std::size_t k = j / s, r = j % s;
    const bool band = (2 * r <= s && in_band[k]) || (2 * r >= s && k + 1 < bins && in_band[k + 1]);
    if (g > c.peak_gain) {
      c.peak_gain = g;
      c.peak_omega = w;
    }
    if (band && g > c.excited_gain) {
      c.excited_gain = g;
      c.excited_omega = w;
    }
  }
  c.ratio = c.excited_gain > 0 ? c.peak_gain / c.excited_gain
            : c.peak_gain > 0  ? std::numeric_limits<double>::infinity()
                               : 1.0;
  return c;
}

double fit_percent(const std::vector<double>& y, const std::vector<double>& yhat) {
  if (y.size() != yhat.size() || y.empty()) return std::numeric_limits<double>::quiet_NaN();
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(y.size());
  double e = 0, d = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    e += (y[k] - yhat[k]) * (y[k] - yhat[k]);
    d += (y[k] - mean) * (y[k] - mean);
  }
  if (d <= 0) return std::numeric_limits<double>::quiet_NaN();
  return 100.0 * (1.0 - std::sqrt(e) / std::sqrt(d));
}

}  // namespace teletune::ident
