#pragma once
// Momentum-based external torque observer (thesis 6.2, (6.1)-(6.7); De Luca et al.).
// Model (6.1): M(q) q'' + C(q,q') q' + F_v(q') + g(q) = tau + tau_ext, p = M q'.
// With M' = C + C^T (6.3), p' = C^T q' + tau + tau_ext - F_v - g (6.4), and the residual (6.5)
//   r = K [ p - p(0) - int_0^t (C^T q' + tau + r - F_v - g) dt ]
// obeys r' = -K r + K tau_ext (6.6): a first-order low-pass estimate of tau_ext (one pole -k_i
// per joint). (6.5) as printed omits p(0); it is needed unless the arm starts at rest.
// Discretisation: I_k = I_{k-1} + T (beta_{k-1} + r_{k-1}), r_k = K (p_k - p_0 - I_k), with
// beta = C^T q' + tau - F_v - g evaluated at the previous sample: the tau given at sample k-1
// is the torque applied over [k-1, k], which produced p_k - p_{k-1}. Then
// r_k = r_{k-1} + k T (tau_ext - r_{k-1}) + O(T^2): forward Euler of (6.6).
// The model terms (M, C, F_v, g) are inputs: the caller evaluates its own model each step.
#include <Eigen/Core>
#include <cmath>
#include <stdexcept>

#include "teletune/control/common.hpp"

namespace teletune::control {

template <int N>
struct MomentumObserverConfig {
  Eigen::Matrix<double, N, 1> gains = Eigen::Matrix<double, N, 1>::Constant(50.0);  ///< k_i > 0 [1/s]
  double dt = 0.004;  ///< sample time [s], > 0
};

template <int N>
class MomentumObserver {
 public:
  static_assert(N >= 1, "N must be a fixed size >= 1");
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;

  explicit MomentumObserver(const MomentumObserverConfig<N>& c) : c_(c) {
    if (!c.gains.allFinite() || !(c.gains.array() > 0.0).all())
      throw std::invalid_argument("MomentumObserverConfig.gains must be finite and > 0");
    if (!(c.dt > 0.0) || !std::isfinite(c.dt))
      throw std::invalid_argument("MomentumObserverConfig.dt must be finite and > 0");
    if (!((c.gains.array() * c.dt) < 2.0).all())  // r_k = r_{k-1} + k T (tau_ext - r_{k-1})
      throw std::invalid_argument("MomentumObserverConfig.gains * dt must be < 2 (stability)");
    reset();
  }
  void reset() noexcept {
    integral_.setZero();
    r_.setZero();
    out_.setZero();
    p0_.setZero();
    beta_prev_.setZero();
    started_ = false;
  }
  /// One sample: inertia M(q), Coriolis matrix C(q, q'), speed q', the torque tau commanded at
  /// this sample (applied until the next), gravity g(q) and model friction F_v(q').
  /// Non-finite input: residual() = 0, state untouched.
  StepStatus step(const Matrix& M, const Matrix& C, const Vector& qd, const Vector& tau,
                  const Vector& g, const Vector& friction) noexcept {
    if (!M.allFinite() || !C.allFinite() || !qd.allFinite() || !tau.allFinite() ||
        !g.allFinite() || !friction.allFinite()) {
      out_.setZero();
      return StepStatus::kNonFiniteInput;
    }
    const Vector p = M * qd;
    if (!started_) {
      p0_ = p;
      started_ = true;
    } else {
      integral_ += c_.dt * (beta_prev_ + r_);
    }
    r_ = c_.gains.cwiseProduct(p - p0_ - integral_);       // (6.5)
    beta_prev_ = C.transpose() * qd + tau - friction - g;  // (6.4) without tau_ext
    out_ = r_;
    return StepStatus::kOk;
  }
  const Vector& residual() const noexcept { return out_; }  ///< r ~ tau_ext filtered by (6.6)
  const MomentumObserverConfig<N>& config() const noexcept { return c_; }

 private:
  MomentumObserverConfig<N> c_;
  Vector integral_, r_, out_, p0_, beta_prev_;
  bool started_ = false;
};

struct MomentumObserver1DofConfig {
  double gain = 50.0;  ///< k > 0 [1/s]
  double dt = 0.004;   ///< sample time [s], > 0
};

/// 1-DOF form of (6.5): m(q) q'' + c q' + F_v + g = tau + tau_ext (c = m'/2 for the 1-DOF
/// "Coriolis" term, 0 for a constant mass).
class MomentumObserver1Dof {
 public:
  explicit MomentumObserver1Dof(const MomentumObserver1DofConfig& c)
      : obs_(MomentumObserverConfig<1>{Eigen::Matrix<double, 1, 1>::Constant(c.gain), c.dt}) {}
  void reset() noexcept { obs_.reset(); }
  StepStatus step(double m, double c, double qd, double tau, double g = 0.0,
                  double friction = 0.0) noexcept {
    using V = Eigen::Matrix<double, 1, 1>;
    return obs_.step(V::Constant(m), V::Constant(c), V::Constant(qd), V::Constant(tau),
                     V::Constant(g), V::Constant(friction));
  }
  double residual() const noexcept { return obs_.residual()(0); }

 private:
  MomentumObserver<1> obs_;
};

}  // namespace teletune::control
