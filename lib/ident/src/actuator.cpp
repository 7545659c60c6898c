#include "teletune/ident/actuator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"

namespace teletune::ident {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<double> residual(const std::vector<double>& y, const std::vector<double>& yhat) {
  std::vector<double> e(y.size());
  for (std::size_t k = 0; k < y.size(); ++k) e[k] = y[k] - yhat[k];
  return e;
}

ContinuousSummary summarise(const OeFitResult& f, const std::vector<double>& u,
                            const std::vector<double>& y, double Ts, int delay,
                            const ResidualOptions& ro) {
  ContinuousSummary s;
  s.tf = f.tf;
  s.delay = delay;
  s.poles = f.tf.poles();
  s.dc_gain = f.tf.dc_gain();
  s.bandwidth_3db = f.tf.bandwidth_3db();
  const std::vector<double> yhat = f.tf.simulate_zoh(u, Ts, delay);
  s.fit_percent = fit_percent(y, yhat);
  s.residuals = analyse_residuals(u, residual(y, yhat), ro);
  s.covariance = oe_covariance(u, y, Ts, delay, f.tf);
  s.dc_gain_std = delta_method_std(f.tf, s.covariance, [](const ContinuousTf& g) { return g.dc_gain(); });
  s.bandwidth_std = delta_method_std(f.tf, s.covariance, [](const ContinuousTf& g) { return g.bandwidth_3db(); });
  for (std::size_t i = 0; i < s.poles.size(); ++i) {
    // Poles sorted by imaginary part descending in every perturbed model too, so index i follows pole i.
    const double re = delta_method_std(f.tf, s.covariance, [i](const ContinuousTf& g) { return g.poles()[i].real(); });
    const double im = delta_method_std(f.tf, s.covariance, [i](const ContinuousTf& g) { return g.poles()[i].imag(); });
    s.pole_std.emplace_back(re, im);
  }
  s.converged = f.converged;
  s.iterations = f.iterations;
  return s;
}

/// Zeros of a numerator of degree <= 2 (descending coefficients; leading zeros dropped).
std::vector<std::complex<double>> zeros_of(std::vector<double> n) {
  while (!n.empty() && n.front() == 0.0) n.erase(n.begin());
  if (n.size() == 2) return {std::complex<double>(-n[1] / n[0], 0.0)};
  if (n.size() == 3) {
    const std::complex<double> d = std::sqrt(std::complex<double>(n[1] * n[1] - 4 * n[0] * n[2]));
    return {(-n[1] + d) / (2 * n[0]), (-n[1] - d) / (2 * n[0])};
  }
  return {};
}

/// A pole-zero cancellation: a zero within kCancellation |p| of a pole p. Such a model is not
/// minimal: within the data it is the model of one order less (the overfits AIC lets through on
/// seeded first- and second-order logs are of this kind: a lightly damped pair with zeros 0.01 %
/// away, or a real pole with a zero 2 % away), so the order selection skips it.
constexpr double kCancellation = 0.05;
std::string cancellation(const ContinuousSummary& cs) {
  for (std::complex<double> p : cs.poles)
    for (std::complex<double> z : zeros_of(cs.tf.num))
      if (std::isfinite(std::abs(p)) && std::abs(p - z) < kCancellation * std::abs(p))
        return fmt::format("pole {:.5g}{:+.5g}j and zero {:.5g}{:+.5g}j within {:g} % of |pole|", p.real(), p.imag(),
                           z.real(), z.imag(), 100 * kCancellation);
  return {};
}

void reject(bool& accepted, std::string& reason, const std::string& why) {
  accepted = false;
  reason += (reason.empty() ? "" : "; ") + why;
}

/// The rejections common to every model: fit below the mean's, parameters the input cannot excite.
void check_model(bool& accepted, std::string& reason, double fit, int params, const std::string& what,
                 const Excitation& ex) {
  if (std::isfinite(fit) && fit < 0)
    reject(accepted, reason, fmt::format("it fits worse than the mean (fit {:.4g} %)", fit));
  else if (!std::isfinite(fit) && accepted)
    reject(accepted, reason, "its fit is not finite");
  if (ex.pe_order < std::min(params, ex.tested))
    reject(accepted, reason,
           fmt::format("the input is persistently exciting of order {} only, the {} has {} parameters "
                       "(excite more frequencies: noise, a chirp or a multisine)",
                       ex.pe_order, what, params));
}

bool is_constant(const std::vector<double>& v) {
  if (v.empty()) return true;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *lo == *hi;
}

/// The named column of t: moved out when no other channel reads it, else copied (a 1e7-row log
/// must not hold its columns twice).
std::vector<double> take_column(CsvTable& t, const std::string& name,
                                const std::vector<std::pair<std::string, std::string>>& channels) {
  std::size_t uses = 0;
  for (const auto& [in, out] : channels) uses += (in == name) + (out == name);
  (void)t.column(name);  // throws if it was not read
  const auto k = static_cast<std::size_t>(std::find(t.names.begin(), t.names.end(), name) - t.names.begin());
  if (uses > 1) return t.columns[k];
  return std::move(t.columns[k]);
}

}  // namespace

