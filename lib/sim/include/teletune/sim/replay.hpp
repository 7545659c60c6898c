#pragma once
// Offline replay of the passivity observers (thesis 4.4) and of the external force observer
// (6.2) on a logged 1-DOF teleoperation run, with the two-state switching logic (4.5.2) the
// slave would have applied. Every observer is the runtime class of lib/control (the code a user
// deploys), stepped sample by sample on the log:
//
//   total (4.32), central      PassivityObserver   step(f_h(t), v_m(t), f_e(t), v_s(t))
//   slave-side (as deployed)   PassivityObserver   step(f_h(t - d), v_m(t - d), f_e(t), v_s(t)):
//                              E_obs = E^m(t - d) + E^s(t), what the slave of lib/sim observes
//                              online (the master port energy arrives through the channel)
//   non-conservative (4.37)    NonConservativePassivityObserver with x~_s = x_s - kp x_m(t - d),
//                              x~_s' = v_s - kp v_m(t - d) (its runtime default: trapezoidal rule)
//   two-sided (4.41)           TwoSidedPassivityObserver at each port, each fed the other port's
//                              incoming energy delayed by d
//   two-state (Fig. 4.21)      TwoStateImpedance on the trend of the chosen observer, in contact
//                              while f_e > contact_force and for contact_release_time after (the
//                              contact rule of lib/sim's loop)
//   momentum (6.5)             MomentumObserver1Dof on m_hat v_s' + b_hat v_s = u_s - f_e, so
//                              f_e_hat = -residual
//
// The delay is a whole number of samples D = ceil(d/T - 1e-9): the value received at sample k is
// the one sent at k - D (lib/sim's channel rule for a constant delay); before the first packet
// the master port power is 0 and the master position/velocity their first logged values.
//
// The replay is open loop: the log is not changed by the switches the two-state logic would have
// made, so after the first H -> L switch the later ones answer "what would the logic decide on
// this (unswitched) behaviour". A log recorded with the two-state logic online is reproduced
// exactly (same profile sequence, sample by sample) when the sample time, delay and switching
// parameters are those of the run.
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "teletune/control/variable_impedance.hpp"
#include "teletune/sim/trace.hpp"

