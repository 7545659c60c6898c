#pragma once
// Closed-loop simulation of 1-DOF bilateral teleoperation (thesis chapter 2-4) with the runtime
// controllers of teletune::control in the loop.
//
// World (continuous time, integrated by RK4 on a grid of T/substeps):
//   master (2.4) + operator (2.12):  m_m xm'' + b_m xm' = u_m + f_h,
//       f_h = F_des(t) - m_h xm'' - b_h xm' - k_h (xm - xm(0))   (force source when m_h=b_h=k_h=0)
//   slave (2.7):                      m_s xs'' + b_s xs' = u_s - f_e - f_f(xs, xs')
//   friction (optional, FrictionSpec): f_f = tau_f(x / r, x' / r) / r, the identified joint
//                  friction (B.4)/(B.7) through a transmission of radius r (rotary model), or
//                  f_f = tau_f(x, x') with a model identified in linear units [N, m]; the
//                  master's equation gets its own f_f the same way
//   wall (2.10):   f_e = k_e (xs - x_e) + b_e xs'  for xs >= x_e, else 0 (optionally clipped at 0:
//                  a unilateral wall cannot pull)
//   actuators:     u = F(s) applied to the command delayed by `delay` [s]: the first-order lag
//                  F = gain/(1 + s/w_c) of 6.3.1 (F1 = 74.93/(s + 72.9) is gain 1.028,
//                  w_c = 72.9 rad/s), or an identified strictly proper N(s)/D(s) of order 1, 2 or 3
//                  (F2 = (-24.42 s + 24860)/(s^2 + 304.3 s + 24860) of (6.11)), simulated exactly
//                  in controllable canonical form on the integrator grid
// Controllers run every T with zero-order hold of their force command. The channel (2.9)
// transmits sampled packets; a signal received at t is the last packet sent at or before
// t - d(t), d(t) = d0 + d_amp sin(2 pi f_d t) (>= 0). Master -> slave: xm, xm', f_h and the f_e^d
// the master used (so the slave's f_e^dd of (3.12) is exact for any d(t)); slave -> master: f_e.
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/control/switching.hpp"
#include "teletune/control/variable_impedance.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/control/impedance_scheduler.hpp"
#include "teletune/sim/trace.hpp"

namespace teletune::tuning_file {
struct Tuning;
}

namespace teletune::sim {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Time after the start of a contact from which it counts as settled (TeleopMetrics) [s].
constexpr double kContactSettle = 0.2;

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
  double delay = 0.0;        ///< input dead time [s] (resolved on the integrator grid), >= 0
  double bandwidth = kInf;   ///< first-order lag pole w_c [rad/s]; inf = no filter
  double gain = 1.0;         ///< DC gain of the filter [-]
  /// Identified filter N(s)/D(s) (descending powers of s; D of degree 1, 2 or 3 with a non-zero
  /// leading coefficient, deg N < deg D, all poles in the open left half-plane). When set it
  /// replaces bandwidth/gain. Dimensionless: a torque-to-torque filter is the same
  /// force-to-force filter behind a transmission.
  std::vector<double> numerator, denominator;
  double force_limit = kInf; ///< |command| clip [N]
  bool has_transfer_function() const noexcept { return !denominator.empty(); }
};

/// Units the friction model was identified in.
enum class FrictionKind : int {
  kLinear = 0,  ///< [N, m, m/s]: f_f = tau_f(x, x')
  kRotary = 1,  ///< [N m, rad, rad/s] on a joint driving the linear device through radius r
};
const char* to_string(FrictionKind k) noexcept;
bool friction_kind_from_string(const std::string& s, FrictionKind& k) noexcept;

/// Friction in the plant: the identified model (B.4) with smoothing (B.7).
struct FrictionSpec {
  bool enabled = false;
  FrictionKind kind = FrictionKind::kRotary;
  double radius = 0.0;  ///< transmission radius r [m/rad] (x = r q, f = tau / r); rotary only, > 0
  control::FrictionModel model;
};
/// Friction force [N] on a linear device at position x [m] and velocity xd [m/s] (0 if disabled).
double friction_force(const FrictionSpec& f, double x, double xd) noexcept;

