#pragma once
// Identification of the actuator input filter between the feed-forward torque tau_fw (input u)
// and the torque applied to the motor tau (output y), thesis 6.3.1:
//   1. dead time (whole samples), per continuous order m = 1, 2, 3: the d_m in [0, max_delay]
//      that minimises the output-error residual of the order-m ZOH model (a cross-correlation
//      peak would be biased by the filter's own lag). The ZOH model of a strictly proper filter
//      already lags one sample, so the thesis's one-sample read delay tau(t) = tau_fw(t - 1)
//      appears as d = 1. `delay_samples` is the dead time of the selected model (5b);
//   2. the empirical response F = Sxy/Sxx (6.8) and coherence, Welch-averaged (spectral.hpp);
//   3. an FIR model (6.10) by least squares (fir.hpp) over the lags 0 .. d + fir_taps - 1: from
//      the first possible lag, so a small leading tap before the dead time d chosen for the
//      continuous models is not cut off; its own dead time is the first lag whose tap differs
//      from 0 at 99 % (FirSummary::delay_samples);
//   4. K/(s+p) (6.12), (b1 s + b0)/(s^2 + a1 s + a0) (6.11) and a third-order model
//      (b2 s^2 + b1 s + b0)/(s^3 + a2 s^2 + a1 s + a0), each at its own dead time d_m, by
//      output error (tf_fit.hpp);
//   5. fits 100 (1 - ||y - yhat|| / ||y - mean y||) % on these data and on validation data;
//   5b. order and delay selection (OrderCandidate): AIC = N ln(SSE/N) + 2k and FPE =
//      SSE/N (1 + k/N)/(1 - k/N) (Ljung 16.4) over FIR lengths 1..fir_max_taps from lag 0
//      (k = taps) and continuous orders 1-3 at every dead time tried (k = 2m). The selected
//      model is the AIC minimum over the continuous candidates (`best_continuous`, MATLAB's
//      selstruc(V, 'aic') convention; AIC rather than FPE because AIC adds over independent logs,
//      which the multi-joint choice of one order needs, and the two rank alike for k << N:
//      N ln FPE = AIC + O(k^2/N)). An order whose model has a pole-zero cancellation (a zero
//      within 5 % of a pole: not minimal), or a pole faster than the Nyquist frequency pi/T (not
//      resolvable from the samples), is skipped: AIC's 2 per parameter does not cover the
//      free location of a cancelled pair (a nuisance parameter unidentified under the lower
//      order), and on seeded logs most of its overfits are such pairs. The FIR family competes in the table (`best_fir`) but is not
//      what a controller or simulator can use at another sample time: FIR lengths are reported,
//      continuous models are selected;
//   6. residual analysis of every model (residuals.hpp, MATLAB's resid);
//   7. acceptance: a model is rejected (accepted = false, with the reason) when it fits worse
//      than the mean (fit < 0 %), when its fit failed, when the input is not persistently
//      exciting of the order its parameters need (excitation.hpp: n taps for an FIR, 2m for a
//      continuous model of order m), or when the FIR's taps explode: its gain somewhere in
//      [0, pi/T] is more than `fir_gain_ratio_limit` (10) times its largest gain over the band
//      holding 99 % of the input's power (fir_gain_check, fir.hpp; with the DC bin when the
//      input's mean excites it, as the FIR has no intercept). Inside that band the data
//      determine the taps' response; beyond it an FIR gain larger than anything in the band is
//      no property of the actuator but of ill-conditioned taps (a slow, oversampled excitation:
//      large alternating taps, sum |h| >> |DC gain|). The limit 10 = 1/(2 zeta) at zeta = 0.05:
//      an FIR may rise beyond the excited band as far as a resonance of damping 0.05 rises above
//      its DC gain, and a resonance the data excite has its peak inside the band (ratio ~1,
//      however large sum |h| / |DC| is). The ill-conditioned fits seen have ratios of 50-500.
#include <cstddef>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "teletune/core/csv.hpp"
#include "teletune/ident/excitation.hpp"
#include "teletune/ident/fir.hpp"
#include "teletune/ident/residuals.hpp"
#include "teletune/ident/spectral.hpp"
#include "teletune/ident/tf_fit.hpp"

