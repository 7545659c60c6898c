#include "experiments_common.hpp"

#include <array>
#include <random>

#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------------------ 8 differentiators
namespace {

// The thesis's discretisation of (A.6): plain explicit Euler, z_i(k+1) = z_i(k) + dt nu_i(k), with
// the same coefficients, start (z_0 = f(0), derivatives 0) and output convention (the estimate at
// t_k is the state integrated up to t_k) as control::LevantDifferentiator, which adds the Taylor
// terms of the integrator chain (for order 1 there are none: the two coincide).
class PlainEulerLevant {
 public:
  explicit PlainEulerLevant(const tc::LevantConfig& c) : n_(c.order), dt_(c.dt) {
    tc::LevantDifferentiator check(c);  // the same validation
    (void)check;
    bool explicit_lambda = false;
    for (int i = 0; i <= n_; ++i) explicit_lambda = explicit_lambda || c.row_lambda[static_cast<std::size_t>(i)] != 0.0;
    for (int i = 0; i <= n_; ++i) {
      const double m = static_cast<double>(n_ + 1 - i);
      const auto iu = static_cast<std::size_t>(i);
      gain_[iu] = (explicit_lambda ? c.row_lambda[iu] : tc::levant_standard_lambda(n_ - i)) * std::pow(c.lipschitz, 1.0 / m);
      power_[iu] = (m - 1.0) / m;
    }
  }
  void step(double f) {
    if (!primed_) {
      z_.fill(0.0);
      z_[0] = f;
      primed_ = true;
    }
    out_ = z_;
    std::array<double, 6> nu{};
    double ref = f;
    for (int i = 0; i <= n_; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      const double e = z_[iu] - ref;
      const double sgn = e > 0.0 ? 1.0 : (e < 0.0 ? -1.0 : 0.0);
      nu[iu] = -gain_[iu] * (i == n_ ? 1.0 : std::pow(std::fabs(e), power_[iu])) * sgn + (i < n_ ? z_[iu + 1] : 0.0);
      ref = nu[iu];
    }
    for (int i = 0; i <= n_; ++i) z_[static_cast<std::size_t>(i)] += dt_ * nu[static_cast<std::size_t>(i)];
  }
  double estimate(int k) const { return out_[static_cast<std::size_t>(k)]; }

