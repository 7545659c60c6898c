// The whole identification on seeded synthetic logs of the thesis's filters: dead time exact,
// poles within 1 %, empirical response against the exact ZOH response where coherence is high,
// validation on a second log; log reading errors with file/line/column; synth reproducibility.
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include <unistd.h>

#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/synth_actuator.hpp"

using namespace teletune::ident;

namespace {
double rel(std::complex<double> a, std::complex<double> b) { return std::abs(a - b) / std::abs(b); }

struct TempCsv {
  std::string path;
  explicit TempCsv(const std::string& content) {
    static int counter = 0;
    path = (std::filesystem::temp_directory_path() /
            ("tt_act_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".csv"))
               .string();
    std::ofstream(path) << content;
  }
  ~TempCsv() { std::filesystem::remove(path); }
};

std::string good_log(std::size_t rows, double step = 0.004) {
  std::string s = "time,tau_fw,tau\n";
  for (std::size_t k = 0; k < rows; ++k)
    s += std::to_string(k * step) + "," + std::to_string(std::sin(0.7 * k) + std::cos(2.1 * k)) +
         "," + std::to_string(0.3 * std::sin(0.7 * k)) + "\n";
  return s;
}

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const teletune::InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}
}  // namespace

TEST(Actuator, DefaultOptions) {
  ActuatorIdentOptions o;
  EXPECT_EQ(o.fir_taps, 4);
  EXPECT_EQ(o.max_delay, 10);
  EXPECT_EQ(o.fixed_delay, -1);
  EXPECT_DOUBLE_EQ(o.coherence_threshold, 0.5);
  EXPECT_EQ(o.welch.segment_length, 256u);
  EXPECT_NO_THROW(o.validate());
  o.fir_taps = 0;
  EXPECT_THROW(o.validate(), teletune::UsageError);
  SynthActuatorOptions s;
  EXPECT_EQ(s.filter, ThesisFilter::kF2);
  EXPECT_DOUBLE_EQ(s.sample_time, 0.004);
  EXPECT_EQ(s.delay, 1);
  EXPECT_DOUBLE_EQ(s.snr_db, 30.0);
  EXPECT_EQ(s.samples(), 15001u);
}

TEST(Actuator, SecondOrderFilterFrom60sAt30dB) {
  SynthActuatorOptions s;  // F2, 60 s, 30 dB, one-sample read delay
  const SynthActuatorLog log = synth_actuator(s);
  const ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], s.sample_time);
  EXPECT_EQ(r.delay_samples, 1);
  const auto p0 = thesis_filter(ThesisFilter::kF2).poles();
  const auto p = r.second.poles;
  ASSERT_EQ(p.size(), 2u);
  std::printf("F2: poles %.4f%+.4fj (true %.4f%+.4fj), rel. error %.3g; fit %.2f %%\n",
              p[0].real(), p[0].imag(), p0[0].real(), p0[0].imag(), rel(p[0], p0[0]),
              r.second.fit_percent);
  EXPECT_LT(rel(p[0], p0[0]), 0.01);
  EXPECT_LT(rel(p[1], p0[1]), 0.01);
  EXPECT_NEAR(r.second.bandwidth_3db, 107.7, 1.5);
  EXPECT_GT(r.second.fit_percent, 95.0);
  EXPECT_GT(r.second.fit_percent, r.first.fit_percent);
  EXPECT_TRUE(r.second.converged);
  // The dead-time residual is clearly smallest at d = 1.
  ASSERT_EQ(r.delay_sse.size(), 11u);
  EXPECT_LT(r.delay_sse[1] * 2, r.delay_sse[0]);
  EXPECT_LT(r.delay_sse[1] * 2, r.delay_sse[2]);

  // Empirical response against the exact response of the true ZOH model with its delay.
  const auto H = thesis_filter(ThesisFilter::kF2).response_zoh(r.spectrum.omega, s.sample_time, 1);
  int checked = 0;
  double worst = 0;
  for (std::size_t k = 1; k < H.size(); ++k) {
    if (r.spectrum.coherence[k] < 0.95) continue;
    ++checked;
    worst = std::max(worst, rel(r.spectrum.F[k], H[k]));
  }
  std::printf("F2: %d bins with coherence >= 0.95, worst relative deviation %.3g\n", checked, worst);
  EXPECT_GT(checked, 64);
  EXPECT_LT(worst, 0.05);
  EXPECT_EQ(r.status, IdentStatus::kOk) << (r.warnings.empty() ? "" : r.warnings[0]);

  // Validation on an independent log.
  SynthActuatorOptions sv = s;
  sv.seed = 99;
  sv.duration = 20;
  const SynthActuatorLog vlog = synth_actuator(sv);
  const ValidationFits v = validate_actuator(r, vlog.input[0], vlog.output[0]);
  EXPECT_GT(v.second, 95.0);
  EXPECT_NEAR(v.second, r.second.fit_percent, 1.0);
}

TEST(Actuator, FirstOrderFilterFrom60sAt30dB) {
  SynthActuatorOptions s;
  s.filter = ThesisFilter::kF1;
  s.seed = 5;
  const SynthActuatorLog log = synth_actuator(s);
  const ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], s.sample_time);
  EXPECT_EQ(r.delay_samples, 1);
  const double p = -r.first.poles[0].real();
  std::printf("F1: pole %.4f (true 72.9), rel. error %.3g; gain K %.4f (true 74.93)\n", p,
              std::abs(p - 72.9) / 72.9, r.first.tf.num[0]);
  EXPECT_LT(std::abs(p - 72.9) / 72.9, 0.01);
  EXPECT_LT(std::abs(r.first.tf.num[0] - 74.93) / 74.93, 0.01);
  EXPECT_NEAR(r.first.bandwidth_3db, p, 1e-9);
  EXPECT_NEAR(r.first.dc_gain, 74.93 / 72.9, 0.01);
}