void ActuatorIdentOptions::validate() const {
  welch.validate();
  fit.validate();
  residuals.validate();
  if (fir_max_taps < 0 || fir_max_taps > 1000)
    throw UsageError(fmt::format("FIR lengths for AIC {} must be in 0..1000", fir_max_taps));
  if (fir_taps < 1 || fir_taps > 1000)
    throw UsageError(fmt::format("--fir-taps {} must be in 1..1000", fir_taps));
  if (max_delay < 0 || max_delay > 1000)
    throw UsageError(fmt::format("--max-delay {} must be in 0..1000", max_delay));
  if (fixed_delay > 1000) throw UsageError(fmt::format("--delay {} must be at most 1000", fixed_delay));
  if (!(pe_rank_tolerance > 0 && pe_rank_tolerance < 1))
    throw UsageError(fmt::format("excitation rank tolerance {} must be in (0, 1)", pe_rank_tolerance));
  if (!(fir_band_power > 0 && fir_band_power <= 1))
    throw UsageError(fmt::format("FIR band power fraction {} must be in (0, 1]", fir_band_power));
  if (!(fir_gain_ratio_limit >= 1) || !std::isfinite(fir_gain_ratio_limit))
    throw UsageError(fmt::format("FIR gain ratio limit {} must be finite and >= 1", fir_gain_ratio_limit));
  if (!(coherence_threshold >= 0 && coherence_threshold <= 1))
    throw UsageError(fmt::format("coherence threshold {} must be in [0, 1]", coherence_threshold));
}

