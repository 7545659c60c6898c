#include "teletune/ident/fir.hpp"

#include <cmath>
#include <limits>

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