 private:
  int n_;
  double dt_;
  std::array<double, 6> gain_{}, power_{}, z_{}, out_{};
  bool primed_ = false;
};

}  // namespace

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
  double rmsv[2][4], rms_a1[2][2], rms_pe[2][2], pe_diff[2][2];
  constexpr double kL = 10.0, kLowPole = 1.0, kHighPole = 100.0;
  constexpr unsigned kSeed = 42;
  tc::LevantConfig a1c{1, kL, T, 1, {1.1, 1.5, 0, 0, 0, 0}}, a2c{2, kL, T, 1, {1.1, 2.0, 5.0, 0, 0, 0}};  // Table A.1
  for (int noisy = 0; noisy < 2; ++noisy) {
    tc::DirtyDerivative lf({kLowPole, T}), hf({kHighPole, T});
    tc::LevantDifferentiator l1({1, kL, T, 1, {}}), l2({2, kL, T, 1, {}}), t1(a1c), t2(a2c);
    PlainEulerLevant p1({1, kL, T, 1, {}}), p2({2, kL, T, 1, {}});
    std::mt19937 rng(kSeed);
    std::normal_distribution<double> nd(0.0, sd);
    Run run;
    run.name = noisy ? "noise" : "no_noise";
    Trace& tr = run.trace;
    for (const char* c : {"t", "f", "df", "low_bandwidth", "high_bandwidth", "levant_1", "levant_2", "levant_1_table_a1",
                          "levant_2_table_a1", "levant_1_plain_euler", "levant_2_plain_euler"})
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
      p1.step(f);
      p2.step(f);
      tr["t"].push_back(t);
      tr["f"].push_back(f);
      tr["df"].push_back(std::cos(t) - 0.1 * std::sin(10 * t));  // (A.8)
      tr["low_bandwidth"].push_back(lf.derivative());
      tr["high_bandwidth"].push_back(hf.derivative());
      tr["levant_1"].push_back(l1.estimate(1));
      tr["levant_2"].push_back(l2.estimate(1));
      tr["levant_1_table_a1"].push_back(t1.estimate(1));
      tr["levant_2_table_a1"].push_back(t2.estimate(1));
      tr["levant_1_plain_euler"].push_back(p1.estimate(1));
      tr["levant_2_plain_euler"].push_back(p2.estimate(1));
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
    for (int i = 0; i < 2; ++i) {
      const char* nm = i ? "levant_2_plain_euler" : "levant_1_plain_euler";
      rms_pe[noisy][i] = rms_window(tr, diff(tr[nm], tr["df"]), t_conv, dur);
      run.metrics[std::string("rms_") + nm] = rms_pe[noisy][i];
      const char* ours = i ? "levant_2" : "levant_1";
      double dmax = 0;
      for (std::size_t k = 0; k < tr[nm].size(); ++k) dmax = std::max(dmax, std::fabs(tr[nm][k] - tr[ours][k]));
      pe_diff[noisy][i] = dmax;
      run.metrics[std::string("max_abs_plain_euler_minus_tool_") + ours] = dmax;
    }
    run.verdict_reason = "open loop";
    e.runs.push_back(std::move(run));
  }
  e.setup = fmt::format(
      "f(t) = sin t + 0.01 cos 10t sampled at {} ms for {} s; RMS (A.13) of the first-derivative estimate against "
      "(A.8) over {}-{} s, after the differentiators' convergence transient from a zero derivative state (the RMS from "
      "t = 0 is in rms_from_0_*). Linear: Tustin dirty derivatives with pole {} rad/s (A.10) and {} rad/s (A.9). "
      "Levant: orders 1 and 2 with L = {} and Levant's standard coefficients (levant.hpp), and with Table A.1's "
      "printed ones ({}, {} and {}, {}, {}), state started at z0 = f(0), derivatives 0. Noise: Simulink 'band-limited "
      "white noise' of power {} at {} ms, i.e. white Gaussian with variance {}/{} (sd {}), seed {}.",
      num(T * 1e3), num(dur), num(t_conv), num(dur), num(kLowPole), num(kHighPole), num(kL), num(a1c.row_lambda[0]),
      num(a1c.row_lambda[1]), num(a2c.row_lambda[0]), num(a2c.row_lambda[1]), num(a2c.row_lambda[2]), num(noise_power),
      num(T * 1e3), num(noise_power), num(T), g4(sd), kSeed);
  for (int i = 0; i < 4; ++i)
    e.table.push_back({std::string("RMS error, ") + names[i] + ", no noise / noise", std::string(thesis[0][i]) + " / " + thesis[1][i],
                       g4(rmsv[0][i]) + " / " + g4(rmsv[1][i]), ""});
  for (int i = 0; i < 2; ++i)
    e.table.push_back({std::string("RMS error, ") + names[2 + i] + " with Table A.1's printed coefficients, no noise / noise",
                       std::string(thesis[0][2 + i]) + " / " + thesis[1][2 + i],
                       g4(rms_a1[0][i]) + " / " + g4(rms_a1[1][i]), i ? "rows 1.1, 2, 5" : "rows 1.1, 1.5"});
  for (int i = 0; i < 2; ++i)
    e.table.push_back({std::string("RMS error, ") + names[2 + i] + " by plain explicit Euler (the thesis's), no noise / noise",
                       std::string(thesis[0][2 + i]) + " / " + thesis[1][2 + i], g4(rms_pe[0][i]) + " / " + g4(rms_pe[1][i]),
                       fmt::format("max |plain Euler - tool| {} / {}", g4(pe_diff[0][i]), g4(pe_diff[1][i]))});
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
  auto th = [&](int noisy, int i) { return std::stod(thesis[noisy][i]); };
  e.deviations = fmt::format(
      "RMS over {}-{} s: from t = 0 the Levant estimates start at zero derivative and their convergence transient "
      "dominates (rms_from_0_*). Linear filters against Table A.2: low {} vs {}, high {} vs {}; with noise "
      "high {} vs {}. Levant with its published coefficients: order 1 is {}x the thesis's error without noise, "
      "order 2 {}x; with noise {}x and {}x. Table A.1 prints, for order 1, Levant's two coefficients in the opposite "
      "order ({} on the square-root row); its order-2 set ({}, {}, {}) is not a permutation of Levant's ({}, {}, "
      "{}). Run with Table A.1's printed values (LevantConfig::row_lambda): order 1 {}x and order 2 {}x the "
      "thesis's error without noise, {}x and {}x with noise. Discretisation: the tool (levant.hpp) uses explicit "
      "Euler with the Taylor terms of the integrator chain (Livne & Levant 2014); the thesis's plain explicit Euler, "
      "run beside it with the same coefficients and start, gives RMS {} (order 1) and {} (order 2) without noise, {} "
      "and {} with noise, against the tool's {} and {}, {} and {}. For order 1 the two discretisations are the same "
      "(no Taylor terms: max difference {}); for order 2 plain Euler differs by up to {} on the derivative estimate",
      num(t_conv), num(dur), g4(rmsv[0][0]), thesis[0][0], g4(rmsv[0][1]), thesis[0][1], g4(rmsv[1][1]), thesis[1][1],
      g4(rmsv[0][2] / th(0, 2)), g4(rmsv[0][3] / th(0, 3)), g4(rmsv[1][2] / th(1, 2)), g4(rmsv[1][3] / th(1, 3)),
      num(a1c.row_lambda[0]), num(a2c.row_lambda[0]), num(a2c.row_lambda[1]), num(a2c.row_lambda[2]),
      num(tc::levant_standard_lambda(2)), num(tc::levant_standard_lambda(1)), num(tc::levant_standard_lambda(0)),
      g4(rms_a1[0][0] / th(0, 2)), g4(rms_a1[0][1] / th(0, 3)), g4(rms_a1[1][0] / th(1, 2)), g4(rms_a1[1][1] / th(1, 3)), g4(rms_pe[0][0]),
      g4(rms_pe[0][1]), g4(rms_pe[1][0]), g4(rms_pe[1][1]), g4(rmsv[0][2]), g4(rmsv[0][3]), g4(rmsv[1][2]),
      g4(rmsv[1][3]), g4(std::max(pe_diff[0][0], pe_diff[1][0])), g4(std::max(pe_diff[0][1], pe_diff[1][1])));
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
