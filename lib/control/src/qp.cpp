// Goldfarb-Idnani dual active-set QP (see qp.hpp). Explicit loops on preallocated storage: no
// Eigen expression here creates a temporary, so solve() never allocates.
#include "teletune/control/qp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teletune::control {

namespace {
constexpr int kIneq = 0;    // internal constraint kinds
constexpr int kEq = 1;
constexpr int kIgnore = 2;
}  // namespace

const char* to_string(QpStatus s) noexcept {
  switch (s) {
    case QpStatus::kOptimal: return "optimal";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kMaxIterations: return "max_iterations";
    case QpStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

QpSolver::QpSolver(int n, int m, QpConfig config) : n_(n), m_(m), config_(config) {
  if (n < 1) throw std::invalid_argument("QpSolver: n (variables) must be >= 1, got " + std::to_string(n));
  if (m < 0) throw std::invalid_argument("QpSolver: m (general rows) must be >= 0, got " + std::to_string(m));
  if (config.max_iterations < 0)
    throw std::invalid_argument("QpConfig.max_iterations must be >= 0 (0 = automatic)");
  if (!(config.feasibility_tolerance > 0.0) || !std::isfinite(config.feasibility_tolerance))
    throw std::invalid_argument("QpConfig.feasibility_tolerance must be finite and > 0");
  if (!(config.dependency_tolerance > 0.0) || !(config.dependency_tolerance < 1.0))
    throw std::invalid_argument("QpConfig.dependency_tolerance must be in (0, 1)");
  max_iterations_ = config.max_iterations > 0 ? config.max_iterations : 10 * (n + m) + 20;
  const int ni = 2 * (n + m);
  H_ = Eigen::MatrixXd::Identity(n, n);
  g_ = Eigen::VectorXd::Zero(n);
  lb_ = Eigen::VectorXd::Constant(n, -kInf);
  ub_ = Eigen::VectorXd::Constant(n, kInf);
  A_ = Eigen::MatrixXd::Zero(m, n);
  lbA_ = Eigen::VectorXd::Constant(m, -kInf);
  ubA_ = Eigen::VectorXd::Constant(m, kInf);
  x_ = Eigen::VectorXd::Zero(n);
  lam_b_ = Eigen::VectorXd::Zero(n);
  lam_A_ = Eigen::VectorXd::Zero(m);
  L_ = Eigen::MatrixXd::Zero(n, n);
  J_ = Eigen::MatrixXd::Zero(n, n);
  R_ = Eigen::MatrixXd::Zero(n, n);
  row_scale_ = Eigen::VectorXd::Zero(m);
  d_ = Eigen::VectorXd::Zero(n);
  z_ = Eigen::VectorXd::Zero(n);
  r_ = Eigen::VectorXd::Zero(n);
  u_ = Eigen::VectorXd::Zero(n);
  nvec_ = Eigen::VectorXd::Zero(n);
  active_ = Eigen::VectorXi::Zero(n);
  is_equality_ = Eigen::VectorXi::Zero(ni);
  was_active_ = Eigen::VectorXi::Zero(ni);
  in_active_ = Eigen::VectorXi::Zero(ni);
}

void QpSolver::clear_warm_start() noexcept { was_active_.setZero(); }

void QpSolver::normal_of(int k, double* out) const noexcept {
  const int side = k & 1;
  const int idx = k >> 1;
  const double sgn = side == 0 ? -1.0 : 1.0;
  if (idx < n_) {
    for (int i = 0; i < n_; ++i) out[i] = 0.0;
    out[idx] = sgn;
  } else {
    const int j = idx - n_;
    const double s = sgn * row_scale_(j);
    for (int i = 0; i < n_; ++i) out[i] = s * A_(j, i);
  }
}

double QpSolver::residual(int k) const noexcept {
  const int side = k & 1;
  const int idx = k >> 1;
  if (idx < n_) return side == 0 ? ub_(idx) - x_(idx) : x_(idx) - lb_(idx);
  const int j = idx - n_;
  double ax = 0.0;
  for (int i = 0; i < n_; ++i) ax += A_(j, i) * x_(i);
  return (side == 0 ? ubA_(j) - ax : ax - lbA_(j)) * row_scale_(j);
}

void QpSolver::compute_step(int k) noexcept {
  normal_of(k, nvec_.data());
  for (int c = 0; c < n_; ++c) {  // d = J' n
    double s = 0.0;
    for (int r = 0; r < n_; ++r) s += J_(r, c) * nvec_(r);
    d_(c) = s;
  }
  for (int r = 0; r < n_; ++r) {  // z = J2 d2
    double s = 0.0;
    for (int c = iq_; c < n_; ++c) s += J_(r, c) * d_(c);
    z_(r) = s;
  }
  for (int i = iq_ - 1; i >= 0; --i) {  // r = R^-1 d1
    double s = d_(i);
    for (int c = i + 1; c < iq_; ++c) s -= R_(i, c) * r_(c);
    r_(i) = s / R_(i, i);
  }
}

bool QpSolver::add_constraint() noexcept {
  for (int j = n_ - 1; j >= iq_ + 1; --j) {
    const double cc = d_(j - 1), ss = d_(j);
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    const double c = cc / h, s = ss / h;
    d_(j - 1) = h;
    d_(j) = 0.0;
    for (int k = 0; k < n_; ++k) {
      const double t1 = J_(k, j - 1), t2 = J_(k, j);
      J_(k, j - 1) = c * t1 + s * t2;
      J_(k, j) = s * t1 - c * t2;
    }
  }
  if (std::fabs(d_(iq_)) <= 1e-14 * R_norm_) return false;
  for (int i = 0; i <= iq_; ++i) R_(i, iq_) = d_(i);
  R_norm_ = std::max(R_norm_, std::fabs(d_(iq_)));
  ++iq_;
  return true;
}

void QpSolver::delete_constraint(int pos) noexcept {
  in_active_(active_(pos)) = 0;
  for (int i = pos; i < iq_ - 1; ++i) {
    active_(i) = active_(i + 1);
    u_(i) = u_(i + 1);
    for (int r = 0; r < iq_; ++r) R_(r, i) = R_(r, i + 1);
  }
  for (int r = 0; r < n_; ++r) R_(r, iq_ - 1) = 0.0;
  --iq_;
  for (int j = pos; j < iq_; ++j) {  // restore triangular form: zero R(j+1, j)
    const double cc = R_(j, j), ss = R_(j + 1, j);
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    const double c = cc / h, s = ss / h;
    R_(j, j) = h;
    R_(j + 1, j) = 0.0;
    for (int k = j + 1; k < iq_; ++k) {
      const double t1 = R_(j, k), t2 = R_(j + 1, k);
      R_(j, k) = c * t1 + s * t2;
      R_(j + 1, k) = s * t1 - c * t2;
    }
    for (int k = 0; k < n_; ++k) {
      const double t1 = J_(k, j), t2 = J_(k, j + 1);
      J_(k, j) = c * t1 + s * t2;
      J_(k, j + 1) = s * t1 - c * t2;
    }
  }
}

bool QpSolver::prepare() noexcept {
  const double tol = config_.feasibility_tolerance;
  // Cholesky H = L L' of the lower triangle.
  for (int j = 0; j < n_; ++j) {
    for (int i = j; i < n_; ++i) {
      double s = H_(i, j);
      if (!std::isfinite(s)) return false;
      for (int k = 0; k < j; ++k) s -= L_(i, k) * L_(j, k);
      if (i == j) {
        if (!(s > 0.0)) return false;
        L_(j, j) = std::sqrt(s);
      } else {
        L_(i, j) = s / L_(j, j);
      }
    }
  }
  // J = L^-T (upper triangular): solve L Y = I column by column, J = Y'.
  for (int c = 0; c < n_; ++c) {
    for (int i = 0; i < n_; ++i) {
      double s = (i == c) ? 1.0 : 0.0;
      for (int k = c; k < i; ++k) s -= L_(i, k) * J_(c, k);
      J_(c, i) = i < c ? 0.0 : s / L_(i, i);
    }
  }
  for (int i = 0; i < n_; ++i)
    if (!std::isfinite(g_(i))) return false;
  // Classify bounds and rows; NaN is invalid, an empty interval is detected later as infeasible.
  for (int i = 0; i < n_; ++i) {
    const double l = lb_(i), u = ub_(i);
    if (std::isnan(l) || std::isnan(u) || l == kInf || u == -kInf) return false;
    const bool eq = (l == u) && std::isfinite(l);
    is_equality_(2 * i) = eq ? kEq : (u == kInf ? kIgnore : kIneq);
    is_equality_(2 * i + 1) = eq ? kIgnore : (l == -kInf ? kIgnore : kIneq);
  }
  for (int j = 0; j < m_; ++j) {
    double nrm2 = 0.0;
    for (int i = 0; i < n_; ++i) {
      const double a = A_(j, i);
      if (!std::isfinite(a)) return false;
      nrm2 += a * a;
    }
    const double l = lbA_(j), u = ubA_(j);
    if (std::isnan(l) || std::isnan(u) || l == kInf || u == -kInf) return false;
    const int k = 2 * (n_ + j);
    if (nrm2 == 0.0) {  // 0 in [l, u] or nothing
      row_scale_(j) = 0.0;
      is_equality_(k) = is_equality_(k + 1) = kIgnore;
      // 0 outside [l, u]: keep the violated side; its zero normal makes solve() report
      // kInfeasible (no primal or dual step can change its residual).
      row_scale_(j) = 1.0;
      if (u < -tol) is_equality_(k) = kIneq;
      if (l > tol) is_equality_(k + 1) = kIneq;
      continue;
    }
    row_scale_(j) = 1.0 / std::sqrt(nrm2);
    const bool eq = (l == u) && std::isfinite(l);
    is_equality_(k) = eq ? kEq : (u == kInf ? kIgnore : kIneq);
    is_equality_(k + 1) = eq ? kIgnore : (l == -kInf ? kIgnore : kIneq);
  }
  return true;
}

void QpSolver::finish(QpStatus status, int iterations) noexcept {
  lam_b_.setZero();
  lam_A_.setZero();
  for (int p = 0; p < iq_; ++p) {
    const int k = active_(p);
    const double u = (k & 1) == 0 ? u_(p) : -u_(p);
    const int idx = k >> 1;
    if (idx < n_) lam_b_(idx) = u;
    else lam_A_(idx - n_) = u * row_scale_(idx - n_);
  }
  double f = 0.0;
  for (int i = 0; i < n_; ++i) {
    double hx = 0.0;
    for (int j = 0; j < n_; ++j) hx += (i >= j ? H_(i, j) : H_(j, i)) * x_(j);
    f += x_(i) * (0.5 * hx + g_(i));
  }
  const int ni = num_internal();
  for (int k = 0; k < ni; ++k) was_active_(k) = in_active_(k);
  result_.status = status;
  result_.iterations = iterations;
  result_.active_count = iq_;
  result_.objective = f;
}

QpResult QpSolver::solve() noexcept {
  const int ni = num_internal();
  iq_ = 0;
  R_norm_ = 1.0;
  for (int k = 0; k < ni; ++k) in_active_(k) = 0;
  if (!prepare()) {
    x_.setZero();
    finish(QpStatus::kInvalidInput, 0);
    return result_;
  }
  const double tol = config_.feasibility_tolerance;
  const double dep = config_.dependency_tolerance;
  // Unconstrained minimum x = -H^-1 g = -J J' g.
  for (int c = 0; c < n_; ++c) {
    double s = 0.0;
    for (int r = 0; r < n_; ++r) s += J_(r, c) * g_(r);
    d_(c) = s;
  }
  for (int r = 0; r < n_; ++r) {
    double s = 0.0;
    for (int c = 0; c < n_; ++c) s += J_(r, c) * d_(c);
    x_(r) = -s;
  }
  int iter = 0;
  auto d_norms = [&](double& d2sq, double& dsq) {
    d2sq = 0.0;
    dsq = 0.0;
    for (int i = 0; i < n_; ++i) {
      dsq += d_(i) * d_(i);
      if (i >= iq_) d2sq += d_(i) * d_(i);
    }
  };
  // Equalities: full primal steps, multipliers of either sign.
  for (int k = 0; k < ni; ++k) {
    if (is_equality_(k) != kEq) continue;
    compute_step(k);
    const double s = residual(k);
    double d2sq, dsq;
    d_norms(d2sq, dsq);
    if (std::sqrt(d2sq) <= dep * std::sqrt(dsq) || iq_ == n_) {
      if (std::fabs(s) <= tol) continue;  // redundant equality
      finish(QpStatus::kInfeasible, iter);
      return result_;
    }
    const double t = -s / d2sq;
    for (int i = 0; i < n_; ++i) x_(i) += t * z_(i);
    for (int p = 0; p < iq_; ++p) u_(p) -= t * r_(p);
    ++iter;
    if (!add_constraint()) {
      finish(QpStatus::kInfeasible, iter);
      return result_;
    }
    active_(iq_ - 1) = k;
    u_(iq_ - 1) = t;
    in_active_(k) = 1;
  }
  for (;;) {
    // Choose a violated inequality: previously active ones first when warm starting.
    int p = -1;
    double worst = -tol;
    if (config_.warm_start) {
      for (int k = 0; k < ni; ++k) {
        if (is_equality_(k) != kIneq || in_active_(k) || !was_active_(k)) continue;
        const double s = residual(k);
        if (s < worst) { worst = s; p = k; }
      }
    }
    if (p < 0) {
      for (int k = 0; k < ni; ++k) {
        if (is_equality_(k) != kIneq || in_active_(k)) continue;
        const double s = residual(k);
        if (s < worst) { worst = s; p = k; }
      }
    }
    if (p < 0) {
      finish(QpStatus::kOptimal, iter);
      return result_;
    }
    double s_p = worst;
    double u_plus = 0.0;
    for (;;) {
      if (iter >= max_iterations_) {
        finish(QpStatus::kMaxIterations, iter);
        return result_;
      }
      ++iter;
      compute_step(p);
      // Dual step length: the first active inequality whose multiplier reaches zero.
      double t1 = kInf;
      int l = -1;
      for (int q = 0; q < iq_; ++q) {
        if (is_equality_(active_(q)) == kEq || !(r_(q) > 0.0)) continue;
        const double ratio = u_(q) / r_(q);
        if (ratio < t1) { t1 = ratio; l = q; }
      }
      double d2sq, dsq;
      d_norms(d2sq, dsq);
      const bool dependent = std::sqrt(d2sq) <= dep * std::sqrt(dsq) || iq_ == n_;
      const double t2 = dependent ? kInf : -s_p / d2sq;
      const double t = std::min(t1, t2);
      if (t == kInf) {  // violated, and neither primal nor dual step can fix it
        finish(QpStatus::kInfeasible, iter);
        return result_;
      }
      if (dependent) {  // pure dual step, then drop the blocking constraint
        for (int q = 0; q < iq_; ++q) u_(q) -= t * r_(q);
        u_plus += t;
        delete_constraint(l);
        continue;
      }
      for (int i = 0; i < n_; ++i) x_(i) += t * z_(i);
      for (int q = 0; q < iq_; ++q) u_(q) -= t * r_(q);
      u_plus += t;
      if (t2 <= t1) {  // full step: p becomes active
        if (!add_constraint()) {
          finish(QpStatus::kInfeasible, iter);
          return result_;
        }
        active_(iq_ - 1) = p;
        u_(iq_ - 1) = u_plus;
        in_active_(p) = 1;
        break;
      }
      delete_constraint(l);  // partial step
      s_p = residual(p);
    }
  }
}

}  // namespace teletune::control
