#pragma once
// Sliding-mode MPC (thesis section 3.8, Fig. 3.22): the equivalent control v^eq is the solution of
// a one-step QP (horizon k = 1) that stays as close as possible to the impedance law under
// constraints, and the sliding term v^smc = -K s(Sigma) rejects the model uncertainty.
//
// 1-DOF (3.69), written for a generic device error e (master: e = x_m; slave: e = x~_s =
// x_s - k_p x_m^d), reference acceleration a_ref (master 0, slave k_p xdd_m^d) and external force
// term f of the desired impedance  mbar e'' + bbar e' + kbar e = f  (master (3.6):
// f = f_h - k_f f_e^d; slave (3.10): f = -f_e):
//   v_imp = a_ref + (f - bbar e' - kbar e) / mbar                         (3.33), (3.39)
//   v^eq  = argmin_v Q (v - v_imp)^2  s.t. v_low <= v <= v_high,  A_low <= a v <= A_high   (3.69)
//   sigma = e' + bbar/mbar e + kbar/mbar int e - 1/mbar int f             (3.27), (3.35) corrected
//   Sigma = sigma - lambda,  v = v^eq - K s(Sigma)                        (3.60), (3.40)
// Reaching function: fixed lambda = sigma(t0) (3.63), valid only while v^eq = v_imp; adaptive
// (3.70): on the nominal double integrator sigma' = v - v_imp, so
//   lambda(t) = sigma(t0) + int_t0^t (v^eq - v_imp) dt,
// i.e. the part of the sliding-variable drift caused by the constraint is not seen as a
// disturbance and the sliding term does not undo the constraint (Fig. 3.23-3.24).
// (3.69) prints the box on v + v_smc; with box_includes_smc the box is applied to the total
// command (v^smc is known before the QP), otherwise to v^eq as in the text's simulation.
//
// Multi-DOF (5.23)/(5.25): SmpcQp<M, N> solves
//   min_v |A v - b|_W^2 + eps |v|^2  s.t.  v_low <= v <= v_high,  A_low <= C v <= A_high
// (the decision variable is v, not q as printed in (5.23)). eps > 0 makes the Hessian definite
// for a redundant task (N < M); with no active constraint the solution tends to the weighted
// minimum-norm pseudo-inverse solution (5.24) as eps -> 0.
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "teletune/control/common.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/control/qp.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/switching.hpp"

namespace teletune::control {

struct SmpcConfig {
  double mbar = 1.0;   ///< desired mass [kg]
  double bbar = 4.0;   ///< desired damping [N s/m]
  double kbar = 4.0;   ///< desired stiffness [N/m]
  double K = 1.0;      ///< sliding gain [m/s^2]
  Switching switching = Switching::kSaturation;
  double phi = 0.01;   ///< boundary layer of s(Sigma) [m/s] (sigma is a velocity)
  double T = 0.004;    ///< sample time [s]
  double Q = 1.0;      ///< weight of the cost (3.69) [-] (> 0; the 1-D minimiser does not depend on it)
  double v_low = -std::numeric_limits<double>::infinity();   ///< box on v^eq [m/s^2]
  double v_high = std::numeric_limits<double>::infinity();   ///< box on v^eq [m/s^2]
  int rows = 0;        ///< number of general rows A_low <= a v <= A_high (set with set_row)
  bool adaptive_reaching = true;  ///< (3.70) if true, fixed (3.63) if false
  bool box_includes_smc = false;  ///< apply the box to v^eq + v^smc (as printed in (3.69))
};

struct SmpcInput {
  double e = 0.0;      ///< position error [m] (x_m or x~_s)
  double de = 0.0;     ///< its rate [m/s]
  double a_ref = 0.0;  ///< reference acceleration [m/s^2] (0 or k_p xdd_m^d)
  double f = 0.0;      ///< external force term of the desired impedance [N]
};

struct SmpcOutput {
  double v = 0.0;      ///< commanded acceleration v^eq + v^smc [m/s^2]
  double v_eq = 0.0;   ///< QP equivalent control [m/s^2]
  double v_imp = 0.0;  ///< unconstrained impedance law (3.33)/(3.39) [m/s^2]
  double v_smc = 0.0;  ///< sliding term [m/s^2]
  double sigma = 0.0;  ///< sliding variable [m/s]
  double Sigma = 0.0;  ///< integral sliding variable sigma - lambda [m/s]
  QpStatus qp = QpStatus::kOptimal;
};

/// 1-DOF sliding-mode MPC (3.69)-(3.70).
class Smpc {
 public:
  explicit Smpc(const SmpcConfig& config);
  const SmpcConfig& config() const noexcept { return cfg_; }

