#pragma once
// Friction feed-forward from an identified model (appendix B, 6.3.2). Header-only, noexcept,
// allocation-free: evaluated once per joint per control step.
//
// Full model: the asymmetric Stribeck + viscous + Coulomb + torsional-spring curve (B.4), split by
// the sign of the speed as in (B.6), each side with its own parameters:
//   qd >= qd_th:  tau_f = tau_c+ + (tau_s+ - tau_c+) exp(-alpha+ |qd|) + kappa+ qd + eta+ (q + q_o)
//   qd <= -qd_th: tau_f = tau_c- + (tau_s- - tau_c-) exp(-alpha- |qd|) + kappa- qd + eta- (q + q_o)
// The sign of (B.4)'s sgn(qd) is carried by the signed parameters (Table B.1: tau_c- = -0.1008,
// tau_s- = -0.1870 are negative), so the negative side has no extra sign flip.
// Below the threshold, |qd| < qd_th, the smoothing (B.7) interpolates linearly between the two
// branches: tau_f = (tau_th+ - tau_th-) / (2 qd_th) qd + (tau_th+ + tau_th-) / 2 with
// tau_th+- = tau_f(q, +-qd_th). With qd_th = 0 the model is the discontinuous (B.4), qd = 0
// belonging to the positive side as in (B.6).
// Note (B.4): eta q_o is a constant offset indistinguishable from tau_c (B.3 of the thesis).
//
// Simplified model (6.13): the same with tau_s = tau_c and eta = 0, i.e. Coulomb + viscous per
// side with the linear interpolation inside +-qd_th (only kappa, tau_c and qd_threshold are used).
//
// Frictional memory (Hess and Soom 1990; Armstrong-Helouvry, Dupont and Canudas de Wit 1994): in
// sliding, friction follows the velocity through a lag. The full model is evaluated at the lagged
// velocity v_L of T_L dv_L/dt = qd - v_L (VelocityLag, FrictionCompensator). Identification
// (teletune::ident::memory_friction) runs these same classes over a log.
#include <cmath>

namespace teletune::control {

/// Parameters of one speed direction (Table B.1 columns). Units for a rotary joint.
struct FrictionSide {
  double kappa = 0.0;  ///< viscous coefficient [N m s/rad], >= 0
  double tau_c = 0.0;  ///< Coulomb torque, signed (negative on the negative side) [N m]
  double tau_s = 0.0;  ///< stiction (break-away) torque, signed like tau_c [N m]
  double alpha = 0.0;  ///< inverse Stribeck speed [s/rad], >= 0
  double eta = 0.0;    ///< torsional spring stiffness [N m/rad]
};

struct FrictionModel {
  FrictionSide positive;       ///< used for qd > 0
  FrictionSide negative;       ///< used for qd < 0
  double q_o = 0.0;            ///< spring rest offset of (B.4) [rad]
  double qd_threshold = 0.005;  ///< smoothing half-width qd_th of (B.7)/(6.13) [rad/s], >= 0
};

/// nullptr if the model is usable, else the name of the first offending field.
inline const char* friction_model_error(const FrictionModel& m) noexcept {
  auto side_ok = [](const FrictionSide& s) {
    return std::isfinite(s.kappa) && std::isfinite(s.tau_c) && std::isfinite(s.tau_s) &&
           std::isfinite(s.alpha) && std::isfinite(s.eta) && s.alpha >= 0.0;
  };
  if (!side_ok(m.positive)) return "FrictionModel.positive";
  if (!side_ok(m.negative)) return "FrictionModel.negative";
  if (!std::isfinite(m.q_o)) return "FrictionModel.q_o";
  if (!(m.qd_threshold >= 0.0) || !std::isfinite(m.qd_threshold))
    return "FrictionModel.qd_threshold";
  return nullptr;
}

namespace detail {
// One branch of (B.4)/(B.6), without smoothing.
inline double friction_branch(const FrictionSide& s, double q, double q_o, double qd) noexcept {
  return s.tau_c + (s.tau_s - s.tau_c) * std::exp(-s.alpha * std::fabs(qd)) + s.kappa * qd +
         s.eta * (q + q_o);
}
// The two branches of (B.4) at (q, qd), unsmoothed, as midpoint M and half gap D: B+ = M + D,
// B- = M - D (the position-driven LuGre's normalisation).
inline void branch_mid_gap(const FrictionModel& m, double q, double qd, double& M, double& D) noexcept {
  const double bp = friction_branch(m.positive, q, m.q_o, qd);
  const double bn = friction_branch(m.negative, q, m.q_o, qd);
  M = 0.5 * (bp + bn);
  D = 0.5 * (bp - bn);
}
// |D| floored: the presliding scale of the bristle equation.
inline double gap_floor(double D) noexcept { return std::fabs(D) > 1e-12 ? std::fabs(D) : 1e-12; }
}  // namespace detail

/// (B.4) with the smoothing (B.7) below qd_threshold. Non-finite q or qd: returns 0 (no
/// feed-forward). A negative qd_threshold is treated as 0.
inline double friction_torque(const FrictionModel& m, double q, double qd) noexcept {
  if (!std::isfinite(q) || !std::isfinite(qd)) return 0.0;
  const double th = m.qd_threshold > 0.0 ? m.qd_threshold : 0.0;
  if (qd >= th) return detail::friction_branch(m.positive, q, m.q_o, qd);
  if (qd <= -th) return detail::friction_branch(m.negative, q, m.q_o, qd);
  // |qd| < th (so th > 0): (B.7) linear interpolation between the branch values at +-th.
  const double tp = detail::friction_branch(m.positive, q, m.q_o, th);
  const double tn = detail::friction_branch(m.negative, q, m.q_o, -th);
  return (tp - tn) / (2.0 * th) * qd + 0.5 * (tp + tn);
}

/// Simplified piecewise-linear model (6.13): tau_c+- + kappa+- qd outside +-qd_th, linear
/// interpolation inside. Uses only kappa, tau_c (per side) and qd_threshold. Non-finite qd: 0.
inline double friction_torque_simplified(const FrictionModel& m, double qd) noexcept {
  if (!std::isfinite(qd)) return 0.0;
  const double th = m.qd_threshold > 0.0 ? m.qd_threshold : 0.0;
  if (qd >= th) return m.positive.tau_c + m.positive.kappa * qd;
  if (qd <= -th) return m.negative.tau_c + m.negative.kappa * qd;
  const double tp = m.positive.tau_c + m.positive.kappa * th;
  const double tn = m.negative.tau_c - m.negative.kappa * th;
  return 0.5 * ((tp - tn) / th * qd + tp + tn);
}

/// First-order lag of the velocity, T_L dv_L/dt = qd - v_L, discretised exactly for qd held
/// over the step h (the sample qd[k] applies from t[k-1] to t[k]):
///   v_L[k] = a v_L[k-1] + (1 - a) qd[k],   a = exp(-h / T_L).
/// The first finite sample sets v_L = qd (no transient from rest). T_L = 0 is no lag (v_L = qd).
/// Non-finite qd: the state is kept and its last value returned (0 before the first sample).
/// A step h that is not finite and > 0 is replaced by the nominal step (the controller's sample
/// time); with neither, the state is held.
class VelocityLag {
 public:
  VelocityLag() noexcept = default;
  /// time_constant T_L [s] (>= 0, else treated as 0), nominal_step h0 [s] (> 0 for update(qd)).
  VelocityLag(double time_constant, double nominal_step) noexcept
      : T_(std::isfinite(time_constant) && time_constant > 0 ? time_constant : 0.0),
        h0_(std::isfinite(nominal_step) && nominal_step > 0 ? nominal_step : 0.0),
        a0_(coefficient(h0_)) {}