namespace teletune::ident {

enum class ActuatorModel { kFir, kFirstOrder, kSecondOrder, kThirdOrder };

struct ActuatorIdentOptions {
  WelchOptions welch;                ///< Hann, 256 samples, 50 % overlap
  int fir_taps = 4;                  ///< FIR taps after the dead time d, as (6.10); d more cover lags 0..d-1
  int max_delay = 10;                ///< dead times 0..max_delay samples are tried
  int fixed_delay = -1;              ///< >= 0: use this dead time, skip the search
  double coherence_threshold = 0.5;  ///< bins below it are reported as unreliable (warning)
  OeFitOptions fit;                  ///< Ceres settings of the output-error fits
  ResidualOptions residuals;         ///< lags (25) and level (99 %) of the residual analysis
  double pe_rank_tolerance = 1e-8;   ///< excitation.hpp: eigenvalue ratio counted as singular
  double fir_band_power = 0.99;      ///< share of the input power whose band the FIR's gain is checked against
  double fir_gain_ratio_limit = 10;  ///< FIR rejected if max |H| > this max |H| over that band (item 7)
  int fir_max_taps = 0;              ///< FIR lengths tried by AIC: 1..this (0: max(2 (d + fir_taps), 12), <= 64)
  /// Called before each step ("dead-time search: d = 3 (4 of 11)", "Welch estimate", ...) so a
  /// caller can show progress on a long log; may be empty. Library code never prints.
  std::function<void(const std::string&)> progress;
  /// Throws UsageError naming the offending field.
  void validate() const;
};

struct FirSummary {
  FirModel model;  ///< model.delay = 0: the taps are lags 0, 1, ...
  int delay_samples = 0;  ///< first lag with a tap != 0 at 99 % (0 if none is)
  double dc_gain = 0;
  double fit_percent = 0;
  ResidualAnalysis residuals;  ///< of y - yhat on the estimation data
  /// The taps' gain beyond the excited band (item 7; zero-initialised if the fit failed).
  FirGainCheck gain_check;
  bool accepted = true;        ///< false: see reason (item 7 above)
  std::string reason;          ///< why the model is rejected (empty if accepted)
};

struct ContinuousSummary {
  ContinuousTf tf;
  int delay = 0;  ///< dead time d_m in log samples beyond the ZOH step (item 1)
  std::vector<std::complex<double>> poles;  ///< rad/s
  double dc_gain = 0;
  double bandwidth_3db = 0;  ///< rad/s, -3 dB relative to the DC gain (inf if none)
  double fit_percent = 0;
  bool converged = false;
  int iterations = 0;
  ResidualAnalysis residuals;  ///< of y - yhat on the estimation data
  bool accepted = true;        ///< false: see reason (item 7 above)
  std::string reason;          ///< why the model is rejected (empty if accepted)
  /// Non-empty: a zero within 5 % of a pole (not a minimal model); the order selection skips it.
  std::string pole_zero_cancellation;
  /// Non-empty: a pole faster than the Nyquist frequency pi/T of the log. Sampled data cannot
  /// resolve it (within the data it is a fraction of a sample of dead time: a lower order with
  /// another delay), so the order selection skips it as well.
  std::string pole_beyond_nyquist;
  /// The order selection skips this model (not minimal or not resolvable from the samples).
  bool skipped_by_selection() const { return !pole_zero_cancellation.empty() || !pole_beyond_nyquist.empty(); }
  /// Parameter covariance (oe_covariance: {K, p}, {b1, b0, a1, a0} or {b2, b1, b0, a2, a1, a0},
  /// row-major) and the
  /// standard deviations it implies (delta method); NaN where unavailable.
  std::vector<double> covariance;
  double dc_gain_std = 0, bandwidth_std = 0;
  std::vector<std::complex<double>> pole_std;  ///< sd of the real and of the imaginary part of each pole
};

/// Magnitude and phase of a continuous model's ZOH response with dead time at each w, with
/// their standard deviations by the delta method from the parameter covariance; the band is
/// value +- z sd with z = Phi^-1(0.995) (99 %).
struct BodeBand {
  std::vector<double> omega, magnitude, magnitude_std, phase_deg, phase_std_deg;
  double z = 0;
};
BodeBand bode_band(const ContinuousSummary& model, const std::vector<double>& omega, double sample_time,
                   int delay);

enum class IdentStatus { kOk, kWarning };

struct OrderCandidate {
  std::string family;  ///< "fir" or "continuous"
  int order = 0;       ///< FIR: taps (lags 0..order-1); continuous: 1, 2 or 3
  int delay = 0;       ///< continuous: dead time in samples (beyond the ZOH step); FIR: 0
  int parameters = 0;  ///< k
  double sse = 0, aic = 0, fpe = 0;
};

struct ActuatorIdentResult {
  IdentStatus status = IdentStatus::kOk;
  std::vector<std::string> warnings;  ///< e.g. the band where coherence is low
  double sample_time = 0;             ///< s
  std::size_t samples = 0;
  int delay_samples = 0;              ///< dead time of the selected model (log samples)
  std::vector<double> delay_sse;      ///< second-order output-error SSE per tried dead time
  CrossSpectrum spectrum;
  std::vector<std::pair<double, double>> low_coherence_bands;  ///< [w_lo, w_hi] rad/s
  Excitation excitation;         ///< persistence of excitation of the input (order tested: max(taps, 6))
  double coherent_fraction = 0;  ///< share of the bins above DC with coherence >= the threshold
  /// True when at least one model is accepted.
  bool any_accepted() const { return fir.accepted || first.accepted || second.accepted || third.accepted; }
  FirSummary fir;
  ContinuousSummary first, second, third;
  std::vector<OrderCandidate> candidates;  ///< 5b: every FIR length and (order, dead time) tried
  int best_fir = -1, best_continuous = -1;  ///< indices into candidates of the AIC minima
  /// The selected continuous model (5b): the order of candidates[best_continuous] (0 if none).
  int selected_order() const;
  /// The summary of continuous order m (1..3).
  const ContinuousSummary& continuous(int order) const;
  ContinuousSummary& continuous(int order);
};

/// Runs steps 1-5 on equally spaced samples. Throws InputError for unusable data (lengths,
/// too short, constant input), ComputationError if a fit fails.
ActuatorIdentResult identify_actuator(const std::vector<double>& u, const std::vector<double>& y,
                                      double sample_time, const ActuatorIdentOptions& options = {});

struct ValidationFits {
  double fir = 0, first = 0, second = 0, third = 0;  ///< fit percent of each model on the other data
};

/// The order a model file gets when none is forced (5b), one for all joints' logs: the
/// continuous order m minimising the sum over the joints of min over d of AIC(m, d) (independent
/// logs: the log-likelihoods add, and so do their AICs), among the orders whose model every joint
/// accepted (item 7) without a pole-zero cancellation (if there is none, among every order); 0 if there is no continuous
/// candidate. For one joint whose AIC-best model is accepted it is selected_order().
int select_common_order(const std::vector<const ActuatorIdentResult*>& joints);
/// Simulates each identified model (with its dead time) on another log.
ValidationFits validate_actuator(const ActuatorIdentResult& r, const std::vector<double>& u,
                                 const std::vector<double>& y);
/// Held-out validation on the tail of the same log: each model is simulated over the whole
/// input u (so its state at sample `first` follows from the inputs before it, as it would in the
/// log: output error uses no measured output) and the fit is computed on samples first..end.
ValidationFits validate_actuator_tail(const ActuatorIdentResult& r, const std::vector<double>& u,
                                      const std::vector<double>& y, std::size_t first);
/// Rejects (accepted = false, reason appended) every model that fits worse than the mean on the
/// validation data; returns true if it rejected any.
bool reject_on_validation(ActuatorIdentResult& r, const ValidationFits& v);

/// The automatic held-out split: the first round((1 - fraction) N) samples estimate, the rest
/// validate (as MATLAB users split ze/zv). Returns 0 (no split) when fraction is 0 or either part
/// would be too short (estimation below min_estimation, validation below min_validation).
std::size_t holdout_split(std::size_t samples, double fraction, std::size_t min_estimation,
                          std::size_t min_validation);

// ---- logs ----

/// Where the sample time comes from: a time column (checked to increase at a regular step) or
/// a given value (then no time column is read).
struct TimeBase {
  std::string column;          ///< empty: "time", else "t" (CsvReader::time_column)
  double sample_time = 0;   ///< s; > 0 overrides the column
  double tolerance = 0.01;  ///< allowed relative deviation of each time step from the mean step
  double unit = 1.0;        ///< seconds per unit of the time column (--time-unit: 1, 1e-3, 1e-6, 1e-9)
  /// > 0 [s]: put the log on the uniform grid t0, t0 + T, ... <= t_end by linear interpolation
  /// of every column between the two neighbouring samples (jittered time stamps are then no
  /// reason to refuse); 0: the time steps must be regular within `tolerance`.
  double resample = 0;
};

/// Plausible sample times [s]: a log outside this range has the wrong --time-unit (or none).
inline constexpr double kMinSampleTime = 1e-6, kMaxSampleTime = 10.0;

struct ActuatorChannel {
  std::string input_column, output_column;
  std::vector<double> input, output;
};

struct ActuatorLog {
  std::string file;
  double sample_time = 0;
  std::size_t rows = 0;
  // Sampling as logged (with a time column): the median step and max |dt - median| [s].
  double median_step = 0, max_step_deviation = 0;
  std::size_t logged_rows = 0;  ///< rows before resampling
  bool resampled = false;
  std::vector<ActuatorChannel> channels;
};

/// Reads (input, output) column pairs and the time base from a CSV log. InputError naming the
/// file, line and column for: missing columns, bad cells, NaN (CsvReader), a time column that
/// does not increase or has an irregular step, fewer than `min_rows` rows, a constant input or
/// output column.
/// `threads`: CSV parsing threads (0 = all cores; the result is the same for any count).
ActuatorLog read_actuator_log(const std::string& path,
                              const std::vector<std::pair<std::string, std::string>>& columns,
                              const TimeBase& time, std::size_t min_rows, unsigned threads = 0,
                              NonFinitePolicy nan = NonFinitePolicy::kError);

}  // namespace teletune::ident