  /// Row i of the general constraints: A_low <= a v^eq <= A_high (infinite sides allowed).
  /// Online: noexcept; false (row unchanged) for i outside [0, rows), a non-finite a, a NaN side
  /// or A_low > A_high.
  bool set_row(int i, double a, double A_low, double A_high) noexcept;
  /// Box on v^eq (or on the total with box_includes_smc). Online: noexcept; false (box
  /// unchanged) for a NaN side or v_low > v_high.
  bool set_box(double v_low, double v_high) noexcept;
  /// Online change of the desired impedance mbar, bbar, kbar (variable impedance, 4.5): the
  /// integrals of e and f are kept and the reaching offset lambda is re-based so that Sigma of the
  /// last sample, re-evaluated with the new target, is unchanged (bumpless). False (nothing
  /// changed) for a non-finite or non-positive target. noexcept, allocation-free.
  bool set_target(const ImpedanceTarget& t) noexcept;
  ImpedanceTarget target() const noexcept { return {cfg_.mbar, cfg_.bbar, cfg_.kbar}; }

  void reset() noexcept;
  /// Kok; kSaturated when a constraint is active or the QP failed (then v^eq is v_imp clipped to
  /// the box, and out.qp tells why); kNonFiniteInput (a non-finite input, or a command that
  /// overflows from finite input): out = 0, state untouched.
  StepStatus step(const SmpcInput& in, SmpcOutput& out) noexcept;

 private:
  SmpcConfig cfg_;
  QpSolver qp_;
  bool started_ = false;
  double int_e_ = 0.0, int_f_ = 0.0, lambda_ = 0.0;
  // the last sample, for the bumpless set_target: its input, the integrals it used, its sigma
  SmpcInput last_in_{};
  double last_int_e_ = 0.0, last_int_f_ = 0.0, last_sigma_ = 0.0;
};

template <class Device>
struct SmpcControllerConfig {
  typename Device::Params device;  ///< estimates, desired impedance (the SMPC's target), scales
  SmpcConfig smpc;                 ///< gains, box, rows; its mbar/bbar/kbar are replaced by device.target
};

/// A device's sliding-mode MPC with the inverse dynamics of smc.hpp's Device (the 1-DOF master
/// (3.2) or slave (3.13)): step(signals) -> force, as SlidingController. Safe command on a
/// non-finite input, or on a force that is not finite: f = 0 with kNonFiniteInput.
template <class Device>
class SmpcController {
 public:
  using Config = SmpcControllerConfig<Device>;
  using Signals = typename Device::Signals;
  explicit SmpcController(const Config& c) : p_(c.device), smpc_(with_target(c)) {
    Device::validate(c.device, std::string(Device::kName) + "SmpcControllerConfig");
  }
  void reset() noexcept {
    smpc_.reset();
    out_ = SmpcOutput{};
    f_ = 0.0;
  }
  StepStatus step(const Signals& s) noexcept {
    // f = f(v = 0) + m_hat v: checking f(v = 0) first keeps the SMPC's state untouched when the
    // inverse dynamics itself is not finite.
    if (!Device::finite(s) || !std::isfinite(Device::force(p_, s, 0.0))) return fault();
    const ErrorSample m = Device::map(p_, s);
    const StepStatus st = smpc_.step({m.e, m.ed, m.a_ref, -m.u_ext}, out_);
    if (is_fault(st)) return fault();
    const double f = Device::force(p_, s, out_.v);
    if (!std::isfinite(f)) return fault();
    f_ = f;
    return st;
  }
  /// Bumpless online change of the desired impedance (Smpc::set_target); false: unchanged.
  bool set_target(const ImpedanceTarget& t) noexcept {
    if (!smpc_.set_target(t)) return false;
    p_.target = t;
    return true;
  }
  bool set_box(double v_low, double v_high) noexcept { return smpc_.set_box(v_low, v_high); }
  bool set_row(int i, double a, double A_low, double A_high) noexcept { return smpc_.set_row(i, a, A_low, A_high); }
  double force() const noexcept { return f_; }
  double v() const noexcept { return out_.v; }
  double v_eq() const noexcept { return out_.v_eq; }
  double Sigma() const noexcept { return out_.Sigma; }
  const SmpcOutput& output() const noexcept { return out_; }
  const Smpc& smpc() const noexcept { return smpc_; }
  const typename Device::Params& device() const noexcept { return p_; }