struct DeviceSpec {
  double m = 1.0, b = 0.0;   ///< real mass [kg] and damping [N s/m] of (2.4)/(2.7)
  double x0 = 0.0, v0 = 0.0; ///< initial position [m] and velocity [m/s]
  ControllerSpec controller;
  ActuatorSpec actuator;
  FrictionSpec friction;     ///< plant friction (disabled by default)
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

/// The runtime scheduler's modes (control::ImpedanceScheduler runs the adaptation in the loop).
using AdaptationMode = control::AdaptationMode;
const char* to_string(AdaptationMode m) noexcept;
bool adaptation_mode_from_string(const std::string& s, AdaptationMode& m) noexcept;

/// What the adaptation's energy trend is computed on (control::AdaptationObserver):
///  - kSlaveReceived: total energy (4.32) at the slave with the master port energy received
///    through the channel, E = E^m(t - d) + E^s(t);
///  - kNonConservative: the non-conservative energy (4.33)-(4.37) of 4.4.2 with the trend of 4.4.1,
///    computed at the slave from what it has: the master's terms from the delayed packet
///    (E_nc = E^m(t - d) + E^s(t) - E_c(t) + E_c(t0), see impedance_scheduler.hpp).
using AdaptationObserver = control::AdaptationObserver;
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

/// Rule for the verdict.
/// - Diverged (unstable): a state is NaN, a velocity or force leaves its bound, or a position
///   leaves position_bound while a device moves faster than drift_velocity.
/// - Drifted (not unstable): a position leaves position_bound and both devices stay slower than
///   drift_velocity (and forces within their bound) for the rest of the run: a slow drift, e.g. a
///   master with km = 0 under a force offset (no return spring) moving at f / bm.
/// - Slow oscillation (unstable): over the last `window` seconds a device position oscillates:
///   detrended peak-to-peak above `oscillation_amplitude`, at least `min_reversals` reversals of
///   swings larger than oscillation_amplitude / 2 (hysteresis: a ripple on a slow motion does not
///   count), and the second half of the window keeps at least half the peak-to-peak of the first
///   half (not decaying).
/// - Sustained oscillation at any frequency up to Nyquist (unstable, detect_oscillation()): in two
///   adjacent windows of `oscillation_window` seconds anywhere in the run (capped at an eighth of
///   the duration), a signal swings by more than its peak-to-peak threshold at least twice in every
///   quarter of each window without decaying:
///   positions xm, xs with oscillation_amplitude [m], the measured f_e and the true wall force
///   with force_oscillation_amplitude [N]. This catches the sample-rate limit cycle of a stiff
///   contact (a period-2 oscillation at 1/(2T)) that the position rule cannot see (micrometres).
struct VerdictSpec {
  double position_bound = 10.0;   ///< [m]
  double velocity_bound = 100.0;  ///< [m/s]
  double force_bound = 1e6;       ///< [N]
  double window = 4.0;            ///< [s] (capped at a quarter of the duration)
  double oscillation_amplitude = 2e-3;  ///< position threshold, peak-to-peak [m]
  int min_reversals = 6;
  double oscillation_window = 1.0;        ///< [s] window of the sustained-oscillation rule (lowest frequency ~ 4 / window)
  double force_oscillation_amplitude = 0.1;  ///< force threshold, peak-to-peak [N]
  double drift_velocity = 1.0;  ///< largest speed of a drift beyond position_bound [m/s]
};

/// A sustained oscillation found by detect_oscillation().
struct Oscillation {
  std::string signal;      ///< trace column ("fe", "fe_wall", "xm", "xs")
  double frequency = 0;    ///< [Hz] (reversals / 2 over their span)
  double amplitude = 0;    ///< half the median peak-to-peak swing [signal unit]
  double threshold = 0;    ///< the peak-to-peak threshold it exceeded [signal unit]
  double start = 0;        ///< start of the first pair of windows where it was found [s]
  int reversals = 0;       ///< in that pair of windows
};
/// Sustained oscillation of y(t) (samples t, y) with peak-to-peak swings above `threshold`: the
/// first pair of adjacent windows of length `window` (sliding by window / 4) in each of which
/// every quarter holds at least two reversals of swings > threshold (hysteresis reversal count on
/// the linearly detrended window) and the median swing of the last quarter is at least half that
/// of the first, the second window's median swing at least half the first's (not decaying over
/// 2 windows). Frequency = 1 / (2 median time between reversals), amplitude = half the median
/// swing. Returns false if none. Frequencies up to the Nyquist frequency 1/(2 T) are found (a
/// period-2 sequence reverses at every sample); the lowest is about 4 / window.
bool detect_oscillation(const std::vector<double>& t, const std::vector<double>& y, double threshold, double window,
                        Oscillation& out);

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
  /// The tuning file the design came from (set by apply_tuning). When set, simulate_teleop builds
  /// the controllers the way a robot loading that file does: tuning_file::build_controllers (the
  /// runtime factory) gives each device the file configures its DeviceSmc (and Levant velocity
  /// differentiator: the controller then sees the velocity estimated from the position, and the
  /// master sends that estimate to the slave) and the slave's ImpedanceScheduler. master/slave
  /// .controller and `adaptation` then describe that design; validate() refuses a scenario whose
  /// description was edited after apply_tuning so that it no longer matches the file.
  struct Runtime {
    std::shared_ptr<const tuning_file::Tuning> tuning;
    std::string file;      ///< names the tuning file in errors
    char profile = 'L';    ///< the slave profile of adaptation mode fixed ('L' or 'H')
  };
  std::shared_ptr<const Runtime> runtime;
};