  /// v_L after a step of h [s] with the velocity qd [rad/s].
  double update(double qd, double h) noexcept {
    if (!std::isfinite(qd)) return v_;
    if (!primed_) {
      primed_ = true;
      return v_ = qd;
    }
    const double a = (std::isfinite(h) && h > 0) ? (h == h0_ ? a0_ : coefficient(h)) : a0_;
    return v_ = a * v_ + (1.0 - a) * qd;
  }
  /// v_L after one nominal step.
  double update(double qd) noexcept { return update(qd, h0_); }
  void reset() noexcept {
    v_ = 0.0;
    primed_ = false;
  }
  double value() const noexcept { return v_; }
  double time_constant() const noexcept { return T_; }
  double nominal_step() const noexcept { return h0_; }

 private:
  // a = exp(-h / T_L); 0 without lag; 1 (hold) without a step.
  double coefficient(double h) const noexcept {
    if (!(T_ > 0)) return 0.0;
    if (!(h > 0)) return 1.0;
    return std::exp(-h / T_);
  }
  double T_ = 0.0, h0_ = 0.0, a0_ = 0.0, v_ = 0.0;
  bool primed_ = false;
};

/// LuGre (B.3) driven by the position increments, normalised on the two branches of the static
/// model (ident::lugre_friction_position): with M, D the midpoint and half gap of the branches at
/// (q, qd), the bristle state s = sigma0 z / |D| in [-1, 1] follows
///   ds/dx = (sgn(dx) - s) / delta,  delta = |D| / sigma0,
/// solved exactly over each sample's position increment dq (delta averaged over its two ends):
///   s <- sgn(dq) + (s - sgn(dq)) exp(-|dq| / delta),
/// and tau_f = M + D s + sigma1 z',  z' = delta (s - s_prev) / h (backward difference: causal).
/// In steady sliding (s = +-1) it is (B.4) of the direction. The first sample sets s = s0 (reset();
/// 0 = relaxed) with z' = 0. Non-finite q or qd: returns 0 and keeps the state. A step h that is not
/// finite and > 0 is replaced by the nominal step; with neither, z' = 0.
class PositionLugre {
 public:
  PositionLugre() noexcept = default;
  /// sigma0 [N m/rad] > 0 (else the model is the static one: s = sgn of the last motion),
  /// sigma1 [N m s/rad] >= 0, nominal_step [s].
  PositionLugre(const FrictionModel& model, double sigma0, double sigma1, double nominal_step) noexcept
      : model_(model),
        sigma0_(std::isfinite(sigma0) && sigma0 > 0 ? sigma0 : 0.0),
        sigma1_(std::isfinite(sigma1) && sigma1 > 0 ? sigma1 : 0.0),
        h0_(std::isfinite(nominal_step) && nominal_step > 0 ? nominal_step : 0.0) {}

