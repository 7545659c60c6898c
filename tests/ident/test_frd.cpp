// FRD export: CSV and MAT round trips (the file read back gives the same response, coherence and
// model coefficients, bit for bit), and the exported FIR numerator/denominator evaluated at
// z = e^{jwT} reproduce the model's response.
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <unistd.h>

#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/frd.hpp"
#include "teletune/ident/synth_actuator.hpp"

using namespace teletune::ident;

namespace {
std::vector<FrdData> channels() {
  SynthActuatorOptions s;
  s.duration = 10;
  const SynthActuatorLog log = synth_actuator(s);
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  const ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], s.sample_time, o);
  std::vector<FrdData> out;
  for (int joint : {2, 5}) {
    FrdData c;
    c.joint = joint;
    c.sample_time = r.sample_time;
    c.omega = r.spectrum.omega;
    c.response = r.spectrum.F;
    for (auto& z : c.response) z *= static_cast<double>(joint);  // distinguishable channels
    c.coherence = r.spectrum.coherence;
    std::vector<double> den(r.fir.model.taps.size(), 0.0);
    den[0] = 1;
    c.models.push_back({"fir", r.fir.model.taps, den, r.sample_time, 0.0});
    c.models.push_back({"second_order", r.second.tf.num, r.second.tf.den, 0.0, 0.004});
    out.push_back(c);
  }
  return out;
}

std::string temp(const std::string& ext) {
  static int n = 0;
  return (std::filesystem::temp_directory_path() /
          ("tt_frd_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ext))
      .string();
}

void expect_same(const std::vector<FrdData>& a, const std::vector<FrdData>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].joint, b[i].joint);
    EXPECT_EQ(a[i].sample_time, b[i].sample_time);
    ASSERT_EQ(a[i].omega.size(), b[i].omega.size());
    for (std::size_t k = 0; k < a[i].omega.size(); ++k) {
      EXPECT_EQ(a[i].omega[k], b[i].omega[k]);
      EXPECT_EQ(a[i].response[k], b[i].response[k]) << k;
      EXPECT_EQ(a[i].coherence[k], b[i].coherence[k]);
    }
    ASSERT_EQ(a[i].models.size(), b[i].models.size());
    for (std::size_t m = 0; m < a[i].models.size(); ++m) {
      EXPECT_EQ(a[i].models[m].name, b[i].models[m].name);
      EXPECT_EQ(a[i].models[m].num, b[i].models[m].num);
      EXPECT_EQ(a[i].models[m].den, b[i].models[m].den);
      EXPECT_EQ(a[i].models[m].sample_time, b[i].models[m].sample_time);
      EXPECT_EQ(a[i].models[m].input_delay, b[i].models[m].input_delay);
    }
  }
}
}  // namespace

TEST(Frd, CsvRoundTrip) {
  const auto ch = channels();
  const std::string p = temp(".csv");
  {
    std::ofstream f(p);
    write_frd_csv(f, ch);
  }
  const auto back = read_frd(p);
  std::filesystem::remove(p);
  expect_same(ch, back);
}

TEST(Frd, MatRoundTrip) {
  const auto ch = channels();
  const std::string p = temp(".mat");
  write_frd_mat(p, ch);
  const auto back = read_frd(p);
  std::filesystem::remove(p);
  expect_same(ch, back);
  // One channel: no joint suffix.
  auto one = ch;
  one.resize(1);
  one[0].joint = 0;
  write_frd_mat(p, one);
  const auto b1 = read_frd(p);
  std::filesystem::remove(p);
  expect_same(one, b1);
}

TEST(Frd, FirCoefficientsReproduceTheModelResponse) {
  // H(z) = (h0 z^(n-1) + ... + h_{n-1}) / z^(n-1) at z = e^{jwT} against FirModel::response.
  FirModel m;
  m.taps = {0.01, 0.3, -0.2, 0.05};
  const double T = 0.004;
  const std::vector<double> w = {0.0, 10.0, 300.0, std::numbers::pi / T};
  const auto H = m.response(w, T);
  for (std::size_t k = 0; k < w.size(); ++k) {
    const std::complex<double> z = std::polar(1.0, w[k] * T);
    std::complex<double> num = 0, den = 0;
    const std::vector<double> d = {1, 0, 0, 0};
    for (std::size_t i = 0; i < 4; ++i) num = num * z + m.taps[i], den = den * z + d[i];
    EXPECT_LT(std::abs(num / den - H[k]), 1e-14) << w[k];
  }
}

TEST(Frd, ReadRefusesOtherFiles) {
  const std::string p = temp(".csv");
  std::ofstream(p) << "a,b\n1,2\n";
  EXPECT_THROW(read_frd(p), teletune::InputError);
  std::filesystem::remove(p);
}
