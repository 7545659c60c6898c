#include "loop.hpp"

#include <algorithm>
#include <cmath>

#include <unsupported/Eigen/MatrixFunctions>

namespace teletune::haptic::detail {
namespace {
// Gauss-Legendre nodes and weights on [-1, 1], 8 points.
constexpr double kGx[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
                           0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
constexpr double kGw[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                           0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

// e^{A s} and int_0^s e^{A t} dt B from the exponential of [[A, B], [0, 0]] s.
void zoh(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, double s, Eigen::MatrixXd& Phi, Eigen::VectorXd& Gam) {
  const int n = static_cast<int>(A.rows());
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n + 1);
  M.topLeftCorner(n, n) = A * s;
  M.topRightCorner(n, 1) = B * s;
  const Eigen::MatrixXd E = M.exp();
  Phi = E.topLeftCorner(n, n);
  Gam = E.topRightCorner(n, 1);
}
}  // namespace

SampledLoop::SampledLoop(const HapticDevice& dev) : dev_(dev) {
  const double T = dev.sample_time, m = dev.mass, b = dev.damping;
  const auto& act = dev.actuator;
  // Filter F(s) = N(s)/D(s) in controllable canonical form (D made monic).
  if (!act.denominator.empty()) {
    const double lead = act.denominator.front();
    na_ = static_cast<int>(act.denominator.size()) - 1;
    Aa_ = Eigen::MatrixXd::Zero(na_, na_);
    Ba_ = Eigen::VectorXd::Zero(na_);
    Ca_ = Eigen::RowVectorXd::Zero(na_);
    for (int i = 0; i + 1 < na_; ++i) Aa_(i, i + 1) = 1.0;
    for (int i = 0; i < na_; ++i) Aa_(na_ - 1, i) = -act.denominator[static_cast<std::size_t>(na_ - i)] / lead;
    Ba_(na_ - 1) = 1.0;
    const std::size_t nn = act.numerator.size();
    for (std::size_t i = 0; i < nn; ++i) Ca_(static_cast<int>(i)) = act.numerator[nn - 1 - i] / lead;
    zoh(Aa_, Ba_, T, Phia_, Gama_);
    // Composite Gauss-Legendre over [0, T]: one panel per unit of |eigenvalue| T (at least one).
    const double speed = Aa_.eigenvalues().cwiseAbs().maxCoeff() * T;
    const int panels = std::clamp(static_cast<int>(std::ceil(speed)), 1, 64);
    const double h = T / panels;
    for (int p = 0; p < panels; ++p)
      for (int q = 0; q < 8; ++q) {
        const double s = h * (p + 0.5 * (kGx[q] + 1.0));
        Eigen::MatrixXd P;
        Eigen::VectorXd G;
        zoh(Aa_, Ba_, s, P, G);
        E_.push_back(Ca_ * P);
        gam_.push_back(Ca_ * G);
        wq_.push_back(0.5 * h * kGw[q]);
      }
  }
  // Delay line and FIR: u_k = sum_i g_i c_{k-i}.
  const std::size_t delay = static_cast<std::size_t>(dev.compute_delay + act.dead_samples);
  const std::vector<double> fir = act.fir_taps.empty() ? std::vector<double>{1.0} : act.fir_taps;
  g_.assign(delay + fir.size(), 0.0);
  for (std::size_t i = 0; i < fir.size(); ++i) g_[delay + i] = fir[i];
  // Device and filter under ZOH: q = [x, x', xi], m x'' = -b x' - f_a, f_a = Ca xi (or u).
  const int nq = 2 + na_;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nq, nq);
  Eigen::VectorXd Bq = Eigen::VectorXd::Zero(nq);
  A(0, 1) = 1.0;
  A(1, 1) = -b / m;
  if (na_ > 0) {
    A.block(1, 2, 1, na_) = -Ca_ / m;
    A.block(2, 2, na_, na_) = Aa_;
    Bq.tail(na_) = Ba_;
  } else {
    Bq(1) = -1.0 / m;
  }
  zoh(A, Bq, T, Phi_, Gam_);
  if (dev.velocity == VelocityEstimate::kBackwardDifference) {
    vb_ = 1.0 / T;
    va_ = 0.0;
  } else {
    const auto c = dirty_derivative_coefficients(dev.velocity_cutoff, T);
    vb_ = c.beta;
    va_ = c.a;
  }
}

Actuation SampledLoop::at(double theta) const {
  const cplx z = std::polar(1.0, theta);
  const cplx zi = std::conj(z);
  Actuation r;
  cplx g = 0.0, zp = 1.0;
  for (double gi : g_) {
    g += gi * zp;
    zp *= zi;
  }
  if (na_ == 0) {
    r.gbar = g;
    r.rho = 0.0;
  } else {
    const Eigen::MatrixXcd M = z * Eigen::MatrixXcd::Identity(na_, na_) - Phia_.cast<cplx>();
    const Eigen::VectorXcd xi = M.partialPivLu().solve(Gama_.cast<cplx>());
    std::vector<cplx> G(E_.size());
    cplx mean = 0.0;
    double T = 0.0;
    for (std::size_t q = 0; q < E_.size(); ++q) {
      G[q] = (E_[q].cast<cplx>() * xi)(0) + gam_[q];
      mean += wq_[q] * G[q];
      T += wq_[q];
    }
    mean /= T;
    double rho = 0.0;
    for (std::size_t q = 0; q < E_.size(); ++q) rho += wq_[q] * std::norm(G[q] - mean);
    r.gbar = g * mean;
    r.rho = std::norm(g) * rho;
  }
  r.v = vb_ * (z - 1.0) / (z - va_);
  return r;
}

void SampledLoop::position_impulse(std::vector<double>& gk, std::vector<double>& gb) const {
  constexpr std::size_t kMax = 1000000;
  // The filter's response to a unit pulse u_0 = 1, averaged over each sample.
  std::vector<double> p;
  if (na_ == 0) {
    p = {1.0};
  } else {
    const double T = dev_.sample_time;
    double p0 = 0.0;
    for (std::size_t q = 0; q < gam_.size(); ++q) p0 += wq_[q] * gam_[q];
    p.push_back(p0 / T);
    Eigen::VectorXd xi = Gama_;
    const double ref = std::max(std::fabs(p0 / T), xi.norm());
    while (p.size() < kMax && xi.norm() > 1e-16 * ref) {
      double f = 0.0;
      for (std::size_t q = 0; q < E_.size(); ++q) f += wq_[q] * (E_[q] * xi)(0);
      p.push_back(f / T);
      xi = Phia_ * xi;
    }
  }
  // Delay line and FIR.
  gk.assign(g_.size() + p.size() - 1, 0.0);
  for (std::size_t i = 0; i < g_.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) gk[i + j] += g_[i] * p[j];
  // Velocity estimate v = V(z) x: backward difference (1 - z^-1)/T, or beta (1 - z^-1)/(1 - a z^-1).
  std::vector<double> v = {vb_};
  for (double ai = 1.0; v.size() < kMax;) {
    const double next = vb_ * ai * (va_ - 1.0);  // beta a^(i-1) (a - 1)
    v.push_back(next);
    ai *= va_;
    if (std::fabs(ai) < 1e-16) break;
  }
  gb.assign(gk.size() + v.size() - 1, 0.0);
  for (std::size_t i = 0; i < gk.size(); ++i)
    for (std::size_t j = 0; j < v.size(); ++j) gb[i + j] += gk[i] * v[j];
}

Eigen::MatrixXd SampledLoop::closed_loop(double K, double B) const {
  const int nq = 2 + na_, M = static_cast<int>(g_.size()) - 1;
  const int n = nq + 2 + M;
  const int is1 = nq, is2 = nq + 1, ih = nq + 2;  // x_{k-1}, v_{k-1}, c_{k-1}..c_{k-M}
  // c_k = K x_k + B v_k, v_k = va v_{k-1} + vb (x_k - x_{k-1}): c_k = r X_k
  Eigen::RowVectorXd v = Eigen::RowVectorXd::Zero(n);
  v(0) = vb_;
  v(is1) = -vb_;
  v(is2) = va_;
  Eigen::RowVectorXd r = B * v;
  r(0) += K;
  Eigen::RowVectorXd u = g_[0] * r;
  for (int i = 1; i <= M; ++i) u(ih + i - 1) += g_[static_cast<std::size_t>(i)];
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  A.block(0, 0, nq, nq) = Phi_;
  A.topRows(nq) += Gam_ * u;
  A(is1, 0) = 1.0;
  A.row(is2) = v;
  if (M > 0) {
    A.row(ih) = r;
    for (int i = 1; i < M; ++i) A(ih + i, ih + i - 1) = 1.0;
  }
  return A;
}

}  // namespace teletune::haptic::detail