TEST(Actuator, FixedDelayAndLowCoherenceWarning) {
  SynthActuatorOptions s;
  s.snr_db = 0;  // very noisy: coherence falls where the filter attenuates
  s.duration = 20;
  const SynthActuatorLog log = synth_actuator(s);
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  const ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], s.sample_time, o);
  EXPECT_EQ(r.delay_samples, 1);
  EXPECT_TRUE(r.delay_sse.empty());
  EXPECT_EQ(r.status, IdentStatus::kWarning);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("coherence below"), std::string::npos);
  EXPECT_FALSE(r.low_coherence_bands.empty());
}

TEST(Actuator, RejectsUnusableData) {
  std::vector<double> c(1000, 1.0), y(1000, 0.0);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = std::sin(0.1 * k);
  EXPECT_THROW(identify_actuator(c, y, 0.004), teletune::InputError);
  EXPECT_THROW(identify_actuator(std::vector<double>(100, 0.0), std::vector<double>(100, 0.0), 0.004),
               teletune::InputError);
}

TEST(Actuator, LogReadingErrorsNameFileLineAndColumn) {
  const std::vector<std::pair<std::string, std::string>> cols = {{"tau_fw", "tau"}};
  {
    TempCsv f(good_log(300));
    const ActuatorLog log = read_actuator_log(f.path, cols, {}, 256);
    EXPECT_NEAR(log.sample_time, 0.004, 1e-9);
    EXPECT_EQ(log.rows, 300u);
    EXPECT_THROW(read_actuator_log(f.path, cols, {}, 301), teletune::InputError);
    EXPECT_NE(error_of([&] { read_actuator_log(f.path, {{"tau_fw", "tau_9"}}, {}, 10); }).find("tau_9"),
              std::string::npos);
  }
  {
    std::string s = good_log(300);
    // Row k = 11 is line 13 (the header is line 1): a time step back.
    auto pos = s.find("\n0.044");
    s.replace(pos + 1, 5, "0.030");
    TempCsv f(s);
    const std::string e = error_of([&] { read_actuator_log(f.path, cols, {}, 10); });
    EXPECT_NE(e.find(":13:1 (column 'time')"), std::string::npos) << e;
    EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
  }
  {
    TempCsv f(good_log(150, 0.004) + "0.7,1,2\n" + "0.704,1,2\n");
    const std::string e = error_of([&] { read_actuator_log(f.path, cols, {}, 10); });
    EXPECT_NE(e.find("irregular"), std::string::npos) << e;
    EXPECT_NE(e.find(":152:"), std::string::npos) << e;
    // With a given sample time the time column is not read at all.
    TimeBase tb;
    tb.sample_time = 0.004;
    EXPECT_NO_THROW(read_actuator_log(f.path, cols, tb, 10));
  }
  {
    std::string s = "time,tau_fw,tau\n";
    for (int k = 0; k < 300; ++k) s += std::to_string(0.004 * k) + ",2.5," + std::to_string(k % 7) + "\n";
    TempCsv f(s);
    const std::string e = error_of([&] { read_actuator_log(f.path, cols, {}, 10); });
    EXPECT_NE(e.find("column 'tau_fw'"), std::string::npos) << e;
    EXPECT_NE(e.find("constant"), std::string::npos) << e;
  }
  {
    TempCsv f("time,tau_fw,tau\n0,1,2\n0.004,nan,2\n");
    const std::string e = error_of([&] { read_actuator_log(f.path, cols, {}, 1); });
    EXPECT_NE(e.find(":3:"), std::string::npos) << e;
  }
}

TEST(Actuator, SynthIsSeededAndHasTheRequestedSnr) {
  SynthActuatorOptions s;
  s.duration = 10;
  s.joints = {1, 2};
  const SynthActuatorLog a = synth_actuator(s), b = synth_actuator(s);
  EXPECT_EQ(a.input, b.input);
  EXPECT_EQ(a.output, b.output);
  EXPECT_NE(a.input[0], a.input[1]);
  s.seed = 2;
  EXPECT_NE(synth_actuator(s).input[0], a.input[0]);
  // SNR: clean output from the same input.
  SynthActuatorOptions c = s;
  c.snr_db = std::numeric_limits<double>::infinity();
  const SynthActuatorLog clean = synth_actuator(c), noisy = synth_actuator(s);
  EXPECT_EQ(clean.input[0], noisy.input[0]);
  double ps = 0, pn = 0, m = 0;
  for (double v : clean.output[0]) m += v / clean.output[0].size();
  for (std::size_t k = 0; k < clean.output[0].size(); ++k) {
    ps += (clean.output[0][k] - m) * (clean.output[0][k] - m);
    const double e = noisy.output[0][k] - clean.output[0][k];
    pn += e * e;
  }
  EXPECT_NEAR(10 * std::log10(ps / pn), 30.0, 0.2);
  EXPECT_DOUBLE_EQ(a.time[1], 0.004);
  EXPECT_DOUBLE_EQ(a.time.back(), 10.0);
}
