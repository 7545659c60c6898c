#include "experiments_common.hpp"

#include <random>

#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------------------ 8 differentiators
ExperimentResult differentiators(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "differentiators";
  e.title = "Differentiator comparison on f = sin t + 0.01 cos 10t";
  e.reference = "thesis App. A.4, (A.7)-(A.13), Table A.2";
  const double T = 0.004, dur = 10.0 * o.duration_scale, t_conv = std::min(1.0, 0.5 * dur);
  const double noise_power = 1e-5;  // band-limited white noise block: variance = power / sample time
  const double sd = std::sqrt(noise_power / T);
  const char* names[] = {"low_bandwidth", "high_bandwidth", "levant_1", "levant_2"};
  const char* thesis[2][4] = {{"0.4975", "0.0100", "0.0184", "0.0026"}, {"0.5033", "4.5472", "0.1745", "0.1635"}};
  double rmsv[2][4], rms_a1[2][2];
  tc::LevantConfig a1c{1, 10.0, T, 1, {1.1, 1.5, 0, 0, 0, 0}}, a2c{2, 10.0, T, 1, {1.1, 2.0, 5.0, 0, 0, 0}};  // Table A.1
  for (int noisy = 0; noisy < 2; ++noisy) {
    tc::DirtyDerivative lf({1.0, T}), hf({100.0, T});
    tc::LevantDifferentiator l1({1, 10.0, T, 1, {}}), l2({2, 10.0, T, 1, {}}), t1(a1c), t2(a2c);
    std::mt19937 rng(42);
    std::normal_distribution<double> nd(0.0, sd);
    Run run;
    run.name = noisy ? "noise" : "no_noise";
    Trace& tr = run.trace;
    for (const char* c : {"t", "f", "df", "low_bandwidth", "high_bandwidth", "levant_1", "levant_2", "levant_1_table_a1",
                          "levant_2_table_a1"})
      tr.add(c);
    const long N = static_cast<long>(std::floor(dur / T + 1e-9)) + 1;
    for (long k = 0; k < N; ++k) {
      const double t = static_cast<double>(k) * T;
      const double f = std::sin(t) + 0.01 * std::cos(10 * t) + (noisy ? nd(rng) : 0.0);  // (A.7)
      lf.step(f);
      hf.step(f);
      l1.step(f);
      l2.step(f);
      t1.step(f);
      t2.step(f);
      tr["t"].push_back(t);
      tr["f"].push_back(f);
      tr["df"].push_back(std::cos(t) - 0.1 * std::sin(10 * t));  // (A.8)
      tr["low_bandwidth"].push_back(lf.derivative());
      tr["high_bandwidth"].push_back(hf.derivative());
      tr["levant_1"].push_back(l1.estimate(1));
      tr["levant_2"].push_back(l2.estimate(1));
      tr["levant_1_table_a1"].push_back(t1.estimate(1));
      tr["levant_2_table_a1"].push_back(t2.estimate(1));
    }
    for (int i = 0; i < 4; ++i) {
      rmsv[noisy][i] = rms_window(tr, diff(tr[names[i]], tr["df"]), t_conv, dur);  // (A.13)
      run.metrics[std::string("rms_") + names[i]] = rmsv[noisy][i];
      run.metrics[std::string("rms_from_0_") + names[i]] = rms_window(tr, diff(tr[names[i]], tr["df"]), 0.0, dur);
    }
    for (int i = 0; i < 2; ++i) {
      const char* nm = i ? "levant_2_table_a1" : "levant_1_table_a1";
      rms_a1[noisy][i] = rms_window(tr, diff(tr[nm], tr["df"]), t_conv, dur);
      run.metrics[std::string("rms_") + nm] = rms_a1[noisy][i];
    }
    run.verdict_reason = "open loop";
    e.runs.push_back(std::move(run));
  }
  e.setup =
      "f(t) = sin t + 0.01 cos 10t sampled at 4 ms for 10 s; RMS (A.13) of the first-derivative estimate against "
      "(A.8) over 1-10 s, after the differentiators' convergence transient from a zero derivative state (the RMS from "
      "t = 0 is in rms_from_0_*). Linear: Tustin dirty derivatives with pole 1 rad/s (A.10) and 100 rad/s (A.9). "
      "Levant: orders 1 and 2 with L = 10 and Levant's standard coefficients (levant.hpp), and with Table A.1's "
      "printed ones, state started at z0 = f(0), derivatives 0. Noise: Simulink 'band-limited white "
      "noise' of power 1e-5 at 4 ms, i.e. white Gaussian with variance 1e-5/0.004 (sd 0.05), seed 42.";
  for (int i = 0; i < 4; ++i)
    e.table.push_back({std::string("RMS error, ") + names[i] + ", no noise / noise", std::string(thesis[0][i]) + " / " + thesis[1][i],
                       g4(rmsv[0][i]) + " / " + g4(rmsv[1][i]), ""});
  for (int i = 0; i < 2; ++i)
    e.table.push_back({std::string("RMS error, ") + names[2 + i] + " with Table A.1's printed coefficients, no noise / noise",
                       std::string(thesis[0][2 + i]) + " / " + thesis[1][2 + i],
                       g4(rms_a1[0][i]) + " / " + g4(rms_a1[1][i]), i ? "rows 1.1, 2, 5" : "rows 1.1, 1.5"});
  e.claims.push_back({"without noise: Levant 2 < high-bandwidth ~ Levant 1 << low-bandwidth",
                      rmsv[0][3] < rmsv[0][2] && rmsv[0][2] < 0.1 * rmsv[0][0] && rmsv[0][1] < 0.1 * rmsv[0][0], ""});
  e.claims.push_back({"with noise: the high-bandwidth filter is worst; both Levant differentiators beat both linear filters",
                      rmsv[1][1] > std::max({rmsv[1][0], rmsv[1][2], rmsv[1][3]}) &&
                          std::max(rmsv[1][2], rmsv[1][3]) < std::min(rmsv[1][0], rmsv[1][1]),
                      ""});
  e.plots = {PlotSpec{"derivative estimates, no noise", "t [s]", "-",
                      {{0, "df", "exact", "t", true}, {0, "low_bandwidth", "low bw"}, {0, "high_bandwidth", "high bw"}, {0, "levant_1", "Levant 1"}, {0, "levant_2", "Levant 2"}}, {}},
             PlotSpec{"derivative estimates, noise", "t [s]", "-",
                      {{1, "levant_1", "Levant 1"}, {1, "levant_2", "Levant 2"}, {1, "low_bandwidth", "low bw"}, {1, "df", "exact", "t", true}}, {}}};
  e.deviations = fmt::format(
      "RMS over {}-{} s: from t = 0 the Levant estimates start at zero derivative and their convergence transient "
      "dominates (rms_from_0_*). Linear filters against Table A.2: low {} vs 0.4975, high {} vs 0.0100; with noise "
      "high {} vs 4.5472. Levant with its published coefficients: order 1 is {}x the thesis's error without noise, "
      "order 2 {}x; with noise {}x and {}x. Table A.1 prints, for order 1, Levant's two coefficients in the opposite "
      "order (1.1 on the square-root row); its order-2 set (1.1, 2, 5) is not a permutation of Levant's (2, 1.5, "
      "1.1). Run with Table A.1's printed values (LevantConfig::row_lambda): order 1 {}x and order 2 {}x the "
      "thesis's error without noise, {}x and {}x with noise. Discretisation: levant.hpp's explicit Euler with the "
      "Taylor terms of the integrator chain (Livne & Levant 2014), not the thesis's plain Euler (not run here)",
      num(t_conv), num(dur), g4(rmsv[0][0]), g4(rmsv[0][1]), g4(rmsv[1][1]), g4(rmsv[0][2] / 0.0184),
      g4(rmsv[0][3] / 0.0026), g4(rmsv[1][2] / 0.1745), g4(rmsv[1][3] / 0.1635), g4(rms_a1[0][0] / 0.0184),
      g4(rms_a1[0][1] / 0.0026), g4(rms_a1[1][0] / 0.1745), g4(rms_a1[1][1] / 0.1635));
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