 private:
  static SmpcConfig with_target(const Config& c) {
    SmpcConfig s = c.smpc;
    s.mbar = c.device.target.mbar;
    s.bbar = c.device.target.bbar;
    s.kbar = c.device.target.kbar;
    return s;
  }
  StepStatus fault() noexcept {
    f_ = 0.0;
    out_ = SmpcOutput{};
    return StepStatus::kNonFiniteInput;
  }
  typename Device::Params p_;
  Smpc smpc_;
  SmpcOutput out_{};
  double f_ = 0.0;
};

using MasterSmpc = SmpcController<MasterDevice>;
using SlaveSmpc = SmpcController<SlaveDevice>;

struct SmpcQpConfig {
  double eps = 1e-6;  ///< regularisation weight eps of |v|^2 [-] (> 0)
  int rows = 0;       ///< number of general rows A_low <= C v <= A_high
  QpConfig qp{};
};

/// One-step QP equivalent control for M joints and an N-dimensional task (5.23)/(5.25).
template <int M, int N>
class SmpcQp {
 public:
  using JointVector = Eigen::Matrix<double, M, 1>;
  using TaskVector = Eigen::Matrix<double, N, 1>;
  using TaskMatrix = Eigen::Matrix<double, N, M>;

  explicit SmpcQp(const SmpcQpConfig& config = {})
      : cfg_(config), qp_(M, config.rows, config.qp) {
    if (!(config.eps > 0.0) || !std::isfinite(config.eps))
      throw std::invalid_argument("SmpcQpConfig.eps must be finite and > 0, got " + std::to_string(config.eps));
    W_.setOnes();
  }
  const SmpcQpConfig& config() const noexcept { return cfg_; }
  int rows() const noexcept { return cfg_.rows; }

  /// Task weights W (diagonal, finite and > 0). Online: noexcept; false (unchanged) otherwise.
  bool set_task_weights(const TaskVector& w) noexcept {
    for (int i = 0; i < N; ++i)
      if (!(w(i) > 0.0) || !std::isfinite(w(i))) return false;
    W_ = w;
    return true;
  }
  /// Box v_low <= v <= v_high (infinite sides allowed). Online: noexcept; false (unchanged) for
  /// a NaN side or v_low > v_high.
  bool set_box(const JointVector& v_low, const JointVector& v_high) noexcept {
    for (int j = 0; j < M; ++j)
      if (std::isnan(v_low(j)) || std::isnan(v_high(j)) || v_low(j) > v_high(j)) return false;
    for (int j = 0; j < M; ++j) {
      qp_.lb()(j) = v_low(j);
      qp_.ub()(j) = v_high(j);
    }
    return true;
  }
  /// Row i: A_low <= c v <= A_high (A_low == A_high: equality, e.g. (5.42)). Online: noexcept so
  /// that time-varying constraints can be updated in the loop; false (row unchanged) for i outside
  /// [0, rows), a non-finite c, a NaN side or A_low > A_high.
  template <class Row>
  bool set_row(int i, const Row& c, double A_low, double A_high) noexcept {
    if (i < 0 || i >= cfg_.rows || std::isnan(A_low) || std::isnan(A_high) || A_low > A_high) return false;
    for (int j = 0; j < M; ++j)
      if (!std::isfinite(c(j))) return false;
    for (int j = 0; j < M; ++j) qp_.A()(i, j) = c(j);
    qp_.lbA()(i) = A_low;
    qp_.ubA()(i) = A_high;
    return true;
  }

  /// Solves (5.25) for v; allocation-free. On failure v is left untouched.
  QpStatus solve(const TaskMatrix& A, const TaskVector& b, JointVector& v) noexcept {
    Eigen::Matrix<double, M, M> H = 2.0 * (A.transpose() * W_.asDiagonal() * A);
    H.diagonal().array() += 2.0 * cfg_.eps;
    const JointVector g = -2.0 * (A.transpose() * (W_.asDiagonal() * b));
    for (int j = 0; j < M; ++j) {
      qp_.g()(j) = g(j);
      for (int i = 0; i < M; ++i) qp_.H()(i, j) = H(i, j);
    }
    const QpResult r = qp_.solve();
    if (r.status == QpStatus::kOptimal)
      for (int j = 0; j < M; ++j) v(j) = qp_.x()(j);
    return r.status;
  }
  const QpSolver& solver() const noexcept { return qp_; }
  const QpResult& last_result() const noexcept { return qp_.last_result(); }

 private:
  SmpcQpConfig cfg_;
  QpSolver qp_;
  TaskVector W_;
};

}  // namespace teletune::control
