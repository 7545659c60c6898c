// transparency --frd: the responses Zt, Kt, Zt_max, Zt_min, Ze written as CSV and MAT (the FRD
// writer of lib/core that identify actuator uses) and read back give the same responses bit for
// bit; the extras are the library's functions at each frequency and Zt tends to Zt_max / Zt_min
// as the environment stiffens / softens (an independent path through transmitted_impedance).
#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include "teletune/core/csv.hpp"
#include "teletune/core/frd.hpp"
#include "teletune/network/transparency.hpp"

using namespace teletune;
using namespace teletune::network;

namespace {
std::vector<double> log_grid(double a, double b, int n) {
  std::vector<double> w;
  for (int i = 0; i < n; ++i) w.push_back(a * std::pow(b / a, double(i) / (n - 1)));
  return w;
}
std::string temp(const std::string& ext) {
  static int n = 0;
  return (std::filesystem::temp_directory_path() /
          ("tt_tfrd_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ext))
      .string();
}
HybridMatrix thesis() {
  PffParams p;  // thesis sensitivity setting, d = 0.1 s
  return HybridMatrix::from_pff(p);
}
void expect_same(const FrdData& a, const FrdData& b) {
  EXPECT_EQ(a.sample_time, b.sample_time);
  EXPECT_EQ(a.omega, b.omega);
  EXPECT_EQ(a.response, b.response);
  EXPECT_TRUE(b.coherence.empty());
  ASSERT_EQ(a.extra.size(), b.extra.size());
  for (std::size_t i = 0; i < a.extra.size(); ++i) {
    EXPECT_EQ(a.extra[i].name, b.extra[i].name);
    EXPECT_EQ(a.extra[i].response, b.extra[i].response) << a.extra[i].name;
  }
}
}  // namespace

TEST(TransparencyFrd, ResponsesAreTheLibraryFunctions) {
  const HybridMatrix h = thesis();
  const Environment e;
  const auto w = log_grid(0.1, 1e3, 50);
  const FrdData d = to_frd(transparency_response(h, e, w));
  ASSERT_EQ(d.extra.size(), 4u);
  EXPECT_EQ(d.extra[0].name, "Kt");
  for (std::size_t k = 0; k < w.size(); ++k) {
    EXPECT_EQ(d.response[k], transmitted_impedance(h, e, w[k]));
    EXPECT_EQ(d.extra[0].response[k], force_fidelity(h, e, w[k]));
    EXPECT_EQ(d.extra[1].response[k], zt_max(h, w[k]));
    EXPECT_EQ(d.extra[2].response[k], zt_min(h, w[k]));
    EXPECT_EQ(d.extra[3].response[k], e.at(w[k]));
  }
}

TEST(TransparencyFrd, LimitsOfTheEnvironment) {
  const HybridMatrix h = thesis();
  for (double w : log_grid(0.1, 1e3, 13)) {
    const cplx stiff = transmitted_impedance(h, Environment{1e9, 1e13}, w);
    const cplx soft = transmitted_impedance(h, Environment{1e-9, 1e-9}, w);
    EXPECT_LT(std::abs(stiff - zt_max(h, w)), 1e-5 * std::abs(zt_max(h, w))) << w;
    EXPECT_LT(std::abs(soft - zt_min(h, w)), 1e-6 * std::abs(zt_min(h, w))) << w;
  }
}

TEST(TransparencyFrd, CsvAndMatRoundTrip) {
  const FrdData d = to_frd(transparency_response(thesis(), Environment{}, log_grid(0.1, 1e3, 200)));
  for (const char* ext : {".csv", ".mat", ".MAT"}) {
    const std::string p = temp(ext);
    write_frd_file(p, {d});
    const auto back = read_frd(p);
    ASSERT_EQ(back.size(), 1u) << ext;
    expect_same(d, back[0]);
    if (std::string(ext) == ".csv") {
      EXPECT_EQ(back[0].description, d.description);
      for (std::size_t i = 0; i < d.extra.size(); ++i) EXPECT_EQ(back[0].extra[i].description, d.extra[i].description);
      // The first five columns are those of identify actuator's file (MATLAB reads d(:,1:3)).
      CsvReader r(p);
      const std::vector<std::string> first(r.header().begin(), r.header().begin() + 5);
      EXPECT_EQ(first, (std::vector<std::string>{"omega_rad_s", "real", "imag", "magnitude", "phase_deg"}));
      EXPECT_FALSE(r.has_column("coherence"));
      EXPECT_TRUE(r.has_column("Kt_real") && r.has_column("Ze_phase_deg"));
    }
    std::filesystem::remove(p);
  }
}

TEST(TransparencyFrd, NoPartialFileOnRefusal) {
  // The writer refuses an inconsistent channel before anything is published.
  FrdData d = to_frd(transparency_response(thesis(), Environment{}, log_grid(1, 10, 5)));
  d.extra[1].response.pop_back();
  const std::string p = temp(".csv");
  EXPECT_THROW(write_frd_file(p, {d}), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(p));
}