  double step(double q, double qd, double h) noexcept {
    if (!std::isfinite(q) || !std::isfinite(qd)) return 0.0;
    double M = 0, D = 0;
    detail::branch_mid_gap(model_, q, qd, M, D);
    const double delta = sigma0_ > 0 ? detail::gap_floor(D) / sigma0_ : 0.0;
    double zdot = 0.0;
    if (!primed_) {
      primed_ = true;
    } else {
      const double dq = q - q_prev_, s_prev = s_;
      if (dq != 0) {
        const double sg = dq > 0 ? 1.0 : -1.0;
        const double d = 0.5 * (delta_prev_ + delta);
        s_ = d > 0 ? sg + (s_ - sg) * std::exp(-std::fabs(dq) / d) : sg;
      }
      const double hh = (std::isfinite(h) && h > 0) ? h : h0_;
      if (hh > 0) zdot = delta * (s_ - s_prev) / hh;
    }
    q_prev_ = q;
    delta_prev_ = delta;
    return M + D * s_ + sigma1_ * zdot;
  }
  double step(double q, double qd) noexcept { return step(q, qd, h0_); }
  /// The next sample primes again, from the bristle state s0 (clamped to [-1, 1]; NaN = 0).
  void reset(double s0 = 0.0) noexcept {
    s_ = std::isfinite(s0) ? (s0 > 1.0 ? 1.0 : (s0 < -1.0 ? -1.0 : s0)) : 0.0;
    primed_ = false;
  }
  double state() const noexcept { return s_; }
  double sigma0() const noexcept { return sigma0_; }
  double sigma1() const noexcept { return sigma1_; }

 private:
  FrictionModel model_;
  double sigma0_ = 0.0, sigma1_ = 0.0, h0_ = 0.0;
  double s_ = 0.0, q_prev_ = 0.0, delta_prev_ = 0.0;
  bool primed_ = false;
};

/// Which curve a FrictionCompensator evaluates.
enum class FrictionCurve : int {
  kFull = 0,        ///< (B.4) with the smoothing (B.7): friction_torque
  kSimplified = 1,  ///< (6.13): friction_torque_simplified (kappa, tau_c, qd_threshold only)
};

/// The runtime friction feed-forward of one joint: the curve at the velocity through the lag
/// (frictional memory), or at the velocity itself when T_L = 0 (the static or simplified model).
/// Non-finite q or qd: returns 0 (no feed-forward) and leaves the lag's state unchanged.
class FrictionCompensator {
 public:
  FrictionCompensator() noexcept = default;
  FrictionCompensator(const FrictionModel& model, double memory_time, double sample_time,
                      FrictionCurve curve = FrictionCurve::kFull) noexcept
      : model_(model), lag_(memory_time, sample_time), curve_(curve) {}
  /// LuGre driven by the position (PositionLugre) on the static model `model`.
  static FrictionCompensator lugre(const FrictionModel& model, double sigma0, double sigma1,
                                   double sample_time) noexcept {
    FrictionCompensator c(model, 0.0, sample_time);
    c.lugre_ = PositionLugre(model, sigma0, sigma1, sample_time);
    c.has_lugre_ = true;
    return c;
  }

  /// Friction torque [N m] after a step of h [s] (h <= 0 or non-finite: the sample time).
  double step(double q, double qd, double h) noexcept {
    if (!std::isfinite(q) || !std::isfinite(qd)) return 0.0;
    if (has_lugre_) return lugre_.step(q, qd, h);
    const double v = lag_.update(qd, h);
    return curve_ == FrictionCurve::kSimplified ? friction_torque_simplified(model_, v) : friction_torque(model_, q, v);
  }
  /// Friction torque [N m] after one sample time.
  double step(double q, double qd) noexcept { return step(q, qd, lag_.nominal_step()); }
  /// Back to the initial state (LuGre: relaxed bristles, or s0).
  void reset(double s0 = 0.0) noexcept {
    lag_.reset();
    lugre_.reset(s0);
  }
  bool has_lugre() const noexcept { return has_lugre_; }
  const PositionLugre& lugre_state() const noexcept { return lugre_; }

  const FrictionModel& model() const noexcept { return model_; }
  double memory_time() const noexcept { return lag_.time_constant(); }
  bool has_memory() const noexcept { return lag_.time_constant() > 0; }
  FrictionCurve curve() const noexcept { return curve_; }

 private:
  FrictionModel model_;
  VelocityLag lag_;
  FrictionCurve curve_ = FrictionCurve::kFull;
  PositionLugre lugre_;
  bool has_lugre_ = false;
};

}  // namespace teletune::control
