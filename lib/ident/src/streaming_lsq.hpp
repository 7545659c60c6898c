#pragma once
// Linear least squares min |A x - b| over rows that arrive one at a time, in memory independent
// of their number: blocks of rows are stacked under the current triangular factor R and folded
// by a Householder QR (the tall-skinny QR of Demmel et al.), so A = Q R and the problem becomes
// min |R x - z| plus the accumulated residual |P b|^2, exactly. The small final R is solved with
// column pivoting, which gives the rank of A (R has A's singular values).
#include <algorithm>

#include <Eigen/Dense>

namespace teletune::ident::detail {

class StreamingLeastSquares {
 public:
  explicit StreamingLeastSquares(int cols)
      : p_(cols), block_(std::max(1024, 4 * cols)), M_(Eigen::MatrixXd::Zero(cols + block_, cols)),
        z_(Eigen::VectorXd::Zero(cols + block_)) {}

  /// Adds the row a (cols coefficients) with right-hand side b.
  void add(const double* a, double b) {
    const Eigen::Index r = p_ + rows_;
    for (int i = 0; i < p_; ++i) M_(r, i) = a[i];
    z_(r) = b;
    if (++rows_ == block_) fold();
  }

  /// (A^T A)^-1 = R^-1 R^-T after solve() (full rank only): the unscaled covariance of x.
  Eigen::MatrixXd inverse_normal_matrix() const {
    const Eigen::MatrixXd R = M_.topRows(p_).triangularView<Eigen::Upper>();
    const Eigen::MatrixXd Ri =
        R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p_, p_));
    return Ri * Ri.transpose();
  }

  /// The factor of every row added so far: A = Q R, z = Q^T b (first cols rows), so that
  /// |A x - b|^2 = |R x - z|^2 + const for every x.
  void factor(Eigen::MatrixXd& R, Eigen::VectorXd& z) {
    if (rows_ > 0) fold();
    R = M_.topRows(p_).triangularView<Eigen::Upper>();
    z = z_.head(p_);
  }

  /// Solves; `rank` receives the numerical rank (Eigen's default threshold).
  Eigen::VectorXd solve(Eigen::Index& rank) {
    if (rows_ > 0) fold();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M_.topRows(p_));
    rank = qr.rank();
    return qr.solve(z_.head(p_));
  }

 private:
  void fold() {
    const Eigen::Index m = p_ + rows_;
    Eigen::Ref<Eigen::MatrixXd> top = M_.topRows(m);
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(top);  // in place
    auto zm = z_.head(m);
    zm.applyOnTheLeft(qr.householderQ().adjoint());
    M_.topRows(p_) = M_.topRows(p_).triangularView<Eigen::Upper>().toDenseMatrix();
    rows_ = 0;
  }

  int p_;
  int block_;
  int rows_ = 0;
  Eigen::MatrixXd M_;  // rows 0..p-1: R; then up to block_ new rows
  Eigen::VectorXd z_;
};

}  // namespace teletune::ident::detail
