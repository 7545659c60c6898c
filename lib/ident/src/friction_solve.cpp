// Step 2 of fit_friction: joint refinement of the (B.4) parameters with Ceres, the residuals of
// each side handed over in compressed chunks.
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "friction_internal.hpp"
#include "teletune/core/error.hpp"

namespace teletune::ident::detail {
namespace {

// A chunk of samples of one side: residuals model - measured, robustified per sample, handed to
// Ceres compressed. With J (m x 6) the chunk's Jacobian and r its residuals, J = Q1 R (thin
// Householder QR) gives |r + J dx|^2 = |Q1^T r + R dx|^2 + |P r|^2 with P = I - Q1 Q1^T and
// P J = 0: the 7 residuals [Q1^T r; |P r|] with Jacobian [R; 0] have exactly the cost, gradient
// J^T r, normal matrix J^T J and so Gauss-Newton/LM steps and covariance of the m raw ones.
// Ceres then holds 7 rows per 4096 samples instead of a dense N x 11 Jacobian (88 MB at 1e6
// samples, zeroed, copied and scaled on every evaluation: most of the fit time).
// Parameter blocks (all of size 1): kappa, tau_c, tau_s, alpha, eta, q_o.
class FrictionChunkCost final : public ceres::CostFunction {
 public:
  static constexpr int kCols = 6;
  static constexpr int kCompressed = kCols + 1;
  FrictionChunkCost(const double* q, const double* qd, const double* y, int n, RobustLoss loss,
                    double scale)
      : q_(q), qd_(qd), y_(y), n_(n), loss_(loss), scale_(scale), compressed_(n > kCompressed) {
    set_num_residuals(compressed_ ? kCompressed : n);
    for (int k = 0; k < kCols; ++k) mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    const double side[kSideParams] = {p[0][0], p[1][0], p[2][0], p[3][0], p[4][0]};
    const double q_o = p[5][0];
    if (!compressed_) {
      double d[kCols];
      for (int i = 0; i < n_; ++i) {
        const double f = side_model(side, q_o, q_[i], qd_[i], jac ? d : nullptr);
        double rt = 0, w = 1;
        robustify(loss_, scale_, f - y_[i], rt, w);
        residuals[i] = rt;
        if (jac)
          for (int b = 0; b < kCols; ++b)
            if (jac[b]) jac[b][i] = w * d[b];
      }
      return true;
    }
    if (!jac) {  // cost only: any 7 numbers with the chunk's sum of squares
      double ss = 0;
      for (int i = 0; i < n_; ++i) {
        double rt = 0, w = 1;
        robustify(loss_, scale_, side_model(side, q_o, q_[i], qd_[i], nullptr) - y_[i], rt, w);
        ss += rt * rt;
      }
      residuals[0] = std::sqrt(ss);
      for (int k = 1; k < kCompressed; ++k) residuals[k] = 0.0;
      return true;
    }
    // Scratch of this thread, sized once (no allocation per evaluation).
    thread_local Eigen::MatrixXd J;
    thread_local Eigen::VectorXd r;
    J.resize(n_, kCols);
    r.resize(n_);
    double d[kCols];
    for (int i = 0; i < n_; ++i) {
      double rt = 0, w = 1;
      robustify(loss_, scale_, side_model(side, q_o, q_[i], qd_[i], d) - y_[i], rt, w);
      r(i) = rt;
      for (int b = 0; b < kCols; ++b) J(i, b) = w * d[b];
    }
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(J);  // in place
    r.applyOnTheLeft(qr.householderQ().adjoint());
    for (int k = 0; k < kCols; ++k) residuals[k] = r(k);
    residuals[kCols] = r.tail(n_ - kCols).norm();
    const auto& R = qr.matrixQR();
    for (int b = 0; b < kCols; ++b) {
      if (!jac[b]) continue;
      for (int k = 0; k < kCols; ++k) jac[b][k] = k <= b ? R(k, b) : 0.0;
      jac[b][kCols] = 0.0;
    }
    return true;
  }

 private:
  const double *q_, *qd_, *y_;
  int n_;
  RobustLoss loss_;
  double scale_;
  bool compressed_;
};

constexpr int kChunk = 4096;

}  // namespace

void add_friction_residuals(ceres::Problem& prob, const FitState& st_, Params& pp, RobustLoss loss,
                            const StatusArray& st) {
  for (int s = 0; s < 2; ++s) {
    if (!st_.has[s]) continue;
    const auto& S = st_.side[s];
    const int n = static_cast<int>(S.qd.size());
    for (int i0 = 0; i0 < n; i0 += kChunk) {
      const int m = std::min(kChunk, n - i0);
      auto* cost = new FrictionChunkCost(S.q.data() + i0, S.qd.data() + i0, S.y.data() + i0, m, loss,
                                         st_.loss_scale);
      double* b = &pp[static_cast<std::size_t>(s * kSideParams)];
      prob.AddResidualBlock(cost, nullptr, {b, b + 1, b + 2, b + 3, b + 4, &pp[kQo]});
    }
  }
  for (std::size_t k = 0; k < pp.size(); ++k) {
    if (!prob.HasParameterBlock(&pp[k])) continue;
    if (st[k] == Identifiability::kFixed || st[k] == Identifiability::kNoData ||
        st[k] == Identifiability::kRankDeficient) {
      prob.SetParameterBlockConstant(&pp[k]);
      continue;
    }
    if (std::isfinite(st_.lo[k])) prob.SetParameterLowerBound(&pp[k], 0, st_.lo[k]);
    if (std::isfinite(st_.hi[k])) prob.SetParameterUpperBound(&pp[k], 0, st_.hi[k]);
  }
}

void solve_friction(FitState& s, const FrictionFitOptions& opt, FrictionFitResult& res) {
  if (!opt.refine) {
    res.status = FitStatus::kInitialGuessOnly;
    res.message = "refinement skipped (initial guess only)";
    return;
  }
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem prob(po);
  // q_o free is rank-deficient: keep it constant in the solve (the diagnosis reports it).
  auto st_solve = s.status;
  if (opt.free_q_o) st_solve[kQo] = Identifiability::kFixed;
  add_friction_residuals(prob, s, s.p, opt.loss, st_solve);
  ceres::Solver::Options so;
  // 10 parameters: the normal equations are 10 x 10 whatever the number of samples.
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &prob, &sum);
  res.initial_cost = sum.initial_cost;
  res.final_cost = sum.final_cost;
  res.iterations = static_cast<int>(sum.iterations.size());
  res.message = sum.BriefReport();
  if (sum.termination_type == ceres::CONVERGENCE)
    res.status = FitStatus::kConverged;
  else if (sum.termination_type == ceres::NO_CONVERGENCE)
    res.status = FitStatus::kNoConvergence;
  else
    throw ComputationError("friction refinement failed: " + sum.message);
}

}  // namespace teletune::ident::detail