ActuatorIdentResult identify_actuator(const std::vector<double>& u, const std::vector<double>& y,
                                      double Ts, const ActuatorIdentOptions& opt) {
  opt.validate();
  if (!(Ts > 0) || !std::isfinite(Ts))
    throw UsageError(fmt::format("sample time {} s must be positive", Ts));
  if (u.size() != y.size())
    throw InputError({}, fmt::format("input and output lengths differ ({} and {})", u.size(), y.size()));
  if (u.size() < opt.welch.segment_length)
    throw InputError({}, fmt::format("{} samples are fewer than one Welch segment ({})", u.size(),
                                     opt.welch.segment_length));
  if (is_constant(u)) throw InputError({}, "the input is constant: nothing to identify");
  if (is_constant(y)) throw InputError({}, "the output is constant: nothing to identify");

  ActuatorIdentResult r;
  r.sample_time = Ts;
  r.samples = u.size();

  // 1. Dead time per continuous order: argmin of its output-error residual.
  int dm[4] = {0, 0, 0, 0};  // d_m, m = 1..3
  if (opt.fixed_delay >= 0) {
    dm[1] = dm[2] = dm[3] = opt.fixed_delay;
  } else {
    OeFitOptions quick = opt.fit;
    quick.multi_start = false;
    double best[4] = {0, kInf, kInf, kInf};
    for (int d = 0; d <= opt.max_delay; ++d) {
      check_interrupted();
      if (opt.progress)
        opt.progress(fmt::format("dead-time search: d = {} ({} of {})", d, d + 1, opt.max_delay + 1));
      for (int m : {2, 1, 3}) {
        double sse = kInf;
        try {
          sse = fit_output_error(u, y, Ts, d, m, quick).sse;
        } catch (const ComputationError&) {
        }
        if (m == 2) r.delay_sse.push_back(sse);
        if (std::isfinite(sse)) r.candidates.push_back({"continuous", m, d, 2 * m, sse, 0, 0});
        if (sse < best[m]) {
          best[m] = sse;
          dm[m] = d;
        }
      }
    }
    if (!std::isfinite(best[2]))
      throw ComputationError("dead-time search: no output-error fit succeeded for any delay");
    for (int m : {1, 3})
      if (!std::isfinite(best[m])) dm[m] = dm[2];
  }
  // The FIR's length (d + fir_taps, as (6.10)) and the excitation order use the second-order
  // dead time, as before the order selection: they do not depend on which order AIC selects.
  const int d = dm[2];
  r.delay_samples = d;  // until the selection below

  // 2. Empirical response and coherence (6.8)-(6.9).
  if (opt.progress) opt.progress("Welch estimate and FIR");
  r.spectrum = welch_cross_spectrum(u, y, Ts, opt.welch);
  {
    const auto& c = r.spectrum.coherence;
    std::size_t low = 0;
    for (std::size_t k = 1; k < c.size(); ++k) {
      if (c[k] < opt.coherence_threshold) {
        ++low;
        const double w = r.spectrum.omega[k];
        if (!r.low_coherence_bands.empty() && r.low_coherence_bands.back().second == r.spectrum.omega[k - 1])
          r.low_coherence_bands.back().second = w;
        else
          r.low_coherence_bands.emplace_back(w, w);
      }
    }
    if (low > 0) {
      std::string bands;
      for (std::size_t i = 0; i < r.low_coherence_bands.size() && i < 4; ++i)
        bands += fmt::format("{}{:.4g}-{:.4g}", i ? ", " : "", r.low_coherence_bands[i].first,
                             r.low_coherence_bands[i].second);
      if (r.low_coherence_bands.size() > 4) bands += ", ...";
      r.warnings.push_back(fmt::format(
          "coherence below {} in {} of {} frequency bins ({} rad/s): the empirical response is "
          "unreliable there (little excitation or much noise)",
          opt.coherence_threshold, low, c.size() - 1, bands));
    }
  }

  // 3. FIR (6.10).
  ExcitationOptions eo;
  eo.order = std::max(d + opt.fir_taps, 6);
  eo.rank_tolerance = opt.pe_rank_tolerance;
  r.excitation = persistence_of_excitation(u, eo);
  try {
    r.fir.model = fit_fir(u, y, 0, d + opt.fir_taps);
    r.fir.delay_samples = std::max(0, r.fir.model.first_significant_lag(normal_quantile(0.995)));
    r.fir.dc_gain = r.fir.model.dc_gain();
    const std::vector<double> yhat = r.fir.model.simulate(u);
    r.fir.fit_percent = fit_percent(y, yhat);
    r.fir.residuals = analyse_residuals(u, residual(y, yhat), opt.residuals);
  } catch (const ComputationError& e) {
    r.fir.model.delay = 0;
    r.fir.dc_gain = r.fir.fit_percent = std::numeric_limits<double>::quiet_NaN();
    reject(r.fir.accepted, r.fir.reason, fmt::format("the fit failed: {}", e.what()));
  }
  if (r.fir.accepted) {
    // Item 7, taps that explode: the FIR's peak gain against its gain where the input has power.
    // The FIR has no intercept, so the input's mean excites its DC gain too; the Welch segments
    // are detrended, so its power (mean^2 over one bin: mean^2 / df) is passed on its own.
    double mean_density = 0;
    if (opt.welch.detrend_mean && r.spectrum.omega.size() > 1) {
      double mean = 0;
      for (double v : u) mean += v;
      mean /= static_cast<double>(u.size());
      const double df = (r.spectrum.omega[1] - r.spectrum.omega[0]) / (2 * std::numbers::pi);
      mean_density = mean * mean / df;
    }
    const FirGainCheck& g = r.fir.gain_check =
        fir_gain_check(r.fir.model, r.spectrum.omega, r.spectrum.Sxx, Ts, opt.fir_band_power, mean_density);
    if (!(g.ratio <= opt.fir_gain_ratio_limit)) {
      std::string taps, band;
      const auto& h = r.fir.model.taps;
      for (std::size_t i = 0; i < h.size() && i < 8; ++i) taps += fmt::format("{}{:.3g}", i ? ", " : "", h[i]);
      if (h.size() > 8) taps += ", ...";
      for (std::size_t i = 0; i < g.excited_band.size() && i < 3; ++i)
        band += fmt::format("{}{:.3g}-{:.3g}", i ? ", " : "", g.excited_band[i].first, g.excited_band[i].second);
      if (g.excited_band.size() > 3) band += ", ...";
      reject(r.fir.accepted, r.fir.reason,
             fmt::format("the taps explode (ill-conditioned: taps [{}], sum |h| = {:.3g} for a DC gain of {:.3g}): "
                         "the FIR's gain reaches {:.3g} at {:.4g} rad/s, {:.3g} times its largest gain {:.3g} over "
                         "the band that holds {:g} % of the input's power ({} rad/s), where the data determine it; "
                         "expected at most {:g} times (excite the frequencies where it peaks, or use a continuous "
                         "model)",
                         taps, g.l1_norm, r.fir.dc_gain, g.peak_gain, g.peak_omega, g.ratio, g.excited_gain,
                         100 * opt.fir_band_power, band, opt.fir_gain_ratio_limit));
    }
  }
  check_model(r.fir.accepted, r.fir.reason, r.fir.fit_percent, d + opt.fir_taps,
              fmt::format("{}-tap FIR", d + opt.fir_taps), r.excitation);

  // 4. Continuous models by output error on the ZOH discretisation (6.11)-(6.12), order 3 beside.
  static const char* const kWhat[4] = {"", "first-order model K/(s+p)", "second-order model", "third-order model"};
  for (int order : {1, 2, 3}) {
    if (opt.progress) opt.progress(fmt::format("{} output-error fit", order == 1 ? "first-order" : order == 2 ? "second-order" : "third-order"));
    ContinuousSummary& cs = r.continuous(order);
    const int dd = dm[order];
    try {
      OeFitResult f = fit_output_error(u, y, Ts, dd, order, opt.fit);
      if (order == 3 && r.second.accepted && r.second.tf.order() == 2) {
        // Also start from the second-order fit with a fast real pole P/(s + P) in series (P = 4
        // and 10 times the fastest pole's magnitude): the nested model the data already support,
        // so the order-3 fit does not end in a worse basin than order 2 reached.
        double wmax = 0;
        for (auto p : r.second.poles) wmax = std::max(wmax, std::abs(p));
        for (double k : {4.0, 10.0}) {
          const double P = k * wmax;
          const auto& n2 = r.second.tf.num;
          const auto& d2 = r.second.tf.den;
          if (!(P > 0) || !std::isfinite(P)) continue;
          const ContinuousTf start = third_order(0.0, P * n2[0], P * n2[1], d2[1] + P, d2[2] + P * d2[1], P * d2[2]);
          try {
            OeFitResult g = fit_output_error_from(u, y, Ts, dd, start, opt.fit);
            if (g.sse < f.sse) f = g;
          } catch (const Error&) {
          }
        }
      }
      cs = summarise(f, u, y, Ts, dd, opt.residuals);
      cs.accepted = true;
    } catch (const ComputationError& e) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      cs.tf = order == 1   ? first_order(nan, nan)
              : order == 2 ? second_order(nan, nan, nan, nan)
                           : third_order(nan, nan, nan, nan, nan, nan);
      cs.delay = dd;
      cs.poles.assign(static_cast<std::size_t>(order), {nan, nan});
      cs.dc_gain = cs.bandwidth_3db = cs.fit_percent = nan;
      cs.converged = false;
      reject(cs.accepted, cs.reason, fmt::format("the fit failed: {}", e.what()));
    }
    check_model(cs.accepted, cs.reason, cs.fit_percent, 2 * order, kWhat[order], r.excitation);
  }
  // 5b. Order selection table: the final (multi-start) fit replaces its quick candidate when
  // lower, or is the candidate (with --delay, no search ran).
  for (int order : {1, 2, 3}) {
    const ContinuousSummary& cs = r.continuous(order);
    if (!std::isfinite(cs.fit_percent)) continue;
    const std::vector<double> yhat = cs.tf.simulate_zoh(u, Ts, cs.delay);
    double sse = 0;
    for (std::size_t k = 0; k < y.size(); ++k) sse += (y[k] - yhat[k]) * (y[k] - yhat[k]);
    auto it = std::find_if(r.candidates.begin(), r.candidates.end(), [&](const OrderCandidate& c) {
      return c.family == "continuous" && c.order == order && c.delay == cs.delay;
    });
    if (it == r.candidates.end())
      r.candidates.push_back({"continuous", order, cs.delay, 2 * order, sse, 0, 0});
    else
      it->sse = std::min(it->sse, sse);
  }
  {
    const int lmax = opt.fir_max_taps > 0 ? opt.fir_max_taps : std::min(64, std::max(2 * (d + opt.fir_taps), 12));
    for (int L = 1; L <= lmax; ++L) {
      check_interrupted();
      try {
        const FirModel m = fit_fir(u, y, 0, L);
        const std::vector<double> yhat = m.simulate(u);
        double sse = 0;
        for (std::size_t k = 0; k < y.size(); ++k) sse += (y[k] - yhat[k]) * (y[k] - yhat[k]);
        r.candidates.push_back({"fir", L, 0, L, sse, 0, 0});
      } catch (const Error&) {
        break;  // rank deficient or too short from here on
      }
    }
    const double N = static_cast<double>(y.size());
    for (int m = 1; m <= 3; ++m) {
      ContinuousSummary& cs = r.continuous(m);
      cs.pole_zero_cancellation = cancellation(cs);
      const double nyquist = std::numbers::pi / r.sample_time;
      for (std::complex<double> p : cs.poles)
        if (std::isfinite(std::abs(p)) && std::abs(p) > nyquist) {
          cs.pole_beyond_nyquist = fmt::format("pole {:.5g}{:+.5g}j faster than the Nyquist frequency {:.5g} rad/s",
                                               p.real(), p.imag(), nyquist);
          break;
        }
    }
    int any_continuous = -1;  // the AIC minimum ignoring cancellations (used if every order has one)
    for (std::size_t i = 0; i < r.candidates.size(); ++i) {
      auto& c = r.candidates[i];
      const double V = std::max(c.sse, std::numeric_limits<double>::min()) / N, k = c.parameters;
      c.aic = N * std::log(V) + 2 * k;
      c.fpe = k < N ? V * (1 + k / N) / (1 - k / N) : std::numeric_limits<double>::infinity();
      if (c.family == "continuous" &&
          (any_continuous < 0 || c.aic < r.candidates[static_cast<std::size_t>(any_continuous)].aic))
        any_continuous = static_cast<int>(i);
      if (c.family == "continuous" && r.continuous(c.order).skipped_by_selection()) continue;
      int& best = c.family == "fir" ? r.best_fir : r.best_continuous;
      if (best < 0 || c.aic < r.candidates[static_cast<std::size_t>(best)].aic) best = static_cast<int>(i);
    }
    if (r.best_continuous < 0) r.best_continuous = any_continuous;
    // The selected model is the best candidate's order at its own dead time d_m; its final fit
    // is at that d_m (the candidate's SSE is the minimum over d for its order, so the AIC
    // minimum over (m, d) lies at d = d_m).
    if (r.best_continuous >= 0) r.delay_samples = r.continuous(r.selected_order()).delay;
  }
  {
    const auto& c = r.spectrum.coherence;
    std::size_t good = 0;
    for (std::size_t k = 1; k < c.size(); ++k) good += c[k] >= opt.coherence_threshold;
    r.coherent_fraction = c.size() > 1 ? static_cast<double>(good) / static_cast<double>(c.size() - 1) : 0.0;
  }
  for (const auto* m : {&r.fir.reason, &r.first.reason, &r.second.reason})
    if (!m->empty())
      r.warnings.push_back(fmt::format("{} model rejected: {}",
                                       m == &r.fir.reason ? "FIR" : m == &r.first.reason ? "first-order" : "second-order",
                                       *m));
  // The third-order candidate is over-parameterised on most actuators (a near pole-zero
  // cancellation, a flat valley the iterations wander along): its rejection and an unconverged
  // fit are warnings only when it is the selected model (its JSON says so in any case).
  const bool third_selected = r.selected_order() == 3;
  if (third_selected && !r.third.reason.empty())
    r.warnings.push_back(fmt::format("third-order model rejected: {}", r.third.reason));
  if (!r.first.converged)
    r.warnings.push_back("first-order fit stopped before convergence (iteration limit)");
  if (!r.second.converged)
    r.warnings.push_back("second-order fit stopped before convergence (iteration limit)");
  if (third_selected && !r.third.converged)
    r.warnings.push_back("third-order fit stopped before convergence (iteration limit)");
  if (opt.fixed_delay < 0 && d == opt.max_delay)
    r.warnings.push_back(fmt::format(
        "the dead time found is the largest one tried ({} samples): raise the maximum delay", d));
  if (!r.warnings.empty()) r.status = IdentStatus::kWarning;
  return r;
}

