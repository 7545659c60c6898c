#pragma once
// One bounded least-squares solve with Ceres, set up the same way for the joint refits
// (friction_joint.cpp), the position term (friction_position.cpp) and LuGre's (sigma0, sigma1)
// refinement (lugre.cpp): one residual block over one parameter block, dense QR (a few parameters,
// the residuals of one log), Levenberg-Marquardt, one thread, no logging.
#include <ceres/ceres.h>

namespace teletune::ident::detail {

/// Solves `prob` (its bounds already set) with those options; the problem stays usable afterwards
/// (e.g. for ceres::Covariance).
ceres::Solver::Summary solve_dense(ceres::Problem& prob, int max_iterations);

/// Minimises 1/2 |cost(x)|^2 over x[0..n) from its current value, with lo[i] <= x[i] <= hi[i]
/// (an infinite bound is no bound). Takes ownership of `cost`; x holds the end point.
ceres::Solver::Summary solve_bounded_dense(ceres::CostFunction* cost, double* x, int n, const double* lo,
                                           const double* hi, int max_iterations);

}  // namespace teletune::ident::detail
