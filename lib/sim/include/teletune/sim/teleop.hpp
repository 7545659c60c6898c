#pragma once
// Closed-loop simulation of 1-DOF bilateral teleoperation (thesis chapter 2-4) with the runtime
// controllers of teletune::control in the loop.
//
// World (continuous time, integrated by RK4 on a grid of T/substeps):
//   master (2.4) + operator (2.12):  m_m xm'' + b_m xm' = u_m + f_h,
//       f_h = F_des(t) - m_h xm'' - b_h xm' - k_h (xm - xm(0))   (force source when m_h=b_h=k_h=0)
//   slave (2.7):                      m_s xs'' + b_s xs' = u_s - f_e
//   wall (2.10):   f_e = k_e (xs - x_e) + b_e xs'  for xs >= x_e, else 0 (optionally clipped at 0:
//                  a unilateral wall cannot pull)
//   actuators:     u = gain/(1 + s/w_c) applied to the command delayed by `delay` (first-order lag
//                  of 6.3.1, F1 = 74.93/(s + 72.9) is gain 1.028, w_c = 72.9 rad/s)
// Controllers run every T with zero-order hold of their force command. The channel (2.9)
// transmits sampled packets; a signal received at t is the last packet sent at or before
// t - d(t), d(t) = d0 + d_amp sin(2 pi f_d t) (>= 0). Master -> slave: xm, xm', f_h and the f_e^d
// the master used (so the slave's f_e^dd of (3.12) is exact for any d(t)); slave -> master: f_e.
#include <limits>
#include <string>
#include <vector>

#include "teletune/control/switching.hpp"
#include "teletune/control/variable_impedance.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/sim/trace.hpp"