namespace teletune::sim {

/// Logged signals, one entry per sample, SI units (sign convention of Fig. 4.14: power entering
/// the network is f_h v_m at the master port and -f_e v_s at the slave port).
struct ReplayLog {
  std::vector<double> t;    ///< time [s], increasing at a regular step
  std::vector<double> x_m;  ///< master position [m]
  std::vector<double> v_m;  ///< master velocity [m/s]
  std::vector<double> f_h;  ///< operator force on the master [N]
  std::vector<double> x_s;  ///< slave position [m]
  std::vector<double> v_s;  ///< slave velocity [m/s]
  std::vector<double> f_e;  ///< environment force on the slave (measured) [N]
  std::vector<double> u_s;  ///< slave force command [N]; optional (empty: no momentum observer)
};

/// What drives the two-state logic.
enum class TwoStateSource : int {
  kSlaveObserver = 0,    ///< trend of E_obs = E^m(t - d) + E^s(t) (as deployed in lib/sim)
  kTotal = 1,            ///< trend of the central total energy E (4.32)
  kNonConservative = 2,  ///< trend of E_nc (4.37)
};
const char* to_string(TwoStateSource s) noexcept;
/// "slave", "total", "nc"; false if unknown.
bool two_state_source_from_string(const std::string& s, TwoStateSource& out) noexcept;

struct ReplayConfig {
  // --- time base
  double sample_time = 0.0;     ///< T [s]; 0 = from the time column, (t_end - t_0)/(n - 1). Give
                                ///< the controller's T to reproduce its arithmetic bit for bit.
  double time_tolerance = 0.01; ///< allowed relative deviation of each time step from the median
                                ///< step (and of a given sample_time from the column's) [-], (0, 1)
  // --- network
  double delay = 0.0;  ///< one-way delay d [s] (slave-side, non-conservative, two-sided), >= 0
  double kp = 1.0;     ///< position scaling of x~_s = x_s - kp x_m^d [-]
  // --- observers
  bool total = true;             ///< (4.32) central, its trend, and the slave-side observer
  bool non_conservative = true;  ///< (4.33)-(4.37)
  bool two_sided = true;         ///< (4.38)-(4.41)
  double E0 = 0.0;               ///< initial energy storage of (4.32) [J], >= 0
  bool trapezoidal = false;      ///< (4.32) by the trapezoidal rule instead of the rectangular
                                 ///< sum (the runtime default, used online by lib/sim)
  double mbar_m = 1.0;  ///< master desired mass [kg], >= 0
  double kbar_m = 0.0;  ///< master desired stiffness [N/m], >= 0
  double mbar_s = 1.0;  ///< slave desired mass [kg], >= 0
  double kbar_s = 0.0;  ///< slave desired stiffness [N/m], >= 0
  double trend_tau = 1.0;  ///< leaky-peak time constant of every energy trend (4.4.1) [s], > 0
  // --- two-state switching (the threshold Ebar is also the trend detectors' threshold)
  bool two_state = true;
  TwoStateSource source = TwoStateSource::kSlaveObserver;
  double energy_threshold = 0.05;  ///< Ebar [J], > 0
  double recover_fraction = 0.5;   ///< L -> H once trend >= -recover_fraction Ebar [-], [0, 1]
  double dwell = 0.2;              ///< minimum time between switches [s], >= 0
  bool require_contact = true;     ///< H -> L only in contact
  bool restore_requires_no_contact = true;  ///< L -> H only out of contact
  double contact_force = 0.5;        ///< in contact while f_e > this [N]
  double contact_release_time = 1.0; ///< ... and until f_e stayed below it this long [s], >= 0
  // --- external force observer (runs when slave_mass > 0 and the log has u_s)
  double slave_mass = 0.0;      ///< m_hat of the slave [kg]; 0 = no momentum observer
  double slave_damping = 0.0;   ///< b_hat of the slave [N s/m], >= 0
  double momentum_gain = 50.0;  ///< observer gain k [1/s], > 0 and k T < 2

