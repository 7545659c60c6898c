#include "teletune/sim/teleop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "controllers.hpp"
#include "teletune/control_io/factory.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/sim/scenario.hpp"
#include "teletune/control/passivity_observer.hpp"

namespace teletune::sim {

namespace tc = teletune::control;

const char* to_string(ControllerKind k) noexcept {
  switch (k) {
    case ControllerKind::kImpedance: return "impedance";
    case ControllerKind::kSmc: return "smc";
    case ControllerKind::kSta: return "sta";
    case ControllerKind::kSuboptimal: return "suboptimal";
    case ControllerKind::kPredictiveSmc: return "predictive_smc";
    case ControllerKind::kSmpc: return "smpc";
  }
  return "?";
}
bool controller_kind_from_string(const std::string& s, ControllerKind& k) noexcept {
  for (int i = 0; i <= 5; ++i)
    if (s == to_string(static_cast<ControllerKind>(i))) {
      k = static_cast<ControllerKind>(i);
      return true;
    }
  return false;
}
const char* to_string(tc::Switching s) noexcept {
  switch (s) {
    case tc::Switching::kSign: return "sign";
    case tc::Switching::kSaturation: return "saturation";
    case tc::Switching::kSigmoid: return "sigmoid";
  }
  return "?";
}
bool switching_from_string(const std::string& s, tc::Switching& k) noexcept {
  for (int i = 0; i <= 2; ++i)
    if (s == to_string(static_cast<tc::Switching>(i))) {
      k = static_cast<tc::Switching>(i);
      return true;
    }
  return false;
}
const char* to_string(ForceShape s) noexcept {
  switch (s) {
    case ForceShape::kConstant: return "constant";
    case ForceShape::kStep: return "step";
    case ForceShape::kSine: return "sine";
    case ForceShape::kSquare: return "square";
  }
  return "?";
}
bool force_shape_from_string(const std::string& s, ForceShape& k) noexcept {
  for (int i = 0; i <= 3; ++i)
    if (s == to_string(static_cast<ForceShape>(i))) {
      k = static_cast<ForceShape>(i);
      return true;
    }
  return false;
}
const char* to_string(AdaptationMode m) noexcept {
  switch (m) {
    case AdaptationMode::kFixed: return "fixed";
    case AdaptationMode::kTwoState: return "two_state";
    case AdaptationMode::kContinuous: return "continuous";
  }
  return "?";
}
bool adaptation_mode_from_string(const std::string& s, AdaptationMode& m) noexcept {
  for (int i = 0; i <= 2; ++i)
    if (s == to_string(static_cast<AdaptationMode>(i))) {
      m = static_cast<AdaptationMode>(i);
      return true;
    }
  return false;
}
const char* to_string(AdaptationObserver o) noexcept {
  switch (o) {
    case AdaptationObserver::kSlaveReceived: return "slave_received";
    case AdaptationObserver::kNonConservative: return "non_conservative";
  }
  return "?";
}
bool adaptation_observer_from_string(const std::string& s, AdaptationObserver& o) noexcept {
  for (AdaptationObserver v : {AdaptationObserver::kSlaveReceived, AdaptationObserver::kNonConservative})
    if (s == to_string(v)) {
      o = v;
      return true;
    }
  return false;
}
const char* to_string(Verdict v) noexcept {
  switch (v) {
    case Verdict::kStable: return "stable";
    case Verdict::kUnstable: return "unstable";
    case Verdict::kDrifted: return "drifted";
  }
  return "?";
}
const char* to_string(FrictionKind k) noexcept { return k == FrictionKind::kLinear ? "linear" : "rotary"; }
bool friction_kind_from_string(const std::string& s, FrictionKind& k) noexcept {
  for (FrictionKind v : {FrictionKind::kLinear, FrictionKind::kRotary})
    if (s == to_string(v)) {
      k = v;
      return true;
    }
  return false;
}

double friction_force(const FrictionSpec& f, double x, double xd) noexcept {
  if (!f.enabled) return 0.0;
  if (f.kind == FrictionKind::kLinear) return tc::friction_torque(f.model, x, xd);
  // x = r q, f = tau / r (power conserved: f x' = tau q')
  return tc::friction_torque(f.model, x / f.radius, xd / f.radius) / f.radius;
}

double wall_force(const WallSpec& w, double x, double xd) noexcept {
  if (!w.enabled || x < w.position) return 0.0;
  const double f = w.stiffness * (x - w.position) + w.damping * xd;  // (2.10)
  return w.unilateral ? std::max(f, 0.0) : f;
}

double operator_force(const OperatorSpec& o, double t) noexcept {
  double f = o.offset;
  switch (o.shape) {
    case ForceShape::kConstant: f += o.amplitude; break;
    case ForceShape::kStep: f += t >= o.start ? o.amplitude : 0.0; break;
    case ForceShape::kSine: f += t >= o.start ? o.amplitude * std::sin(o.frequency * (t - o.start)) : 0.0; break;
    case ForceShape::kSquare:
      if (t >= o.start) f += std::sin(o.frequency * (t - o.start)) >= 0.0 ? o.amplitude : -o.amplitude;
      break;
  }
  return f;
}

namespace {

void require(bool ok, const std::string& field, const char* what) {
  if (!ok) throw std::invalid_argument(field + " must be " + what);
}
bool fin(double x) { return std::isfinite(x); }

/// Largest |pole| of the actuator's transfer function [rad/s].
double actuator_pole_magnitude(const ActuatorSpec& a) {
  const auto& D = a.denominator;
  if (D.size() == 2) return std::fabs(D[1] / D[0]);
  if (D.size() == 4) {  // the largest root of the monic cubic: eigenvalues of its companion matrix
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    C(0, 1) = C(1, 2) = 1.0;
    C(2, 0) = -D[3] / D[0];
    C(2, 1) = -D[2] / D[0];
    C(2, 2) = -D[1] / D[0];
    return C.eigenvalues().cwiseAbs().maxCoeff();
  }
  const double a1 = D[1] / D[0], a0 = D[2] / D[0];
  const double disc = a1 * a1 - 4.0 * a0;
  if (disc < 0) return std::sqrt(std::fabs(a0));
  return 0.5 * (std::fabs(a1) + std::sqrt(disc));
}

/// Largest d f_f / d x' of a friction model in the plant [N s/m]: the smoothing slope (B.7)
/// inside +-qd_th and the branch slopes kappa - alpha (tau_s - tau_c) exp(-alpha |qd|) outside
/// (largest at |qd| = qd_th), over both sides, divided by r^2 for a rotary model.
double friction_slope(const FrictionSpec& f) {
  const auto& m = f.model;
  double b = 0.0;
  const double th = m.qd_threshold > 0 ? m.qd_threshold : 0.0;
  for (const tc::FrictionSide* sd : {&m.positive, &m.negative})
    b = std::max(b, std::fabs(sd->kappa) + sd->alpha * std::fabs(sd->tau_s - sd->tau_c));
  if (th > 0) {
    // the interpolation at q = 0 (the spring term cancels in the difference)
    const double tp = tc::friction_torque(m, 0.0, th), tn = tc::friction_torque(m, 0.0, -th);
    b = std::max(b, std::fabs(tp - tn) / (2.0 * th));
  } else if (m.positive.tau_c != m.negative.tau_c || m.positive.tau_s != m.negative.tau_s) {
    b = kInf;  // discontinuous at x' = 0: no explicit integrator resolves it
  }
  const double r = f.kind == FrictionKind::kRotary ? f.radius : 1.0;
  return b / (r * r);
}

void validate_device(const DeviceSpec& d, const std::string& who, double T, int substeps) {
  require(fin(d.m) && d.m > 0, who + ".m", "finite and > 0");
  require(fin(d.b) && d.b >= 0, who + ".b", "finite and >= 0");
  require(fin(d.x0) && fin(d.v0), who + ".x0/v0", "finite");
  const auto& c = d.controller;
  require(fin(c.estimate.m_hat) && c.estimate.m_hat > 0, who + ".controller.estimate.m", "finite and > 0");
  require(fin(c.estimate.b_hat) && c.estimate.b_hat >= 0, who + ".controller.estimate.b", "finite and >= 0");
  require(fin(c.target.mbar) && c.target.mbar > 0, who + ".controller.target.m", "finite and > 0");
  require(fin(c.target.bbar) && c.target.bbar >= 0, who + ".controller.target.b", "finite and >= 0");
  require(fin(c.target.kbar) && c.target.kbar >= 0, who + ".controller.target.k", "finite and >= 0");
  require(c.integral_limit >= 0, who + ".controller.integral_limit", ">= 0");
  require(c.law.delay_steps >= 0 && c.law.delay_steps <= 16, who + ".controller.delay_steps", "in 0..16");
  require(fin(d.actuator.delay) && d.actuator.delay >= 0, who + ".actuator.delay", "finite and >= 0");
  require(d.actuator.bandwidth > 0, who + ".actuator.bandwidth", "> 0");
  require(fin(d.actuator.gain), who + ".actuator.gain", "finite");
  require(d.actuator.force_limit > 0, who + ".actuator.force_limit", "> 0");
  require(d.force_sensor_bandwidth > 0, who + ".force_sensor_bandwidth", "> 0");
  for (double wc : {d.actuator.bandwidth, d.force_sensor_bandwidth})
    require(!std::isfinite(wc) || wc * T / substeps <= 2.0, who + " filter bandwidth",
            "at most 2 substeps/sample_time (RK4 stability of the filter state); use inf for no filter");
  const auto& a = d.actuator;
  if (a.has_transfer_function()) {
    const auto& D = a.denominator;
    const auto& N = a.numerator;
    require(D.size() >= 2 && D.size() <= 4, who + ".actuator.denominator", "of degree 1, 2 or 3 (2 to 4 coefficients)");
    require(!N.empty() && N.size() < D.size(), who + ".actuator.numerator",
            "non-empty and of lower degree than the denominator (a strictly proper filter)");
    for (double c : D) require(fin(c), who + ".actuator.denominator", "finite");
    for (double c : N) require(fin(c), who + ".actuator.numerator", "finite");
    require(D[0] != 0.0, who + ".actuator.denominator", "with a non-zero leading coefficient");
    // stable poles (Routh-Hurwitz): all monic coefficients > 0, and for degree 3 also a2 a1 > a0
    bool stable = true;
    for (std::size_t i = 1; i < D.size(); ++i) stable = stable && D[i] / D[0] > 0.0;
    if (D.size() == 4) stable = stable && (D[1] / D[0]) * (D[2] / D[0]) > D[3] / D[0];
    require(stable, who + ".actuator.denominator", "with its poles in the open left half-plane");
    const double pole = actuator_pole_magnitude(a);
    require(pole * T / substeps <= 2.0, who + ".actuator transfer function",
            "with its poles at most 2 substeps/sample_time in magnitude (RK4 stability of the filter states)");
  }
  const auto& f = d.friction;
  if (f.enabled) {
    if (const char* e = tc::friction_model_error(f.model)) require(false, who + ".friction.model (" + e + ")", "finite");
    if (f.kind == FrictionKind::kRotary)
      require(fin(f.radius) && f.radius > 0, who + ".friction.radius", "finite and > 0 for a rotary model");
    // The smoothing (B.7) makes the friction a steep viscous term near x' = 0: RK4 on the substep
    // grid is stable for b_f h / m <= 2 (real-axis stability limit 2.78).
    const double bf = friction_slope(f);
    require(bf * (T / substeps) / d.m <= 2.0, who + ".friction",
            "not stiffer than the integrator grid: largest friction slope b_f [N s/m] x sample_time/substeps / m "
            "must be <= 2 (raise substeps, or the model's qd_threshold)");
  }
}

}  // namespace

int min_substeps(const TeleopScenario& s) {
  // each check is rate x T / substeps <= 2 (filters: |pole|; friction: b_f / m)
  double rate = 0.0;
  auto device = [&](const DeviceSpec& d) {
    if (std::isfinite(d.actuator.bandwidth)) rate = std::max(rate, d.actuator.bandwidth);
    if (std::isfinite(d.force_sensor_bandwidth)) rate = std::max(rate, d.force_sensor_bandwidth);
    if (d.actuator.has_transfer_function() && d.actuator.denominator.size() >= 2 && d.actuator.denominator[0] != 0)
      rate = std::max(rate, actuator_pole_magnitude(d.actuator));
    if (d.friction.enabled && d.m > 0) rate = std::max(rate, friction_slope(d.friction) / d.m);
  };
  device(s.master);
  if (s.slave_enabled) device(s.slave);
  if (!std::isfinite(rate) || !(s.T > 0)) return 1000;
  return std::max(1, static_cast<int>(std::ceil(rate * s.T / 2.0 - 1e-12)));
}

void validate(const TeleopScenario& s) {
  if (s.runtime) {
    if (!s.runtime->tuning) throw std::invalid_argument("runtime: no tuning file");
    const std::string bad = runtime_mismatch(s);
    if (!bad.empty())
      throw std::invalid_argument(bad + ": differs from the tuning file " + s.runtime->file +
                                  " the controllers are built from (change the tuning and apply it again)");
  }
  require(fin(s.duration) && s.duration > 0, "duration", "finite and > 0");
  require(fin(s.T) && s.T > 0 && s.T <= s.duration, "sample_time", "finite, > 0 and <= duration");
  require(s.substeps >= 1 && s.substeps <= 1000, "substeps", "in 1..1000");
  require(s.duration / s.T <= 5e7, "duration/sample_time", "at most 5e7 samples");
  validate_device(s.master, "master", s.T, s.substeps);
  if (s.slave_enabled) validate_device(s.slave, "slave", s.T, s.substeps);
  require(fin(s.channel.delay) && s.channel.delay >= 0, "channel.delay", "finite and >= 0");
  require(fin(s.channel.delay_amplitude) && s.channel.delay_amplitude >= 0, "channel.delay_amplitude",
          "finite and >= 0");
  require(fin(s.channel.delay_frequency) && s.channel.delay_frequency >= 0, "channel.delay_frequency",
          "finite and >= 0");
  require(fin(s.channel.kp) && fin(s.channel.kf), "channel.kp/kf", "finite");
  if (s.wall.enabled)
    require(fin(s.wall.position) && fin(s.wall.stiffness) && s.wall.stiffness >= 0 && fin(s.wall.damping) &&
                s.wall.damping >= 0,
            "wall", "finite with stiffness, damping >= 0");
  require(fin(s.op.amplitude) && fin(s.op.offset) && fin(s.op.frequency) && fin(s.op.start), "operator",
          "finite");
  require(s.op.mh >= 0 && s.op.bh >= 0 && s.op.kh >= 0 && fin(s.op.mh + s.op.bh + s.op.kh), "operator.impedance",
          "finite and >= 0");
  if (s.adaptation.mode != AdaptationMode::kFixed) {
    require(s.slave_enabled, "adaptation", "used with the slave enabled");
    require(fin(s.adaptation.trend_tau) && s.adaptation.trend_tau > 0, "adaptation.trend_tau", "finite and > 0");
    require(fin(s.adaptation.contact_release_time) && s.adaptation.contact_release_time >= 0,
            "adaptation.contact_release_time", "finite and >= 0");
    if (s.adaptation.mode == AdaptationMode::kContinuous)
      require(s.slave.controller.kind == ControllerKind::kImpedance, "adaptation.mode continuous",
              "used with the slave controller 'impedance' (a sliding controller would restart its surface at "
              "every sample)");
  }
  require(s.verdict.position_bound > 0 && s.verdict.velocity_bound > 0 && s.verdict.force_bound > 0, "verdict bounds",
          "> 0");
  // the runtime controllers check their own gains (K >= 0, phi > 0, alpha* in (0, 1), ...): build them once
  tc::MasterImpedanceConfig mp;
  mp.estimate = s.master.controller.estimate;
  mp.target = s.master.controller.target;
  mp.kf = s.channel.kf;
  detail::make_controller<tc::MasterDevice>(s.master.controller, mp, s.T);
  if (s.slave_enabled) {
    tc::SlaveImpedanceConfig sp;
    sp.estimate = s.slave.controller.estimate;
    sp.target = s.slave.controller.target;
    sp.master_target = s.master.controller.target;
    sp.kp = s.channel.kp;
    sp.kf = s.channel.kf;
    detail::make_controller<tc::SlaveDevice>(s.slave.controller, sp, s.T);
    if (s.adaptation.mode == AdaptationMode::kTwoState) {
      tc::TwoStateImpedanceConfig c = s.adaptation.two_state;
      c.T = s.T;
      tc::TwoStateImpedance check(c);
    } else if (s.adaptation.mode == AdaptationMode::kContinuous) {
      tc::ContinuousAdaptationConfig c = s.adaptation.continuous;
      c.T = s.T;
      tc::ContinuousImpedanceAdaptation check(c);
    }
  }
  require(fin(s.verdict.window) && s.verdict.window > 0, "verdict.window", "finite and > 0");
  require(s.verdict.oscillation_amplitude > 0, "verdict.oscillation_amplitude", "> 0");
  require(s.verdict.min_reversals >= 1, "verdict.min_reversals", ">= 1");
  require(fin(s.verdict.oscillation_window) && s.verdict.oscillation_window > 0, "verdict.oscillation_window",
          "finite and > 0");
  require(s.verdict.force_oscillation_amplitude > 0, "verdict.force_oscillation_amplitude", "> 0");
  require(s.verdict.drift_velocity > 0, "verdict.drift_velocity", "> 0");
}

namespace {

// Continuous state of the world. UM1..UM3 (US1..US3) are the master's (slave's) actuator filter
// states; FW the work of the slave's plant friction.
enum : int { XM, VM, XS, VS, UM1, UM2, US1, US2, EH, EE, XI, VI, FE, FW, UM3, US3, kStates };
using State = std::array<double, kStates>;

struct Inputs {  // held over one integrator substep
  double cmd_m = 0, cmd_s = 0;  // actuator commands after delay and clipping
  double fe_d = 0;              // held f_e^d of the master (drives the ideal model)
};

/// An actuator filter of order 0..3 in controllable canonical form:
///   order 3: z1' = z2, z2' = z3, z3' = -a0 z1 - a1 z2 - a2 z3 + u, y = c0 z1 + c1 z2 + c2 z3
///            (N/D = (c2 s^2 + c1 s + c0)/(s^3 + a2 s^2 + a1 s + a0))
///   order 2: z1' = z2, z2' = -a0 z1 - a1 z2 + u, y = c0 z1 + c1 z2  (N/D = (c1 s + c0)/(s^2 + a1 s + a0))
///   order 1: z1' = a0 (k u - z1), y = z1                              (N/D = k a0/(s + a0))
///   order 0: y = d u (no filter: the gain alone)
struct Filter {
  int order = 0;
  double a0 = 0, a1 = 0, a2 = 0, c0 = 0, c1 = 0, c2 = 0, d = 1;
  static Filter of(const ActuatorSpec& a) {
    Filter f;
    if (a.has_transfer_function()) {
      const auto& D = a.denominator;
      const double lead = D[0];
      f.order = static_cast<int>(D.size()) - 1;
      std::array<double, 3> n{0.0, 0.0, 0.0};  // coefficients of s^0, s^1, s^2
      for (std::size_t i = 0; i < a.numerator.size(); ++i) n[a.numerator.size() - 1 - i] = a.numerator[i] / lead;
      f.a0 = D.back() / lead;
      f.a1 = f.order >= 2 ? D[D.size() - 2] / lead : 0.0;
      f.a2 = f.order == 3 ? D[1] / lead : 0.0;
      f.c0 = f.order >= 2 ? n[0] : n[0] / f.a0;  // order 1: k = DC gain
      f.c1 = n[1];
      f.c2 = n[2];
      f.d = 0.0;
    } else if (std::isfinite(a.bandwidth)) {  // gain / (1 + s / w_c)
      f.order = 1;
      f.a0 = a.bandwidth;
      f.c0 = a.gain;
      f.d = 0.0;
    } else {
      f.d = a.gain;
    }
    return f;
  }
  // output from the states (order >= 1: strictly proper, no feedthrough)
  double output(double z1, double z2, double z3) const {
    return order == 0 ? 0.0 : order == 1 ? z1 : order == 2 ? c0 * z1 + c1 * z2 : c0 * z1 + c1 * z2 + c2 * z3;
  }
  double applied(double z1, double z2, double z3, double u) const { return order == 0 ? d * u : output(z1, z2, z3); }
  void deriv(double z1, double z2, double z3, double u, double& dz1, double& dz2, double& dz3) const {
    dz3 = 0.0;
    if (order == 3) {
      dz1 = z2;
      dz2 = z3;
      dz3 = -a0 * z1 - a1 * z2 - a2 * z3 + u;
    } else if (order == 2) {
      dz1 = z2;
      dz2 = -a0 * z1 - a1 * z2 + u;
    } else if (order == 1) {
      dz1 = a0 * (c0 * u - z1);
      dz2 = 0.0;
    } else {
      dz1 = dz2 = 0.0;
    }
  }
};

struct World {
  const TeleopScenario& s;
  Filter fm, fs;  // actuator filters
  double wf;      // force sensor pole (inf = none)
  // Master acceleration at the measurement instant: the actuator force of a filter state (a
  // filter-less actuator's new command is not applied yet: 0).
  double acc_master(const State& x, double t, double& fh) const {
    return acc_master_u(x, t, fh, fm.output(x[UM1], x[UM2], x[UM3]));
  }
  double acc_master_u(const State& x, double t, double& fh, double um) const {
    const OperatorSpec& o = s.op;
    const double Fd = operator_force(o, t);
    const double spring = o.kh * (x[XM] - s.master.x0);
    const double ffr = friction_force(s.master.friction, x[XM], x[VM]);
    const double a = (um + Fd - (s.master.b + o.bh) * x[VM] - spring - ffr) / (s.master.m + o.mh);
    fh = Fd - o.mh * a - o.bh * x[VM] - spring;  // (2.12)
    return a;
  }
  void deriv(const State& x, double t, const Inputs& in, State& dx) const {
    const double um = fm.applied(x[UM1], x[UM2], x[UM3], in.cmd_m);
    const double us = fs.applied(x[US1], x[US2], x[US3], in.cmd_s);
    double fh = 0;
    const double am = acc_master_u(x, t, fh, um);
    dx[XM] = x[VM];
    dx[VM] = am;
    dx[EH] = fh * x[VM];
    fm.deriv(x[UM1], x[UM2], x[UM3], in.cmd_m, dx[UM1], dx[UM2], dx[UM3]);
    if (s.slave_enabled) {
      const double fe = wall_force(s.wall, x[XS], x[VS]);
      const double ffr = friction_force(s.slave.friction, x[XS], x[VS]);
      dx[XS] = x[VS];
      dx[VS] = (us - fe - s.slave.b * x[VS] - ffr) / s.slave.m;
      dx[EE] = fe * x[VS];
      dx[FW] = ffr * x[VS];
      fs.deriv(x[US1], x[US2], x[US3], in.cmd_s, dx[US1], dx[US2], dx[US3]);
      dx[FE] = std::isfinite(wf) ? wf * (fe - x[FE]) : 0.0;
    } else {
      dx[XS] = dx[VS] = dx[EE] = dx[FW] = dx[US1] = dx[US2] = dx[US3] = dx[FE] = 0.0;
    }
    // ideal master impedance driven by the same operator force and held f_e^d
    const auto& tm = s.master.controller.target;
    dx[XI] = x[VI];
    dx[VI] = (fh - s.channel.kf * in.fe_d - tm.bbar * x[VI] - tm.kbar * x[XI]) / tm.mbar;
  }
  void rk4(State& x, double t, double h, const Inputs& in) const {
    State k1, k2, k3, k4, y;
    deriv(x, t, in, k1);
    for (int i = 0; i < kStates; ++i) y[i] = x[i] + 0.5 * h * k1[i];
    deriv(y, t + 0.5 * h, in, k2);
    for (int i = 0; i < kStates; ++i) y[i] = x[i] + 0.5 * h * k2[i];
    deriv(y, t + 0.5 * h, in, k3);
    for (int i = 0; i < kStates; ++i) y[i] = x[i] + h * k3[i];
    deriv(y, t + h, in, k4);
    for (int i = 0; i < kStates; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
};

struct ForwardPacket {
  double xm, vm, fh, fe_d;
};

double channel_delay(const ChannelSpec& c, double t) {
  const double d = c.delay + c.delay_amplitude * std::sin(2.0 * std::numbers::pi * c.delay_frequency * t);
  return std::max(d, 0.0);
}
// Index of the last packet sent at or before t - d (sent at k T); -1 before the first.
long packet_index(double t, double d, double T, long k) {
  const double r = (t - d) / T;
  long j = static_cast<long>(std::floor(r + 1e-9));
  return std::min(j, k);
}

double rms(const std::vector<double>& a, std::size_t i0, std::size_t i1) {
  if (i1 <= i0) return 0.0;
  double s = 0;
  for (std::size_t i = i0; i < i1; ++i) s += a[i] * a[i];
  return std::sqrt(s / static_cast<double>(i1 - i0));
}
double stddev(const std::vector<double>& a, std::size_t i0, std::size_t i1) {
  if (i1 <= i0 + 1) return 0.0;
  double m = 0;
  for (std::size_t i = i0; i < i1; ++i) m += a[i];
  m /= static_cast<double>(i1 - i0);
  double s = 0;
  for (std::size_t i = i0; i < i1; ++i) s += (a[i] - m) * (a[i] - m);
  return std::sqrt(s / static_cast<double>(i1 - i0 - 1));
}
double peak_to_peak(const std::vector<double>& a, std::size_t i0, std::size_t i1) {
  if (i1 <= i0) return 0.0;
  const auto [lo, hi] = std::minmax_element(a.begin() + static_cast<long>(i0), a.begin() + static_cast<long>(i1));
  return *hi - *lo;
}

std::string fmt_g12(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}
std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// Std of a set of values (population form of stddev over the collected differences).
double stddev_of(const std::vector<double>& d) {
  if (d.size() < 2) return 0.0;
  double m = 0;
  for (double v : d) m += v;
  m /= static_cast<double>(d.size());
  double q = 0;
  for (double v : d) q += (v - m) * (v - m);
  return std::sqrt(q / static_cast<double>(d.size() - 1));
}

/// TeleopMetrics::contact_force_step_std and wall_force_step_std: differences between
/// consecutive samples of a settled contact. A contact episode runs from a sample with a positive
/// wall force to the last such sample before a gap of kContactSettle without one (so a contact
/// that chatters, losing the wall every other sample, is one episode); it is settled from
/// kContactSettle after its start.
void contact_step_stds(const Trace& tr, double& measured, double& wall) {
  measured = wall = 0.0;
  if (!tr.has("fe_wall")) return;
  const auto& t = tr["t"];
  const auto& fw = tr["fe_wall"];
  const auto& fe = tr["fe"];
  const std::size_t n = fw.size();
  std::vector<double> dm, dw;
  std::size_t i = 0;
  while (i < n) {
    while (i < n && !(fw[i] > 0.0)) ++i;
    if (i >= n) break;
    const std::size_t start = i;
    std::size_t end = i;  // last sample in contact of this episode
    for (std::size_t j = i + 1; j < n; ++j) {
      if (t[j] - t[end] >= kContactSettle) break;
      if (fw[j] > 0.0) end = j;
    }
    for (std::size_t k = start + 1; k <= end; ++k)
      if (t[k - 1] - t[start] >= kContactSettle - 1e-12) {
        dm.push_back(fe[k] - fe[k - 1]);
        dw.push_back(fw[k] - fw[k - 1]);
      }
    i = end + 1;
  }
  measured = stddev_of(dm);
  wall = stddev_of(dw);
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

namespace {
/// One window [ws, ws + window] of detect_oscillation(): reversal times, swings and the
/// per-quarter test.
struct WindowStats {
  bool sustained = false;
  std::vector<double> swings;   ///< > threshold each
  std::vector<double> gaps;     ///< time between consecutive reversals [s]
  int reversals = 0;
};
WindowStats analyse_window(const std::vector<double>& t, const std::vector<double>& y, std::size_t i0, std::size_t i1,
                           double ws, double window, double threshold) {
  WindowStats w;
  if (i1 < i0 + 8) return w;
  // linear detrend (least squares over the window)
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double cnt = static_cast<double>(i1 - i0);
  for (std::size_t i = i0; i < i1; ++i) {
    const double tc = t[i] - ws;
    st += tc;
    sy += y[i];
    stt += tc * tc;
    sty += tc * y[i];
  }
  const double den = cnt * stt - st * st;
  const double slope = den != 0 ? (cnt * sty - st * sy) / den : 0.0;
  const double icpt = (sy - slope * st) / cnt;
  std::vector<double> r(i1 - i0);
  for (std::size_t i = i0; i < i1; ++i) {
    r[i - i0] = y[i] - (icpt + slope * (t[i] - ws));
    if (!std::isfinite(r[i - i0])) return w;
  }
  // reversals with hysteresis `threshold`: a reversal is an extremum the signal then leaves by
  // more than the threshold; its swing is the distance from the previous extremum (> threshold)
  std::vector<std::size_t> rev_i;
  int dir = 0;
  double ext = r[0], hi = r[0], lo = r[0], last = r[0];
  std::size_t ext_i = 0;
  for (std::size_t j = 0; j < r.size(); ++j) {
    const double v = r[j];
    if (dir == 0) {
      if (v > hi) hi = v;
      if (v < lo) lo = v;
      if (hi - v > threshold) {
        dir = -1;
        last = hi;
        ext = v;
        ext_i = j;
      } else if (v - lo > threshold) {
        dir = 1;
        last = lo;
        ext = v;
        ext_i = j;
      }
    } else if ((dir > 0 && v > ext) || (dir < 0 && v < ext)) {
      ext = v;
      ext_i = j;
    } else if (std::fabs(ext - v) > threshold) {
      rev_i.push_back(ext_i);
      w.swings.push_back(std::fabs(ext - last));
      last = ext;
      dir = -dir;
      ext = v;
      ext_i = j;
    }
  }
  w.reversals = static_cast<int>(rev_i.size());
  for (std::size_t k = 1; k < rev_i.size(); ++k) w.gaps.push_back(t[i0 + rev_i[k]] - t[i0 + rev_i[k - 1]]);
  // at least two reversals in every quarter, the last quarter's median swing at least half the
  // first's (a decaying ring after an impact is not sustained)
  const double step = 0.25 * window;
  std::array<int, 4> per{0, 0, 0, 0};
  std::array<std::vector<double>, 4> sw;
  for (std::size_t k = 0; k < rev_i.size(); ++k) {
    const int q = std::clamp(static_cast<int>(std::floor((t[i0 + rev_i[k]] - ws) / step)), 0, 3);
    ++per[static_cast<std::size_t>(q)];
    sw[static_cast<std::size_t>(q)].push_back(w.swings[k]);
  }
  w.sustained = *std::min_element(per.begin(), per.end()) >= 2 && median_of(sw[3]) >= 0.5 * median_of(sw[0]);
  return w;
}
}  // namespace

bool detect_oscillation(const std::vector<double>& t, const std::vector<double>& y, double threshold, double window,
                        Oscillation& out) {
  const std::size_t n = std::min(t.size(), y.size());
  if (n < 16 || !(window > 0) || !(threshold > 0)) return false;
  const double step = 0.25 * window;
  auto index_at = [&](double tt, std::size_t from) {
    while (from < n && t[from] < tt - 1e-9 * window) ++from;
    return from;
  };
  // two adjacent windows [ws, ws + W], [ws + W, ws + 2 W], sliding by W / 4: both sustained, the
  // second's median swing at least half the first's (a bounce sequence that dies out within one
  // window after an impact is not sustained)
  std::size_t i0 = 0;
  for (double ws = t[0]; ws + 2.0 * window <= t[n - 1] + 1e-9 * window; ws += step) {
    i0 = index_at(ws, i0);
    const std::size_t im = index_at(ws + window, i0), i1 = index_at(ws + 2.0 * window, im);
    const WindowStats a = analyse_window(t, y, i0, im, ws, window, threshold);
    if (!a.sustained) continue;
    const WindowStats b = analyse_window(t, y, im, std::min(n, i1 + 1), ws + window, window, threshold);
    if (!b.sustained || median_of(b.swings) < 0.5 * median_of(a.swings)) continue;
    std::vector<double> swings = a.swings, gaps = a.gaps;
    swings.insert(swings.end(), b.swings.begin(), b.swings.end());
    gaps.insert(gaps.end(), b.gaps.begin(), b.gaps.end());
    // frequency from the median time between reversals (half a period)
    const double half_period = median_of(gaps);
    // (rounded to 12 digits: gaps are differences of k T, so 1/(2 T) would carry float noise)
    out.frequency = half_period > 0 ? std::stod(fmt_g12(0.5 / half_period)) : 0.0;
    out.amplitude = 0.5 * median_of(swings);
    out.threshold = threshold;
    out.start = ws;
    out.reversals = a.reversals + b.reversals;
    return true;
  }
  return false;
}

void apply_verdict(const VerdictSpec& v, const Trace& tr, bool slave, double duration, Verdict& out,
                   std::string& reason, double& when, Oscillation* osc) {
  const auto& t = tr["t"];
  const std::size_t n = t.size();
  if (n < 8) return;
  // sustained oscillation at any frequency up to Nyquist, anywhere in the run
  {
    struct Sig {
      const char* name;
      double threshold;
      const char* unit;
    };
    const Sig sigs[] = {{"fe_wall", v.force_oscillation_amplitude, "N"},
                        {"fe", v.force_oscillation_amplitude, "N"},
                        {"xs", v.oscillation_amplitude, "m"},
                        {"xm", v.oscillation_amplitude, "m"}};
    const double ow = std::min(v.oscillation_window, 0.125 * duration);
    for (const Sig& g : sigs) {
      const bool slave_sig = std::string(g.name) != "xm";
      if ((slave_sig && !slave) || !tr.has(g.name)) continue;
      Oscillation o;
      if (!detect_oscillation(t, tr[g.name], g.threshold, ow, o)) continue;
      o.signal = g.name;
      if (osc) *osc = o;
      out = Verdict::kUnstable;
      char buf[300];
      std::snprintf(buf, sizeof buf,
                    "%s oscillates from t = %.4g s: sustained oscillation at %.4g Hz, amplitude %.3g %s (peak-to-peak "
                    "threshold %.3g %s; %d reversals in %.3g s, not decaying)",
                    g.name, o.start, o.frequency, o.amplitude, g.unit, g.threshold, g.unit, o.reversals, 2.0 * ow);
      reason = buf;
      when = o.start;
      return;
    }
  }
  const double window = std::min(v.window, 0.25 * duration);
  std::size_t i0 = n;
  while (i0 > 0 && t[i0 - 1] >= t[n - 1] - window) --i0;
  const std::size_t im = (i0 + n) / 2;
  for (const char* name : {"xm", "xs"}) {
    if (std::string(name) == "xs" && !slave) continue;
    const auto& x = tr[name];
    // least-squares line over the window
    double st = 0, sx = 0, stt = 0, stx = 0;
    const double cnt = static_cast<double>(n - i0);
    for (std::size_t i = i0; i < n; ++i) {
      st += t[i];
      sx += x[i];
      stt += t[i] * t[i];
      stx += t[i] * x[i];
    }
    const double den = cnt * stt - st * st;
    const double slope = den != 0 ? (cnt * stx - st * sx) / den : 0.0;
    const double icpt = (sx - slope * st) / cnt;
    std::vector<double> r(n - i0);
    for (std::size_t i = i0; i < n; ++i) r[i - i0] = x[i] - (icpt + slope * t[i]);
    const double pp = peak_to_peak(r, 0, r.size());
    const double pp1 = peak_to_peak(r, 0, im - i0), pp2 = peak_to_peak(r, im - i0, r.size());
    // Reversals of the detrended position with hysteresis h = oscillation_amplitude / 2: only
    // swings larger than h count, so a slow curved motion with a small ripple (chattering of the
    // force, sensor noise) is not taken for a sustained oscillation.
    const double h = 0.5 * v.oscillation_amplitude;
    int reversals = 0, dir = 0;
    double ext = r.front(), hi = r.front(), lo = r.front();
    for (const double xr : r) {
      if (dir == 0) {
        hi = std::max(hi, xr);
        lo = std::min(lo, xr);
        if (hi - xr > h) { dir = -1; ext = xr; }
        else if (xr - lo > h) { dir = 1; ext = xr; }
      } else if (dir > 0) {
        if (xr > ext) ext = xr;
        else if (ext - xr > h) { ++reversals; dir = -1; ext = xr; }
      } else {
        if (xr < ext) ext = xr;
        else if (xr - ext > h) { ++reversals; dir = 1; ext = xr; }
      }
    }
    if (pp > v.oscillation_amplitude && reversals >= v.min_reversals && pp2 >= 0.5 * pp1) {
      out = Verdict::kUnstable;
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "%s keeps oscillating over the last %.3g s: detrended peak-to-peak %.3g m > %.3g m, %d "
                    "reversals of swings > %.3g m, not decaying",
                    name, window, pp, v.oscillation_amplitude, reversals, h);
      reason = buf;
      when = t[i0];
      return;
    }
  }
}

namespace {
// The runtime factory's options of a scenario with a tuning file: the run's adaptation mode and
// observer settings (the profiles and thresholds come from the file).
tuning_file::FactoryOptions factory_options(const TeleopScenario& s) {
  tuning_file::FactoryOptions o;
  o.slave_profile = s.runtime->profile == 'H' ? tuning_file::SlaveProfileChoice::kH : tuning_file::SlaveProfileChoice::kL;
  o.energy_trend_tau = s.adaptation.trend_tau;
  o.scheduler_mode = s.adaptation.mode;
  o.scheduler_observer = s.adaptation.observer;
  o.contact_force = s.adaptation.contact_force;
  o.contact_release_time = s.adaptation.contact_release_time;
  return o;
}
}  // namespace

TeleopResult simulate_teleop(const TeleopScenario& s) {
  validate(s);
  TeleopResult res;
  const double T = s.T;
  const long N = static_cast<long>(std::floor(s.duration / T + 1e-9));
  const int sub = s.substeps;
  const double h = T / sub;
  const ChannelSpec& ch = s.channel;

  // controllers
  tc::MasterImpedanceConfig mp;
  mp.estimate = s.master.controller.estimate;
  mp.target = s.master.controller.target;
  mp.kf = ch.kf;
  tc::SlaveImpedanceConfig sp;
  sp.estimate = s.slave.controller.estimate;
  sp.target = s.slave.controller.target;
  sp.master_target = s.master.controller.target;
  sp.kp = ch.kp;
  sp.kf = ch.kf;
  const VariableImpedanceSpec& va = s.adaptation;
  const bool adaptive = va.mode != AdaptationMode::kFixed;
  // With a tuning file (apply_tuning), the runtime factory builds what a robot loading the file
  // runs: each configured device's DeviceSmc (with its velocity differentiator) and the slave's
  // ImpedanceScheduler. A device the file's "smc" section leaves out keeps the scenario's
  // controller with the file's impedance.
  std::optional<tuning_file::Controllers> rt;
  if (s.runtime) rt = tuning_file::build_controllers(*s.runtime->tuning, s.runtime->file, factory_options(s));
  detail::ControllerPtr<tc::MasterDevice> master;
  if (rt && rt->master) {
    res.runtime_notes.push_back(fmt::format("master: the tuning file's smc.master, built by the runtime factory "
                                            "(DeviceSmc, {}{}{})",
                                            tuning_file::to_string(rt->master->law()),
                                            rt->master->predictive() ? ", predictive" : "",
                                            rt->master_velocity ? ", Levant velocity from the position" : ""));
    master = detail::make_runtime_controller<tc::MasterDevice>(std::move(*rt->master), std::move(rt->master_velocity));
  } else {
    if (rt)
      res.runtime_notes.push_back(fmt::format("master: no smc.master in the tuning file: the scenario's {} controller "
                                              "with the file's impedance",
                                              to_string(s.master.controller.kind)));
    master = detail::make_controller<tc::MasterDevice>(s.master.controller, mp, T);
  }
  // The slave site's runtime impedance scheduler (lib/control), exactly as on the robot: the
  // passivity observer on the slave's own signals and the delayed master packet, contact
  // detection, two-state / continuous adaptation, and the retarget of the running controller
  // (ImpedanceScheduler's header lists this mapping field by field).
  std::optional<tc::ImpedanceScheduler> scheduler;
  if (s.slave_enabled) {
    if (rt) {
      scheduler = std::move(rt->scheduler);
    } else {
      tc::ImpedanceSchedulerConfig scfg;
      scfg.T = T;
      scfg.mode = va.mode;
      scfg.observer = va.observer;
      scfg.two_state = va.two_state;
      scfg.continuous = va.continuous;
      scfg.fixed = {sp.target.mbar, sp.target.bbar, sp.target.kbar};
      scfg.trend_tau = va.trend_tau;
      scfg.contact_force = va.contact_force;
      scfg.contact_release_time = va.contact_release_time;
      scfg.master_target = s.master.controller.target;
      scfg.kp = ch.kp;
      scheduler.emplace(scfg);
    }
    sp.target = scheduler->target();  // the initial profile (H when adaptive)
  }
  detail::ControllerPtr<tc::SlaveDevice> slave;
  if (s.slave_enabled) {
    if (rt && rt->slave) {
      res.runtime_notes.push_back(fmt::format("slave: the tuning file's smc.slave, built by the runtime factory "
                                              "(DeviceSmc, {}{}{}), scheduled by its ImpedanceScheduler ({})",
                                              tuning_file::to_string(rt->slave->law()),
                                              rt->slave->predictive() ? ", predictive" : "",
                                              rt->slave_velocity ? ", Levant velocity from the position" : "",
                                              to_string(va.mode)));
      slave = detail::make_runtime_controller<tc::SlaveDevice>(std::move(*rt->slave), std::move(rt->slave_velocity));
    } else {
      if (rt)
        res.runtime_notes.push_back(fmt::format("slave: no smc.slave in the tuning file: the scenario's {} controller "
                                                "with the file's profiles, scheduled by the runtime factory's "
                                                "ImpedanceScheduler ({})",
                                                to_string(s.slave.controller.kind), to_string(va.mode)));
      slave = detail::make_controller<tc::SlaveDevice>(s.slave.controller, sp, T);
    }
  }

  World w{s, Filter::of(s.master.actuator), Filter::of(s.slave.actuator), s.slave.force_sensor_bandwidth};
  State x{};
  x[XM] = s.master.x0;
  x[VM] = s.master.v0;
  x[XS] = s.slave.x0;
  x[VS] = s.slave.v0;
  x[XI] = s.master.x0;
  x[VI] = s.master.v0;

  std::vector<ForwardPacket> fwd(static_cast<std::size_t>(N));
  std::vector<double> back(static_cast<std::size_t>(N)), cmd_m(static_cast<std::size_t>(N)),
      cmd_s(static_cast<std::size_t>(N));
  const ForwardPacket fwd0{s.master.x0, s.master.v0, 0.0, 0.0};

  Trace& tr = res.trace;
  const char* cols[] = {"t",  "xm",      "vm",      "xs",      "vs",    "xm_d",  "fh",    "fe",    "fm",     "fs",
                        "v_m", "sigma_m", "sigma_s", "x_ideal", "E_h",   "E_e",   "E_net", "E_obs", "trend", "profile",
                        "am", "fe_wall", "ff_m", "ff_s", "um", "us"};
  for (const char* c : cols) tr.add(c);
  for (auto& c : tr.columns) c.reserve(static_cast<std::size_t>(N));
  auto col = [&](int i) -> std::vector<double>& { return tr.columns[static_cast<std::size_t>(i)]; };

  TeleopMetrics& m = res.metrics;
  bool in_contact = false, impacted = false, diverged = false;
  double contact_since = 0.0, lost_at = 0.0, max_gap = 0.0;
  std::vector<std::pair<double, double>> contacts;  // intervals
  const VerdictSpec& vb = s.verdict;
  double held_fe_d = 0.0;
  double profile_val = 0.0;
  double drift_time = kInf, max_v_drift = 0.0;
  std::string drift_what;

  for (long k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * T;
    // --- measurements at t_k
    double fh = 0.0;
    w.acc_master(x, t, fh);  // f_h is algebraic in the state (hand mass)
    const double fe_true = s.slave_enabled ? wall_force(s.wall, x[XS], x[VS]) : 0.0;
    const double fe = std::isfinite(w.wf) ? x[FE] : fe_true;  // as measured
    const double d = channel_delay(ch, t);
    const long jb = packet_index(t, d, T, k);
    // slave -> master
    back[static_cast<std::size_t>(k)] = fe;
    const double fe_d = jb >= 0 ? back[static_cast<std::size_t>(jb)] : 0.0;
    held_fe_d = fe_d;
    const double vm_meas = master->measure_velocity(x[XM], x[VM]);  // x' or the differentiator's estimate
    master->step({x[XM], vm_meas, fh, fe_d});
    fwd[static_cast<std::size_t>(k)] = {x[XM], vm_meas, fh, fe_d};
    // master -> slave
    const ForwardPacket& pk = jb >= 0 ? fwd[static_cast<std::size_t>(jb)] : fwd0;
    double fs = 0.0, sig_s = 0.0, trend = 0.0, E_obs = 0.0;
    if (s.slave_enabled) {
      // what the slave site has: its own state and force, the delayed master packet
      const double vs_meas = slave->measure_velocity(x[XS], x[VS]);
      const tc::SlaveSignals ss{x[XS], vs_meas, pk.xm, pk.vm, pk.fh, fe, pk.fe_d};
      scheduler->step(ss);
      if (adaptive && scheduler->target_changed()) slave->retarget(scheduler->target());
      trend = scheduler->trend();
      E_obs = scheduler->energy();
      profile_val = scheduler->profile_indicator();
      slave->step(ss);
      fs = slave->f;
      sig_s = slave->sigma;
    }
    const double lim_m = s.master.actuator.force_limit, lim_s = s.slave.actuator.force_limit;
    cmd_m[static_cast<std::size_t>(k)] = std::clamp(master->f, -lim_m, lim_m);
    cmd_s[static_cast<std::size_t>(k)] = std::clamp(fs, -lim_s, lim_s);

    // --- trace
    col(0).push_back(t);
    col(1).push_back(x[XM]);
    col(2).push_back(x[VM]);
    col(3).push_back(x[XS]);
    col(4).push_back(x[VS]);
    col(5).push_back(pk.xm);
    col(6).push_back(fh);
    col(7).push_back(fe);
    col(8).push_back(master->f);
    col(9).push_back(fs);
    col(10).push_back(master->v);
    col(11).push_back(master->sigma);
    col(12).push_back(sig_s);
    col(13).push_back(x[XI]);
    col(14).push_back(x[EH]);
    col(15).push_back(x[EE]);
    col(16).push_back(x[EH] - x[EE]);
    col(17).push_back(E_obs);
    col(18).push_back(trend);
    col(19).push_back(profile_val);
    {  // plant acceleration right after the new command is applied
      Inputs in0;
      in0.cmd_m = s.master.actuator.delay > 0 ? 0.0 : cmd_m[static_cast<std::size_t>(k)];
      in0.cmd_s = cmd_s[static_cast<std::size_t>(k)];
      if (s.master.actuator.delay > 0) {
        const long j = static_cast<long>(std::floor((t - s.master.actuator.delay) / T + 1e-9));
        in0.cmd_m = j >= 0 ? cmd_m[static_cast<std::size_t>(j)] : 0.0;
      }
      in0.fe_d = held_fe_d;
      State dx0;
      w.deriv(x, t, in0, dx0);
      col(20).push_back(dx0[VM]);
    }
    col(21).push_back(fe_true);
    col(22).push_back(friction_force(s.master.friction, x[XM], x[VM]));
    col(23).push_back(s.slave_enabled ? friction_force(s.slave.friction, x[XS], x[VS]) : 0.0);
    {  // actuator forces applied at t_k (after the dead time and the filter)
      auto held = [&](const std::vector<double>& cmd, double delay) {
        if (delay <= 0.0) return cmd[static_cast<std::size_t>(k)];
        const long j = static_cast<long>(std::floor((t - delay) / T + 1e-9));
        return j >= 0 ? cmd[static_cast<std::size_t>(std::min(j, k))] : 0.0;
      };
      col(24).push_back(w.fm.applied(x[UM1], x[UM2], x[UM3], held(cmd_m, s.master.actuator.delay)));
      col(25).push_back(s.slave_enabled ? w.fs.applied(x[US1], x[US2], x[US3], held(cmd_s, s.slave.actuator.delay))
                                        : 0.0);
    }

    // --- bounds: a non-finite state, a velocity or a force beyond its bound is a divergence (the
    // run stops); so is a position beyond its bound while a device moves faster than
    // drift_velocity. A position beyond its bound with the devices slower than that for the rest
    // of the run is a drift: the run goes on, and the verdict says "drifted" unless it diverges.
    if (!diverged) {
      const double states[] = {x[XM], x[VM], x[XS], x[VS], master->f, fs, fh, fe};
      bool bad = false;
      for (double v : states) bad = bad || !std::isfinite(v);
      bad = bad || std::fabs(x[VM]) > vb.velocity_bound || std::fabs(x[VS]) > vb.velocity_bound ||
            std::fabs(master->f) > vb.force_bound || std::fabs(fs) > vb.force_bound || std::fabs(fe) > vb.force_bound;
      const bool far = std::fabs(x[XM]) > vb.position_bound || std::fabs(x[XS]) > vb.position_bound;
      const double speed = std::max(std::fabs(x[VM]), s.slave_enabled ? std::fabs(x[VS]) : 0.0);
      const bool fast_far = (far || drift_time < kInf) && speed > vb.drift_velocity;
      if (bad || fast_far) {
        diverged = true;
        res.verdict = Verdict::kUnstable;
        res.verdict_time = t;
        char buf[320];
        if (bad)
          std::snprintf(buf, sizeof buf,
                        "diverged: a state left its bound at t = %.4g s (xm %.3g, xs %.3g m, vm %.3g, vs %.3g m/s, fm %.3g, "
                        "fs %.3g, fe %.3g N; bounds %g m/s, %g N)",
                        t, x[XM], x[XS], x[VM], x[VS], master->f, fs, fe, vb.velocity_bound, vb.force_bound);
        else
          std::snprintf(buf, sizeof buf,
                        "diverged: a position left +-%g m (at t = %.4g s) and a device moves at %.3g m/s > %g m/s (not a "
                        "slow drift) at t = %.4g s (xm %.3g, xs %.3g m, vm %.3g, vs %.3g m/s)",
                        vb.position_bound, drift_time < kInf ? drift_time : t, speed, vb.drift_velocity, t, x[XM], x[XS],
                        x[VM], x[VS]);
        res.verdict_reason = buf;
        break;  // nothing meaningful after divergence
      }
      if (far && drift_time == kInf) {
        drift_time = t;
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s left +-%g m at t = %.4g s (xm %.3g, xs %.3g m)",
                      std::fabs(x[XM]) > vb.position_bound ? "xm" : "xs", vb.position_bound, t, x[XM], x[XS]);
        drift_what = buf;
      }
      if (drift_time < kInf) max_v_drift = std::max(max_v_drift, speed);
    }

    // --- integrate to t_{k+1}, commands held (ZOH); actuator delay on the integrator grid
    Inputs in;
    in.fe_d = held_fe_d;
    for (int i = 0; i < sub; ++i) {
      const double ts = t + i * h;
      auto delayed = [&](const std::vector<double>& cmd, double delay) {
        if (delay <= 0.0) return cmd[static_cast<std::size_t>(k)];
        const long j = static_cast<long>(std::floor((ts - delay) / T + 1e-9));
        return j >= 0 ? cmd[static_cast<std::size_t>(std::min(j, k))] : 0.0;
      };
      in.cmd_m = delayed(cmd_m, s.master.actuator.delay);
      in.cmd_s = delayed(cmd_s, s.slave.actuator.delay);
      w.rk4(x, ts, h, in);
      if (s.slave_enabled && s.wall.enabled) {
        const double fe_now = wall_force(s.wall, x[XS], x[VS]);
        const bool c = x[XS] >= s.wall.position && fe_now > 0.0;
        m.max_penetration = std::max(m.max_penetration, x[XS] - s.wall.position);
        m.peak_contact_force = std::max(m.peak_contact_force, fe_now);
        if (c && !in_contact) {
          if (!impacted) m.first_impact = ts + h;
          if (impacted && max_gap > s.wall.bounce_gap && ts + h - lost_at <= s.wall.bounce_time) {
            ++m.bounces;
            m.bounce_times.push_back(ts + h);
          }
          impacted = true;
          contact_since = ts + h;
        } else if (!c && in_contact) {
          ++m.contact_losses;
          contacts.emplace_back(contact_since, ts + h);
          lost_at = ts + h;
          max_gap = 0.0;
        }
        if (!c) max_gap = std::max(max_gap, s.wall.position - x[XS]);
        in_contact = c;
      }
    }
  }
  if (in_contact) contacts.emplace_back(contact_since, s.duration);

  // --- metrics over the window
  const auto& tt = tr["t"];
  const std::size_t n = tt.size();
  std::size_t i0 = 0, i1 = n;
  while (i0 < n && tt[i0] < s.metrics_start) ++i0;
  while (i1 > i0 && tt[i1 - 1] > s.metrics_end) --i1;
  std::vector<double> e(n), ei(n);
  for (std::size_t i = 0; i < n; ++i) {
    e[i] = tr["xs"][i] - ch.kp * tr["xm_d"][i];
    ei[i] = tr["xm"][i] - tr["x_ideal"][i];
  }
  if (s.slave_enabled) m.tracking_rms = rms(e, i0, i1);
  m.ideal_rms_master = rms(ei, i0, i1);
  for (std::size_t i = i0; i < i1; ++i) {
    m.ideal_max_master = std::max(m.ideal_max_master, std::fabs(ei[i]));
    m.max_abs_v_master = std::max(m.max_abs_v_master, std::fabs(tr["v_m"][i]));
    m.max_abs_accel_master = std::max(m.max_abs_accel_master, std::fabs(tr["am"][i]));
  }
  m.control_std_master = stddev(tr["fm"], i0, i1);
  if (s.slave_enabled) m.control_std_slave = stddev(tr["fs"], i0, i1);
  if (n > 0) {
    const double window = std::min(vb.window, 0.25 * s.duration);
    std::size_t w0 = n;
    while (w0 > 0 && tt[w0 - 1] >= tt[n - 1] - window) --w0;
    m.sigma_pp_master = peak_to_peak(tr["sigma_m"], w0, n);
    m.error_pp_master = peak_to_peak(ei, w0, n);
  }
  if (!contacts.empty()) {
    // last contact episode: contacts merged across gaps shorter than bounce_time
    double c0 = contacts.back().first, c1 = contacts.back().second;
    for (std::size_t i = contacts.size() - 1; i > 0; --i) {
      if (c0 - contacts[i - 1].second > s.wall.bounce_time) break;
      c0 = contacts[i - 1].first;
    }
    double sum = 0;
    int cnt = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (tt[i] >= std::max(c0, c1 - 0.5) && tt[i] <= c1) {
        sum += tr["fe"][i];
        ++cnt;
      }
    m.settled_contact_force = cnt ? sum / cnt : 0.0;
    m.contact_force_overshoot =
        m.settled_contact_force > 0 ? m.peak_contact_force / m.settled_contact_force - 1.0 : kInf;
  }
  m.energy_operator = x[EH];
  m.energy_environment = x[EE];
  m.energy_network = x[EH] - x[EE];
  m.energy_network_min = n ? *std::min_element(tr["E_net"].begin(), tr["E_net"].end()) : 0.0;
  if (scheduler && adaptive) {
    m.time_in_L = scheduler->time_in_L();
    m.profile_switches = scheduler->switches();
  }
  m.friction_work_slave = x[FW];
  contact_step_stds(tr, m.contact_force_step_std, m.wall_force_step_std);

  if (res.verdict == Verdict::kStable) {
    apply_verdict(vb, tr, s.slave_enabled, s.duration, res.verdict, res.verdict_reason, res.verdict_time,
                  &m.oscillation);
    m.oscillating = !m.oscillation.signal.empty();
  }
  if (res.verdict == Verdict::kStable && drift_time < kInf) {
    res.verdict = Verdict::kDrifted;
    res.verdict_time = drift_time;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  ", with |v| <= %.3g m/s <= %g m/s after it (a slow drift with bounded forces, e.g. km = 0 leaves the "
                  "master without a return spring; not a divergence)",
                  max_v_drift, vb.drift_velocity);
    res.verdict_reason = "drifted: " + drift_what + buf;
  }
  if (res.verdict == Verdict::kStable)
    res.verdict_reason = "bounded and not oscillating (rules of VerdictSpec: no sustained oscillation above " +
                         fmt_g(vb.oscillation_amplitude) + " m / " + fmt_g(vb.force_oscillation_amplitude) +
                         " N peak-to-peak up to the Nyquist frequency)";
  return res;
}

}  // namespace teletune::sim