ValidationFits validate_actuator(const ActuatorIdentResult& r, const std::vector<double>& u,
                                 const std::vector<double>& y) {
  if (u.size() != y.size() || u.empty())
    throw InputError({}, "validation data: input and output must have the same, non-zero length");
  ValidationFits v;
  v.fir = r.fir.model.taps.empty() ? std::numeric_limits<double>::quiet_NaN() : fit_percent(y, r.fir.model.simulate(u));
  v.first = fit_percent(y, r.first.tf.simulate_zoh(u, r.sample_time, r.first.delay));
  v.second = fit_percent(y, r.second.tf.simulate_zoh(u, r.sample_time, r.second.delay));
  v.third = fit_percent(y, r.third.tf.simulate_zoh(u, r.sample_time, r.third.delay));
  return v;
}

BodeBand bode_band(const ContinuousSummary& m, const std::vector<double>& omega, double Ts, int delay) {
  BodeBand b;
  b.z = normal_quantile(0.995);
  b.omega = omega;
  const auto H = m.tf.response_zoh(omega, Ts, delay);
  for (std::size_t k = 0; k < omega.size(); ++k) {
    const std::vector<double> w1 = {omega[k]};
    const double ph0 = std::arg(H[k]);
    b.magnitude.push_back(std::abs(H[k]));
    b.phase_deg.push_back(ph0 * 180 / std::numbers::pi);
    b.magnitude_std.push_back(delta_method_std(
        m.tf, m.covariance, [&](const ContinuousTf& g) { return std::abs(g.response_zoh(w1, Ts, delay)[0]); }));
    // The phase relative to the nominal one (no wrap between the perturbed evaluations).
    b.phase_std_deg.push_back(180 / std::numbers::pi * delta_method_std(m.tf, m.covariance, [&](const ContinuousTf& g) {
      return std::arg(g.response_zoh(w1, Ts, delay)[0] / H[k]);
    }));
  }
  return b;
}

