// Reading actuator logs with real time stamps: jitter measured, --resample onto a uniform grid
// (linear interpolation: exact for signals linear in time), --time-unit, the plausibility check.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/actuator.hpp"

using namespace teletune::ident;

namespace {
struct TempCsv {
  std::string path;
  explicit TempCsv(const std::string& content) {
    static int counter = 0;
    path = (std::filesystem::temp_directory_path() /
            ("tt_samp_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".csv"))
               .string();
    std::ofstream(path) << content;
  }
  ~TempCsv() { std::filesystem::remove(path); }
};

/// 600 rows at T = 4 ms with uniform jitter of +-jit s, in the given time unit (seconds per
/// unit); u = 1 + 50 t and y = 2 - 30 t + 0.1 sin(k) (the sine only to make y non-linear).
std::string jittered(double jit, double unit, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-jit, jit);
  std::string s = "time,tau_fw,tau\n";
  for (int k = 0; k < 600; ++k) {
    const double t = 0.004 * k + (k > 0 && k < 599 ? d(rng) : 0.0);
    s += fmt::format("{:.17g},{:.17g},{:.17g}\n", t / unit, 1 + 50 * t, 2 - 30 * t);
  }
  return s;
}
const std::vector<std::pair<std::string, std::string>> kCols = {{"tau_fw", "tau"}};
}  // namespace

TEST(LogSampling, JitterIsMeasuredAndRefusedWithoutResample) {
  TempCsv f(jittered(4e-4, 1.0));
  try {
    read_actuator_log(f.path, kCols, {}, 256);
    FAIL() << "irregular log accepted";
  } catch (const teletune::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--resample"), std::string::npos) << e.what();
  }
  TimeBase tb;
  tb.resample = 0.004;
  const ActuatorLog log = read_actuator_log(f.path, kCols, tb, 256);
  EXPECT_TRUE(log.resampled);
  EXPECT_EQ(log.logged_rows, 600u);
  EXPECT_EQ(log.rows, 600u);  // 0 .. 2.396 s at 4 ms
  EXPECT_DOUBLE_EQ(log.sample_time, 0.004);
  EXPECT_NEAR(log.median_step, 0.004, 2e-4);
  EXPECT_GT(log.max_step_deviation, 4e-4);  // two neighbouring jitters add up
  EXPECT_LE(log.max_step_deviation, 8e-4 + 1e-12);
  // Linear in time: the interpolated values are the closed form at the grid times.
  for (std::size_t k = 0; k < log.rows; ++k) {
    const double t = 0.004 * static_cast<double>(k);
    EXPECT_NEAR(log.channels[0].input[k], 1 + 50 * t, 1e-11) << k;
    EXPECT_NEAR(log.channels[0].output[k], 2 - 30 * t, 1e-11) << k;
  }
}

TEST(LogSampling, TimeUnitAndPlausibility) {
  {
    TempCsv f(jittered(0, 1e-3));  // milliseconds
    TimeBase tb;
    tb.unit = 1e-3;
    EXPECT_NEAR(read_actuator_log(f.path, kCols, tb, 256).sample_time, 0.004, 1e-12);
  }
  {
    TempCsv f(jittered(0, 1e-6));  // microseconds read as seconds: T = 4000 s
    try {
      read_actuator_log(f.path, kCols, {}, 256);
      FAIL() << "implausible sample time accepted";
    } catch (const teletune::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("implausible sample time"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("--time-unit"), std::string::npos) << e.what();
    }
    TimeBase tb;
    tb.unit = 1e-6;
    EXPECT_NEAR(read_actuator_log(f.path, kCols, tb, 256).sample_time, 0.004, 1e-9);
  }
  {
    TempCsv f(jittered(0, 1.0));
    TimeBase tb;
    tb.sample_time = 20;  // given, outside 1e-6..10 s
    EXPECT_THROW(read_actuator_log(f.path, kCols, tb, 256), teletune::UsageError);
    tb.sample_time = 0;
    tb.resample = 1e-8;
    EXPECT_THROW(read_actuator_log(f.path, kCols, tb, 256), teletune::UsageError);
  }
}