  /// Empty if valid, else the first problem, naming the field ("delay must be ...").
  std::string validate() const;
};

/// Detectors whose active intervals are reported.
enum class Detector : int {
  kTotal = 0,                 ///< E < -E0 (4.32), central: the passivity definition
  kTotalTrend = 1,            ///< trend of E < -Ebar (4.4.1)
  kSlaveObserverTrend = 2,    ///< trend of E_obs < -Ebar (the online detection)
  kNonConservative = 3,       ///< E_nc < 0 (4.37)
  kNonConservativeTrend = 4,  ///< trend of E_nc < -Ebar
  kTwoSidedMaster = 5,        ///< W_m = E_in^s(t - d) - E_out^m < 0 (4.41)
  kTwoSidedSlave = 6,         ///< W_s = E_in^m(t - d) - E_out^s < 0 (4.41)
};
constexpr int kDetectorCount = 7;
/// "total", "total_trend", "slave_observer_trend", "non_conservative", "non_conservative_trend",
/// "two_sided_master", "two_sided_slave".
const char* to_string(Detector d) noexcept;
/// Column of ReplayResult::series holding the detector's tested quantity ("E", "trend", ...).
const char* detector_quantity(Detector d) noexcept;

/// A maximal run of samples in which a detector reported the network active.
struct ActiveInterval {
  Detector detector = Detector::kTotal;
  std::size_t first_row = 0;  ///< first active sample
  std::size_t end_row = 0;    ///< first sample no longer active (== rows when still active)
  double start = 0.0;         ///< t[first_row] [s]
  double end = 0.0;           ///< t[end_row], or the last time when still active [s]
  bool open = false;          ///< still active at the end of the log
  double min_value = 0.0;     ///< most negative tested quantity (E, trend, E_nc or W) [J]
  double t_min = 0.0;         ///< when [s]
};

struct DetectorSummary {
  Detector detector = Detector::kTotal;
  bool ran = false;
  std::size_t active_samples = 0;
  double active_time = 0.0;  ///< active_samples T [s]
  double first_active = std::numeric_limits<double>::infinity();  ///< [s], inf if never
  double min_value = 0.0;    ///< minimum of the tested quantity over the log [J]
  double t_min = 0.0;        ///< [s]
  std::size_t intervals = 0;
};

/// A profile switch of the two-state logic (the state after the step at `row`).
struct SwitchEvent {
  std::size_t row = 0;
  double t = 0.0;  ///< [s]
  control::ImpedanceState from = control::ImpedanceState::kH, to = control::ImpedanceState::kL;
  double trend = 0.0;  ///< trend that drove the switch [J]
  bool contact = false;
};

struct MomentumSummary {
  bool ran = false;
  double settle_time = 0.0;     ///< 5 / k: samples before it are left out of the figures [s]
  std::size_t samples = 0;      ///< samples in the figures
  double rms_error = 0.0;       ///< RMS(f_e_hat - f_e) [N]
  double max_abs_error = 0.0;   ///< max |f_e_hat - f_e| [N]
  double rms_error_filtered = 0.0;  ///< RMS(f_e_hat - f_e filtered by the observer's own
                                    ///< first-order dynamics y_k = y_{k-1} + k T (f_{k-1} - y_{k-1})):
                                    ///< the lag of the gain removed, model and sensor error left [N]
  double rms_fe = 0.0;          ///< RMS(f_e), for scale [N]
};

enum class ReplayStatus : int {
  kOk = 0,
  kTooFewSamples = 1,       ///< fewer than 2 rows
  kTimeNotIncreasing = 2,   ///< bad_row: the row whose time is <= the previous one
  kIrregularTime = 3,       ///< bad_row: the row ending a step off the median by > tolerance
  kSampleTimeMismatch = 4,  ///< the given sample_time differs from the time column's
  kNonFinite = 5,           ///< bad_row, bad_column: a NaN/inf sample
};
const char* to_string(ReplayStatus s) noexcept;

struct ReplayResult {
  ReplayStatus status = ReplayStatus::kOk;
  std::string message;        ///< human explanation when status != kOk
  std::size_t bad_row = 0;    ///< 0-based row of the problem
  std::string bad_column;     ///< "t", "x_m", ... (the ReplayLog field)

  std::size_t rows = 0;
  double T = 0.0;                   ///< sample time used [s]
  double T_column = 0.0;            ///< (t_end - t_0)/(n - 1) of the time column [s]
  std::size_t delay_samples = 0;    ///< D (at most rows)

  /// Per-sample series (columns present for the observers that ran): t; E_m, E_s, E, trend,
  /// E_obs, trend_obs (total); E_stored, E_nc, trend_nc (non-conservative); E_in_m, E_out_m,
  /// E_in_s, E_out_s, W_m, W_s (two-sided); active_<detector> (0/1) for each detector that ran,
  /// active (1 when the total (4.32) or, without it, any non-trend detector is active); contact,
  /// profile (0 = H, 1 = L) (two-state); f_e_hat (momentum). Energies [J], forces [N].
  Trace series;
  std::vector<ActiveInterval> intervals;  ///< all detectors, in order of start time
  std::vector<DetectorSummary> detectors; ///< one per detector, in enum order (ran = false if not)
  std::vector<SwitchEvent> switches;      ///< two-state switches in time order
  double time_in_L = 0.0;                 ///< [s]
  MomentumSummary momentum;
  /// The passivity definition (4.32) was violated at some sample (E < -E0), or, when the total
  /// observer did not run, a non-trend detector reported activity.
  bool network_active = false;
};

/// Runs the observers on `log`. std::invalid_argument if `cfg` is invalid (validate()) or the
/// columns differ in length (u_s may be empty). Problems of the data (time base, NaN) come back
/// in `status` with the row and column; then the series are empty. Calls check_interrupted()
/// every 4096 samples (Interrupted on SIGINT).
ReplayResult replay(const ReplayLog& log, const ReplayConfig& cfg);

}  // namespace teletune::sim