namespace teletune::sim {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Which runtime controller drives a device.
enum class ControllerKind : int {
  kImpedance = 0,      ///< inverse dynamics + impedance (3.7) / (3.13)
  kSmc = 1,            ///< SlidingController + FirstOrderSwitching (3.40)
  kSta = 2,            ///< super-twisting (3.59)
  kSuboptimal = 3,     ///< Algorithm 1 (3.56)
  kPredictiveSmc = 4,  ///< PredictiveSlidingController, first-order switching (5.43)
  kSmpc = 5,           ///< sliding-mode MPC (3.69)-(3.70)
};
const char* to_string(ControllerKind k) noexcept;
/// "impedance", "smc", "sta", "suboptimal", "predictive_smc", "smpc"; false if unknown.
bool controller_kind_from_string(const std::string& s, ControllerKind& k) noexcept;
const char* to_string(control::Switching s) noexcept;
bool switching_from_string(const std::string& s, control::Switching& k) noexcept;

/// Gains of the sliding laws (each kind reads its own fields).
struct LawParams {
  control::Switching switching = control::Switching::kSigmoid;  ///< smc, predictive_smc, smpc
  double K = 2.0;           ///< first-order gain [m/s^2]
  double phi = 0.01;        ///< boundary layer [m/s]
  double k1 = 3.0;          ///< sta [m^1/2 s^-3/2]
  double k2 = 10.0;         ///< sta [m/s^3]
  double u_max = 20.0;      ///< suboptimal U_max [m/s^3]
  double alpha_star = 0.5;  ///< suboptimal alpha*
  int diff_order = 1;       ///< suboptimal: Levant order on Sigma
  double diff_lipschitz = 0.0;  ///< suboptimal: 0 -> 2 u_max
  int delay_steps = 0;      ///< predictive_smc: D (0..16)
  double v_low = -kInf, v_high = kInf;  ///< smpc: box on v^eq [m/s^2]
  bool adaptive_reaching = true;        ///< smpc: (3.70) instead of the fixed (3.63)
  bool box_includes_smc = false;        ///< smpc: box on v^eq + v^smc
};

struct ControllerSpec {
  ControllerKind kind = ControllerKind::kSmc;
  control::PlantEstimate estimate{1.0, 0.0};  ///< m_hat, b_hat
  control::ImpedanceTarget target{1.0, 4.0, 4.0};  ///< mbar, bbar, kbar
  bool integral_sliding = true;  ///< ISMC (3.63)
  double integral_limit = kInf;  ///< anti-windup of iota [m/s]
  LawParams law;
};

struct ActuatorSpec {
  double delay = 0.0;        ///< input delay [s] (resolved on the integrator grid), >= 0
  double bandwidth = kInf;   ///< first-order lag pole w_c [rad/s]; inf = no filter
  double gain = 1.0;         ///< DC gain of the filter [-]
  double force_limit = kInf; ///< |command| clip [N]
};

struct DeviceSpec {
  double m = 1.0, b = 0.0;   ///< real mass [kg] and damping [N s/m] of (2.4)/(2.7)
  double x0 = 0.0, v0 = 0.0; ///< initial position [m] and velocity [m/s]
  ControllerSpec controller;
  ActuatorSpec actuator;
  /// Slave only: force sensor f_e measured through w_f/(s + w_f) [rad/s]; inf = ideal sensor.
  double force_sensor_bandwidth = kInf;
};

struct ChannelSpec {
  double delay = 0.0;            ///< true one-way delay d0 [s], >= 0
  double delay_amplitude = 0.0;  ///< d_amp [s], d(t) = d0 + d_amp sin(2 pi f_d t), clipped at 0
  double delay_frequency = 0.0;  ///< f_d [Hz]
  double kp = 1.0, kf = 1.0;     ///< position and force scaling [-]
};

struct WallSpec {
  bool enabled = false;
  double position = 0.1;     ///< x_e [m]
  double stiffness = 6e5;    ///< k_e [N/m]
  double damping = 100.0;    ///< b_e [N s/m]
  bool unilateral = true;    ///< clip f_e at 0 (the wall pushes, never pulls)
  /// A bounce is a contact loss after the first impact in which the slave separates by more
  /// than bounce_gap [m] and touches again within bounce_time [s] (longer: a release).
  double bounce_gap = 2e-4;
  double bounce_time = 1.0;
};
/// Wall force (2.10) at slave position x and velocity xd.
double wall_force(const WallSpec& w, double x, double xd) noexcept;

enum class ForceShape : int { kConstant = 0, kStep = 1, kSine = 2, kSquare = 3 };
const char* to_string(ForceShape s) noexcept;
bool force_shape_from_string(const std::string& s, ForceShape& k) noexcept;

/// Operator (2.12): desired force F_des(t) and hand impedance m_h s + b_h + k_h / s.
struct OperatorSpec {
  ForceShape shape = ForceShape::kConstant;
  double amplitude = 0.0;  ///< [N]: step height, sine/square amplitude, constant value
  double offset = 0.0;     ///< [N] added at all times
  double frequency = 0.0;  ///< sine/square angular frequency [rad/s]
  double start = 0.0;      ///< step time / sine start [s]
  double mh = 0.0, bh = 0.0, kh = 0.0;  ///< hand impedance [kg, N s/m, N/m]
};
/// F_des(t).
double operator_force(const OperatorSpec& o, double t) noexcept;

enum class AdaptationMode : int { kFixed = 0, kTwoState = 1, kContinuous = 2 };
const char* to_string(AdaptationMode m) noexcept;
bool adaptation_mode_from_string(const std::string& s, AdaptationMode& m) noexcept;

/// What the adaptation's energy trend is computed on.
enum class AdaptationObserver : int {
  /// total energy (4.32) at the slave with the master port energy received through the channel:
  /// E = E^m(t - d) + E^s(t) (what a slave-side observer can compute without knowing d)
  kSlaveReceived = 0,
  /// centralised non-conservative energy (4.33)-(4.37) with the delay known (thesis 4.5: "a
  /// centralised passivity observer using the strategies of 4.4.2 and 4.4.1"):
  /// E_nc = E^m(t) + E^s(t) - E_c^m(t) - E_c^s(t), E_c^m = 1/2 mbar_m xm'^2 + 1/2 kbar_m xm^2,
  /// E_c^s = 1/2 mbar_s xt_s'^2 + 1/2 kbar_s xt_s^2 with xt_s = xs - kp xm^d and the slave's
  /// current profile; port energies by the trapezoidal rule
  kNonConservative = 1,
};
const char* to_string(AdaptationObserver o) noexcept;
bool adaptation_observer_from_string(const std::string& s, AdaptationObserver& o) noexcept;

/// Variable slave impedance (4.5) driven by the energy trend of a passivity observer (`observer`).
struct VariableImpedanceSpec {
  AdaptationMode mode = AdaptationMode::kFixed;  ///< fixed: the slave controller's own target
  AdaptationObserver observer = AdaptationObserver::kSlaveReceived;
  control::TwoStateImpedanceConfig two_state{};  ///< H, L, E_bar, dwell... (T set by the loop)
  control::ContinuousAdaptationConfig continuous{};  ///< (T set by the loop)
  double trend_tau = 1.0;  ///< leaky-peak time constant of the energy trend [s]
  double contact_force = 0.5;  ///< the slave is "in contact" while measured f_e > this [N]
  /// ... and until f_e has stayed below it for this long [s] (debounce: a bounce is not a release)
  double contact_release_time = 1.0;
};

/// Rule for the verdict. Unstable if any state leaves the bounds (or is NaN), or if over the
/// last `window` seconds a device position oscillates: detrended peak-to-peak above
/// `oscillation_amplitude`, at least `min_reversals` reversals of swings larger than
/// oscillation_amplitude / 2 (hysteresis: a ripple on a slow motion does not count), and the second half of
/// the window keeps at least half the peak-to-peak of the first half (not decaying).
struct VerdictSpec {
  double position_bound = 10.0;   ///< [m]
  double velocity_bound = 100.0;  ///< [m/s]
  double force_bound = 1e6;       ///< [N]
  double window = 4.0;            ///< [s] (capped at a quarter of the duration)
  double oscillation_amplitude = 2e-3;  ///< [m]
  int min_reversals = 6;
};

struct TeleopScenario {
  std::string name = "custom";
  std::string description;
  double duration = 20.0;  ///< [s]
  double T = 0.004;        ///< controller sample time [s]
  int substeps = 10;       ///< RK4 steps per sample
  bool slave_enabled = true;  ///< false: master device alone (chapter 3 experiments)
  DeviceSpec master, slave;
  ChannelSpec channel;
  WallSpec wall;
  OperatorSpec op;
  VariableImpedanceSpec adaptation;
  VerdictSpec verdict;
  double metrics_start = 0.0;  ///< start of the window of RMS/std metrics [s]
  double metrics_end = kInf;   ///< its end [s]
};

/// Checks ranges; throws std::invalid_argument naming the field (callers map it to their error).
void validate(const TeleopScenario& s);

enum class Verdict : int { kStable = 0, kUnstable = 1 };
const char* to_string(Verdict v) noexcept;

struct TeleopMetrics {
  double tracking_rms = 0;        ///< RMS(xs - kp xm^d) [m] (slave enabled)
  double ideal_rms_master = 0;    ///< RMS(xm - x_ideal) against mbar x'' + bbar x' + kbar x = f_h - kf f_e^d [m]
  double ideal_max_master = 0;    ///< max |xm - x_ideal| [m]
  double control_std_master = 0;  ///< std of f_m [N]
  double control_std_slave = 0;   ///< std of f_s [N]
  double sigma_pp_master = 0;     ///< peak-to-peak of the master sliding variable, last window [m/s]
  double error_pp_master = 0;     ///< peak-to-peak of xm - x_ideal, last window [m]
  double max_abs_v_master = 0;    ///< max |v| commanded to the master (window) [m/s^2]
  double max_abs_accel_master = 0;///< max |xm''| of the plant (window) [m/s^2]
  double max_penetration = 0;     ///< max(xs - x_e, 0) [m]
  double first_impact = kInf;     ///< time of the first contact [s]
  double peak_contact_force = 0;  ///< [N]
  double settled_contact_force = 0;  ///< mean f_e over the last 0.5 s of the last contact [N]
  double contact_force_overshoot = 0; ///< peak / settled - 1 [-] (inf if settled <= 0)
  int bounces = 0;                ///< bounces (WallSpec::bounce_gap/bounce_time), integrator grid
  std::vector<double> bounce_times;  ///< when each bounce touched the wall again [s]
  int contact_losses = 0;         ///< every contact loss after the first impact
  double energy_operator = 0;     ///< int f_h xm' dt [J] (into the master port)
  double energy_environment = 0;  ///< int f_e xs' dt [J] (out of the slave port)
  double energy_network = 0;      ///< their difference at the end [J]
  double energy_network_min = 0;  ///< its minimum over time (< 0: active) [J]
  int profile_switches = 0;       ///< two-state switches
  double time_in_L = 0;           ///< [s]
};

struct TeleopResult {
  Verdict verdict = Verdict::kStable;
  std::string verdict_reason;
  double verdict_time = kInf;  ///< when the bound was left [s]
  TeleopMetrics metrics;
  Trace trace;  ///< t xm vm xs vs xm_d fh fe fm fs v_m v_s sigma_m sigma_s x_ideal E_net E_obs trend profile
};

/// Runs the scenario. std::invalid_argument for an invalid scenario (validate()).
TeleopResult simulate_teleop(const TeleopScenario& s);

/// Verdict of the rule `v` on a trace with columns t, xm, vm (and xs, vs if `slave`).
void apply_verdict(const VerdictSpec& v, const Trace& tr, bool slave, double duration, Verdict& out,
                   std::string& reason, double& when);

}  // namespace teletune::sim