ValidationFits validate_actuator_tail(const ActuatorIdentResult& r, const std::vector<double>& u,
                                      const std::vector<double>& y, std::size_t first) {
  if (u.size() != y.size() || first >= u.size())
    throw InputError({}, "held-out validation: the validation part is empty");
  const auto tail = [&](const std::vector<double>& v) {
    return std::vector<double>(v.begin() + static_cast<long>(first), v.end());
  };
  const std::vector<double> yv = tail(y);
  ValidationFits v;
  v.fir = r.fir.model.taps.empty() ? std::numeric_limits<double>::quiet_NaN()
                                   : fit_percent(yv, tail(r.fir.model.simulate(u)));
  v.first = fit_percent(yv, tail(r.first.tf.simulate_zoh(u, r.sample_time, r.first.delay)));
  v.second = fit_percent(yv, tail(r.second.tf.simulate_zoh(u, r.sample_time, r.second.delay)));
  v.third = fit_percent(yv, tail(r.third.tf.simulate_zoh(u, r.sample_time, r.third.delay)));
  return v;
}

bool reject_on_validation(ActuatorIdentResult& r, const ValidationFits& v) {
  bool any = false;
  auto one = [&](bool& accepted, std::string& reason, double fit, const char* name) {
    if (std::isfinite(fit) && fit < 0) {
      reject(accepted, reason, fmt::format("it fits worse than the mean on the validation data (fit {:.4g} %)", fit));
      r.warnings.push_back(fmt::format("{} model rejected: {}", name, reason));
      r.status = IdentStatus::kWarning;
      any = true;
    }
  };
  one(r.fir.accepted, r.fir.reason, v.fir, "FIR");
  one(r.first.accepted, r.first.reason, v.first, "first-order");
  one(r.second.accepted, r.second.reason, v.second, "second-order");
  one(r.third.accepted, r.third.reason, v.third, "third-order");
  return any;
}

