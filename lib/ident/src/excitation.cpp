#include "teletune/ident/excitation.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::ident {

void ExcitationOptions::validate() const {
  if (order < 1 || order > 2000) throw UsageError(fmt::format("excitation order {} must be in 1..2000", order));
  if (!(rank_tolerance > 0 && rank_tolerance < 1))
    throw UsageError(fmt::format("excitation rank tolerance {} must be in (0, 1)", rank_tolerance));
}

Excitation persistence_of_excitation(const std::vector<double>& u, const ExcitationOptions& opt) {
  opt.validate();
  const long n = opt.order, N = static_cast<long>(u.size());
  if (N < 2 * n)
    throw InputError({}, fmt::format("excitation check: {} samples are too few for order {}", N, n));
  auto at = [&](long k) { return u[static_cast<std::size_t>(k)]; };
  // First row in O(N n); then G_{i+1,j+1} = G_ij + u[n-2-i] u[n-2-j] - u[N-1-i] u[N-1-j]
  // (the sum over k shifted by one sample), so the whole matrix costs O(N n + n^2).
  Eigen::MatrixXd G(n, n);
  for (long j = 0; j < n; ++j) {
    double s = 0;
    for (long k = n - 1; k < N; ++k) s += at(k) * at(k - j);
    G(0, j) = s;
  }
  for (long i = 0; i + 1 < n; ++i)
    for (long j = i; j + 1 < n; ++j)
      G(i + 1, j + 1) = G(i, j) + at(n - 2 - i) * at(n - 2 - j) - at(N - 1 - i) * at(N - 1 - j);
  for (long i = 0; i < n; ++i)
    for (long j = 0; j < i; ++j) G(i, j) = G(j, i);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(G, Eigen::EigenvaluesOnly);
  Excitation e;
  e.tested = static_cast<int>(n);
  const Eigen::VectorXd ev = es.eigenvalues();  // ascending
  const double top = ev(n - 1);
  for (long i = n - 1; i >= 0; --i) {
    const double ratio = top > 0 ? std::max(0.0, ev(i)) / top : 0.0;
    e.eigenvalue_ratios.push_back(ratio);
    if (top > 0 && ratio > opt.rank_tolerance) ++e.pe_order;
  }
  return e;
}

}  // namespace teletune::ident