/// Checks ranges; throws std::invalid_argument naming the field (callers map it to their error).
void validate(const TeleopScenario& s);
/// The fewest RK4 substeps per sample for which the plant's filters (actuator, force sensor) and
/// friction pass validate()'s integrator-stability checks at the scenario's sample time (at least 1).
int min_substeps(const TeleopScenario& s);

/// kDrifted: bounded velocities with a position beyond its bound (VerdictSpec): not unstable.
enum class Verdict : int { kStable = 0, kUnstable = 1, kDrifted = 2 };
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
  /// Std of the sample-to-sample change of the measured f_e over the settled contact with the wall
  /// [N]; 0 without contact. A contact episode ends at a gap of kContactSettle without wall force
  /// (a contact chattering on and off the wall is one episode) and is settled from kContactSettle
  /// after its start (the impact transient is left out). A period-2 oscillation of amplitude a
  /// gives 2 a.
  double contact_force_step_std = 0;
  double wall_force_step_std = 0;  ///< the same for the true wall force (2.10) [N]
  double friction_work_slave = 0;  ///< energy dissipated by the slave's plant friction [J]
  bool oscillating = false;        ///< a sustained oscillation was found (VerdictSpec)
  Oscillation oscillation;         ///< the first one found (valid when oscillating)
};

struct TeleopResult {
  Verdict verdict = Verdict::kStable;
  std::string verdict_reason;
  double verdict_time = kInf;  ///< when the bound was left [s]
  TeleopMetrics metrics;
  /// What ran, when the scenario has a Runtime (a tuning file): one line per device, e.g.
  /// "slave: tuning file's smc.slave, runtime factory's DeviceSmc (super_twisting)". Empty otherwise.
  std::vector<std::string> runtime_notes;
  /// t xm vm xs vs xm_d fh fe fm fs v_m sigma_m sigma_s x_ideal E_h E_e E_net E_obs trend profile am
  /// fe_wall (true wall force at the sample) ff_m ff_s (plant friction forces) um us (actuator
  /// forces applied to the plants: after dead time and filter) [SI]
  Trace trace;
};

/// Runs the scenario. std::invalid_argument for an invalid scenario (validate()).
TeleopResult simulate_teleop(const TeleopScenario& s);

/// Verdict of the oscillation rules of `v` on a trace with columns t, xm, vm (and xs, vs, fe and,
/// when present, fe_wall if `slave`). `osc` receives a sustained oscillation when one is found.
void apply_verdict(const VerdictSpec& v, const Trace& tr, bool slave, double duration, Verdict& out,
                   std::string& reason, double& when, Oscillation* osc = nullptr);

}  // namespace teletune::sim