int ActuatorIdentResult::selected_order() const {
  return best_continuous >= 0 ? candidates[static_cast<std::size_t>(best_continuous)].order : 0;
}
const ContinuousSummary& ActuatorIdentResult::continuous(int order) const {
  if (order == 1) return first;
  if (order == 2) return second;
  if (order == 3) return third;
  throw UsageError(fmt::format("continuous model of order {}: expected 1, 2 or 3", order));
}
ContinuousSummary& ActuatorIdentResult::continuous(int order) {
  return const_cast<ContinuousSummary&>(std::as_const(*this).continuous(order));
}

int select_common_order(const std::vector<const ActuatorIdentResult*>& joints) {
  double total[4] = {0, 0, 0, 0};
  bool have[4] = {false, !joints.empty(), !joints.empty(), !joints.empty()};
  bool accepted[4] = {false, true, true, true};
  for (const ActuatorIdentResult* r : joints)
    for (int m = 1; m <= 3; ++m) {
      double best = kInf;
      for (const auto& c : r->candidates)
        if (c.family == "continuous" && c.order == m) best = std::min(best, c.aic);
      if (std::isfinite(best))
        total[m] += best;
      else
        have[m] = false;  // an order some joint could not fit is not common to all
      accepted[m] = accepted[m] && r->continuous(m).accepted && !r->continuous(m).skipped_by_selection();
    }
  auto pick = [&](bool only_accepted) {
    int p = 0;
    for (int m = 1; m <= 3; ++m)
      if (have[m] && (!only_accepted || accepted[m]) && (p == 0 || total[m] < total[p])) p = m;
    return p;
  };
  const int p = pick(true);
  return p != 0 ? p : pick(false);
}

