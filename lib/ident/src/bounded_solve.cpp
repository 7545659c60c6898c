#include "bounded_solve.hpp"

#include <cmath>

namespace teletune::ident::detail {

ceres::Solver::Summary solve_dense(ceres::Problem& prob, int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &prob, &sum);
  return sum;
}

ceres::Solver::Summary solve_bounded_dense(ceres::CostFunction* cost, double* x, int n, const double* lo,
                                           const double* hi, int max_iterations) {
  ceres::Problem prob;
  prob.AddResidualBlock(cost, nullptr, x);
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(lo[i])) prob.SetParameterLowerBound(x, i, lo[i]);
    if (std::isfinite(hi[i])) prob.SetParameterUpperBound(x, i, hi[i]);
  }
  return solve_dense(prob, max_iterations);
}

}  // namespace teletune::ident::detail