std::size_t holdout_split(std::size_t n, double fraction, std::size_t min_est, std::size_t min_val) {
  if (!(fraction > 0 && fraction < 1)) return 0;
  const auto est = static_cast<std::size_t>(std::llround((1.0 - fraction) * static_cast<double>(n)));
  if (est < min_est || est >= n || n - est < min_val) return 0;
  return est;
}

ActuatorLog read_actuator_log(const std::string& path,
                              const std::vector<std::pair<std::string, std::string>>& columns,
                              const TimeBase& time_in, std::size_t min_rows, unsigned threads,
                              NonFinitePolicy nan) {
  CsvReadOptions ro;
  ro.threads = threads;
  ro.nonfinite = nan;
  CsvReader reader(path, ro);
  std::vector<std::string> names;
  const bool use_time_column = !(time_in.sample_time > 0);
  TimeBase time = time_in;
  if (use_time_column) {
    time.column = reader.time_column(time_in.column);
    names.push_back(time.column);
    reader.set_interpolate_by(time.column);  // --nan interpolate: linear in time
  }
  for (const auto& [in, out] : columns) {
    names.push_back(in);
    names.push_back(out);
  }
  // Resolve every column first so a missing one is reported before the data are read.
  for (const auto& n : names) (void)reader.column_index(n);
  auto col_loc = [&](const std::string& name, std::size_t line) {
    return InputLocation(path, line, reader.column_index(name) + 1, name);
  };
  std::vector<std::string> unique;
  for (const auto& n : names)
    if (std::find(unique.begin(), unique.end(), n) == unique.end()) unique.push_back(n);
  CsvTable t = reader.read(unique);

  ActuatorLog log;
  log.file = path;
  log.rows = t.rows();
  if (t.rows() < std::max<std::size_t>(min_rows, 3))
    throw InputError(InputLocation(path), fmt::format(
        "the log has {} data rows, fewer than one Welch segment ({} samples)", t.rows(),
        std::max<std::size_t>(min_rows, 3)));
  if (!(time.unit > 0) || !(time.resample >= 0))
    throw UsageError(fmt::format("time unit {} and resample step {} must be positive", time.unit, time.resample));
  if (!use_time_column && !(time.sample_time >= kMinSampleTime && time.sample_time <= kMaxSampleTime))
    throw UsageError(fmt::format("--sample-time {} s is implausible (outside {:g}..{:g} s)", time.sample_time,
                                 kMinSampleTime, kMaxSampleTime));
  if (time.resample > 0 && !(time.resample >= kMinSampleTime && time.resample <= kMaxSampleTime))
    throw UsageError(fmt::format("--resample {} s is implausible (outside {:g}..{:g} s)", time.resample,
                                 kMinSampleTime, kMaxSampleTime));
  log.logged_rows = t.rows();
  std::vector<double> grid;  // resampling: the uniform times, and per row the interval it falls in
  std::vector<std::size_t> cell;
  std::vector<double> frac;
  if (use_time_column) {
    auto& tcm = t.columns[static_cast<std::size_t>(
        std::find(t.names.begin(), t.names.end(), time.column) - t.names.begin())];
    if (time.unit != 1.0)
      for (double& v : tcm) v *= time.unit;
    const auto& tc = tcm;
    for (std::size_t k = 1; k < tc.size(); ++k)
      if (!(tc[k] > tc[k - 1]))
        throw InputError(col_loc(time.column, t.line_of_row[k]),
                         fmt::format("time does not increase ({} after {})", tc[k], tc[k - 1]));
    // Reference step: the median (one gap must not shift the reference for every other row).
    std::vector<double> steps(tc.size() - 1);
    for (std::size_t k = 1; k < tc.size(); ++k) steps[k - 1] = tc[k] - tc[k - 1];
    std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2), steps.end());
    const double ref = steps[steps.size() / 2];
    log.median_step = ref;
    for (std::size_t k = 1; k < tc.size(); ++k)
      log.max_step_deviation = std::max(log.max_step_deviation, std::abs(tc[k] - tc[k - 1] - ref));
    if (!(ref >= kMinSampleTime && ref <= kMaxSampleTime))
      throw InputError(col_loc(time.column, t.line_of_row[1]),
                       fmt::format("implausible sample time: the median time step is {:.6g} s (outside {:g}..{:g} s); "
                                   "is the time column in another unit (--time-unit ms|us|ns)?",
                                   ref, kMinSampleTime, kMaxSampleTime));
    for (std::size_t k = 1; k < tc.size() && !(time.resample > 0); ++k) {
      const double dt = tc[k] - tc[k - 1];
      if (std::abs(dt - ref) > time.tolerance * ref)
        throw InputError(col_loc(time.column, t.line_of_row[k]),
                         fmt::format("irregular sampling: time step {:.6g} s, the median step is "
                                     "{:.6g} s (tolerance {:g} %); put the log on a uniform grid with --resample T (linear interpolation){}",
                                     dt, ref, 100 * time.tolerance,
                                     t.missing.rows_dropped > 0
                                         ? " (--nan drop removed rows; --nan interpolate keeps the grid)"
                                         : ""));
    }
    log.sample_time = (tc.back() - tc.front()) / static_cast<double>(tc.size() - 1);
    if (time.resample > 0) {
      const double T = time.resample;
      const auto n = static_cast<std::size_t>(std::floor((tc.back() - tc.front()) / T * (1 + 1e-12))) + 1;
      std::size_t j = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const double tk = std::min(tc.front() + static_cast<double>(k) * T, tc.back());
        while (j + 2 < tc.size() && tc[j + 1] < tk) ++j;
        grid.push_back(tk);
        cell.push_back(j);
        frac.push_back(std::clamp((tk - tc[j]) / (tc[j + 1] - tc[j]), 0.0, 1.0));
      }
      if (grid.size() < std::max<std::size_t>(min_rows, 3))
        throw InputError(InputLocation(path), fmt::format("resampled at {} s the log has {} rows, fewer than one "
                                                          "Welch segment ({} samples)",
                                                          T, grid.size(), std::max<std::size_t>(min_rows, 3)));
      log.sample_time = T;
      log.rows = grid.size();
      log.resampled = true;
    }
  } else {
    log.sample_time = time.sample_time;
  }
  for (const auto& [in, out] : columns) {
    ActuatorChannel c;
    c.input_column = in;
    c.output_column = out;
    c.input = take_column(t, in, columns);
    c.output = take_column(t, out, columns);
    if (log.resampled) {  // linear interpolation between the two logged neighbours of each grid time
      for (auto* v : {&c.input, &c.output}) {
        std::vector<double> r(grid.size());
        for (std::size_t k = 0; k < grid.size(); ++k)
          r[k] = (*v)[cell[k]] + frac[k] * ((*v)[cell[k] + 1] - (*v)[cell[k]]);
        *v = std::move(r);
      }
    }
    if (is_constant(c.input))
      throw InputError(col_loc(in, 0), "the input column is constant: nothing excites the filter");
    if (is_constant(c.output))
      throw InputError(col_loc(out, 0), "the output column is constant: nothing to identify");
    log.channels.push_back(std::move(c));
  }
  return log;
}

}  // namespace teletune::ident
