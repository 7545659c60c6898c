// Offline replay of the passivity observers (4.4), the two-state logic (4.5.2) and the momentum
// observer (6.2) on logs: closed forms, sign convention, detection times, the delayed two-sided
// observer, agreement with the online logic of the simulator, and the time-base checks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "teletune/control/passivity_observer.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/sim/replay.hpp"
#include "teletune/sim/scenario.hpp"
#include "teletune/sim/teleop.hpp"

namespace ts = teletune::sim;
using ts::Detector;

namespace {

constexpr double kT = 0.004;

// n samples from t0 at step T, every signal filled by f(t) -> {x_m, v_m, f_h, x_s, v_s, f_e}.
template <class F>
ts::ReplayLog make_log(std::size_t n, double t0, double T, F f) {
  ts::ReplayLog L;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) * T;
    const auto s = f(t, k);
    L.t.push_back(t);
    L.x_m.push_back(s[0]);
    L.v_m.push_back(s[1]);
    L.f_h.push_back(s[2]);
    L.x_s.push_back(s[3]);
    L.v_s.push_back(s[4]);
    L.f_e.push_back(s[5]);
  }
  return L;
}

const ts::DetectorSummary& det(const ts::ReplayResult& r, Detector d) {
  return r.detectors.at(static_cast<std::size_t>(d));
}
std::vector<ts::ActiveInterval> intervals_of(const ts::ReplayResult& r, Detector d) {
  std::vector<ts::ActiveInterval> out;
  for (const auto& iv : r.intervals)
    if (iv.detector == d) out.push_back(iv);
  return out;
}

}  // namespace

TEST(SimReplay, DefaultsValidAndValidatorNamesTheField) {
  EXPECT_EQ(ts::ReplayConfig{}.validate(), "");
  ts::ReplayConfig c;
  c.delay = -0.1;
  EXPECT_NE(c.validate().find("delay"), std::string::npos);
  c = {};
  c.recover_fraction = 1.5;
  EXPECT_NE(c.validate().find("recover_fraction"), std::string::npos);
  c = {};
  c.non_conservative = false;
  c.source = ts::TwoStateSource::kNonConservative;
  EXPECT_NE(c.validate().find("nc"), std::string::npos);
  EXPECT_THROW(ts::replay(make_log(10, 0, kT, [](double, std::size_t) { return std::array<double, 6>{}; }), c),
               std::invalid_argument);
  ts::ReplayLog L = make_log(10, 0, kT, [](double, std::size_t) { return std::array<double, 6>{}; });
  L.f_e.pop_back();
  EXPECT_THROW(ts::replay(L, ts::ReplayConfig{}), std::invalid_argument);
  ts::TwoStateSource s{};
  EXPECT_TRUE(ts::two_state_source_from_string("total", s));
  EXPECT_EQ(s, ts::TwoStateSource::kTotal);
  EXPECT_FALSE(ts::two_state_source_from_string("central", s));
}

// Constant port powers: the rectangular sum (Hannaford-Ryu, the runtime default) gives
// E(t_k) = P (t_k - t_0 + T) exactly, the trapezoidal rule P (t_k - t_0).
TEST(SimReplay, ConstantPowerClosedForm) {
  // master: f_h = 2 N, v_m = 0.5 m/s (1 W in); slave: f_e = 4 N, v_s = -0.5 m/s (-f_e v_s = 2 W in)
  const double t0 = 1.5;
  const ts::ReplayLog L = make_log(2000, t0, kT, [](double t, std::size_t) {
    return std::array<double, 6>{0.5 * t, 0.5, 2.0, -0.5 * t, -0.5, 4.0};
  });
  for (bool trap : {false, true}) {
    ts::ReplayConfig c;
    c.trapezoidal = trap;
    const ts::ReplayResult r = ts::replay(L, c);
    ASSERT_EQ(r.status, ts::ReplayStatus::kOk) << r.message;
    EXPECT_NEAR(r.T, kT, 1e-15);
    const auto &E = r.series["E"], &Em = r.series["E_m"], &Es = r.series["E_s"];
    for (std::size_t k = 0; k < L.t.size(); ++k) {
      const double span = L.t[k] - t0 + (trap ? 0.0 : kT);
      ASSERT_NEAR(Em[k], 1.0 * span, 1e-11) << k << (trap ? " trapezoidal" : " rectangular");
      ASSERT_NEAR(Es[k], 2.0 * span, 1e-11) << k;
      ASSERT_NEAR(E[k], 3.0 * span, 1e-11) << k;
    }
    EXPECT_FALSE(r.network_active);
    EXPECT_EQ(det(r, Detector::kTotal).active_samples, 0u);
    // two-sided: all power incoming, rectangular sums
    EXPECT_NEAR(r.series["E_in_m"].back(), 1.0 * (L.t.back() - t0 + kT), 1e-11);
    EXPECT_NEAR(r.series["E_in_s"].back(), 2.0 * (L.t.back() - t0 + kT), 1e-11);
    EXPECT_EQ(r.series["E_out_m"].back(), 0.0);
    EXPECT_EQ(r.series["E_out_s"].back(), 0.0);
  }
}

// Fig. 4.14: the slave pushing into an environment that resists (f_e > 0, v_s > 0) takes energy
// out of the network at the slave port (E_s < 0); more than the operator puts in: active.
TEST(SimReplay, SignConvention) {
  const ts::ReplayLog L = make_log(500, 0.0, kT, [](double t, std::size_t) {
    return std::array<double, 6>{t, 1.0, 1.0, t, 1.0, 2.0};  // 1 W in at the master, 2 W out at the slave
  });
  ts::ReplayConfig c;
  ts::ReplayResult r = ts::replay(L, c);
  ASSERT_EQ(r.status, ts::ReplayStatus::kOk);
  EXPECT_GT(r.series["E_m"].back(), 0.0);
  EXPECT_LT(r.series["E_s"].back(), 0.0);
  EXPECT_NEAR(r.series["E"].back(), -(L.t.back() + kT), 1e-11);
  EXPECT_TRUE(r.network_active);
  ASSERT_EQ(intervals_of(r, Detector::kTotal).size(), 1u);
  EXPECT_EQ(intervals_of(r, Detector::kTotal)[0].first_row, 0u);  // E_0 = -T J < 0
  EXPECT_TRUE(intervals_of(r, Detector::kTotal)[0].open);
  // with E0 = 0.5 J of initial storage: active once t + T > 0.5 s
  c.E0 = 0.5;
  r = ts::replay(L, c);
  const auto iv = intervals_of(r, Detector::kTotal);
  ASSERT_EQ(iv.size(), 1u);
  EXPECT_NEAR(iv[0].start, 0.5 - kT, kT);
  EXPECT_NEAR(iv[0].min_value, -(L.t.back() + kT), 1e-11);
  // the slave retreating from the same force feeds energy in: passive
  const ts::ReplayLog P = make_log(500, 0.0, kT, [](double t, std::size_t) {
    return std::array<double, 6>{t, 1.0, 1.0, -t, -1.0, 2.0};
  });
  r = ts::replay(P, ts::ReplayConfig{});
  EXPECT_FALSE(r.network_active);
  EXPECT_NEAR(r.series["E_s"].back(), 2.0 * (P.t.back() + kT), 1e-11);
}

// A passive loop (no delay, kp = kf = 1, exact impedance control, wall contact: (4.38)) is never
// reported active by the passivity definition (4.32) nor by the non-conservative observer (4.37).
// The two-sided test (4.41) is only sufficient: the master returns to the operator energy that its
// own impedance stored (it never came in at the slave port), so W_m < 0 on this passive log.
TEST(SimReplay, PassiveSimulatedLogNeverActive) {
  ts::TeleopScenario s;
  s.duration = 20.0;
  s.channel.delay = 0.0;
  s.channel.kp = s.channel.kf = 1.0;
  for (ts::DeviceSpec* d : {&s.master, &s.slave}) {
    d->m = 1.0;
    d->b = 2.0;
    d->controller.kind = ts::ControllerKind::kImpedance;
    d->controller.estimate = {1.0, 2.0};
  }
  s.master.controller.target = {1.0, 4.0, 4.0};
  s.slave.controller.target = {1.0, 20.0, 100.0};
  s.wall.enabled = true;
  s.wall.position = 0.05;
  s.wall.stiffness = 2e4;
  s.wall.damping = 50.0;
  s.op.shape = ts::ForceShape::kSine;
  s.op.amplitude = 5.0;
  s.op.frequency = 1.0;
  const ts::TeleopResult sim = ts::simulate_teleop(s);
  ASSERT_EQ(sim.verdict, ts::Verdict::kStable) << sim.verdict_reason;
  ASSERT_GT(sim.metrics.peak_contact_force, 10.0);  // the slave did push on the wall
  const auto& tr = sim.trace;
  ts::ReplayLog L{tr["t"], tr["xm"], tr["vm"], tr["fh"], tr["xs"], tr["vs"], tr["fe"], {}};
  ts::ReplayConfig c;
  c.sample_time = s.T;
  c.mbar_m = 1.0;
  c.kbar_m = 4.0;
  c.mbar_s = 1.0;
  c.kbar_s = 100.0;
  const ts::ReplayResult r = ts::replay(L, c);
  ASSERT_EQ(r.status, ts::ReplayStatus::kOk);
  EXPECT_FALSE(r.network_active);
  for (Detector d : {Detector::kTotal, Detector::kNonConservative})
    EXPECT_EQ(det(r, d).active_samples, 0u) << ts::to_string(d) << " min " << det(r, d).min_value;
  EXPECT_GT(r.series["E"].back(), 1.0);
  EXPECT_GE(det(r, Detector::kTotal).min_value, 0.0);
  EXPECT_GE(det(r, Detector::kNonConservative).min_value, 0.0);
  EXPECT_LT(det(r, Detector::kTwoSidedMaster).min_value, -0.1);  // the conservatism of (4.41)
  EXPECT_FALSE(r.series["active"].empty());
  for (double a : r.series["active"]) ASSERT_EQ(a, 0.0);
  std::printf("passive log: min E %.4g J, min E_nc %.4g J, min W_m %.4g J, min W_s %.4g J\n",
              det(r, Detector::kTotal).min_value, det(r, Detector::kNonConservative).min_value,
              det(r, Detector::kTwoSidedMaster).min_value, det(r, Detector::kTwoSidedSlave).min_value);
}

// An injected active segment: 1 W in at the master throughout, 5 W out at the slave over
// [2, 3) s, E0 = 0.01 J. Rectangular sums: E = t + T - 5 (t - 2 + T) = 10 - 4 t - 4 T on [2, 3):
// below -E0 from the first sample after t = 2.5025 - T (t = 2.5 s; the continuous-time crossing
// is 2.5025 s); after 3 s E = t + T - 5, back above -E0 at the first sample t >= 4.99 - T
// (4.988 s; continuous 4.99 s); minimum -2 J at the last sample before 3 s. The trend
// (leaky peak, tau = 1 s) draws down 4 tau (1 - exp(-(t - 2)/tau)) and crosses Ebar = 0.05 J at
// t = 2 - tau ln(1 - Ebar/(4 tau)) = 2.01258 s.
TEST(SimReplay, InjectedActiveSegmentDetectedAtTheRightTime) {
  const ts::ReplayLog L = make_log(2000, 0.0, kT, [](double t, std::size_t k) {
    const bool out = k >= 500 && k < 750;  // t in [2, 3)
    return std::array<double, 6>{t, 1.0, 1.0, t, 1.0, out ? 5.0 : 0.0};
  });
  ts::ReplayConfig c;
  c.two_state = false;
  c.E0 = 0.01;
  const ts::ReplayResult r = ts::replay(L, c);
  ASSERT_EQ(r.status, ts::ReplayStatus::kOk);
  const auto total = intervals_of(r, Detector::kTotal);
  ASSERT_EQ(total.size(), 1u);
  EXPECT_EQ(total[0].first_row, 625u);  // t = 2.5 s
  EXPECT_EQ(total[0].end_row, 1247u);   // t = 4.988 s
  EXPECT_NEAR(total[0].start, 2.5025, kT);  // within one sample of the continuous-time crossing
  EXPECT_NEAR(total[0].end, 4.99, kT);
  EXPECT_FALSE(total[0].open);
  EXPECT_NEAR(total[0].min_value, -2.0, 1e-9);
  EXPECT_NEAR(total[0].t_min, 3.0 - kT, 1e-9);
  const auto trend = intervals_of(r, Detector::kTotalTrend);
  ASSERT_GE(trend.size(), 1u);
  const double t_trend = 2.0 - std::log(1.0 - 0.05 / 4.0);
  EXPECT_NEAR(trend[0].start, t_trend, kT) << trend[0].start;
  std::printf("injected segment: total active [%.4f, %.4f] s (closed form [%.4f, %.4f]), trend from %.4f s "
              "(closed form %.5f)\n",
              total[0].start, total[0].end, 2.5025, 4.99, trend[0].start, t_trend);
  // without delay the slave-side observer is the central one, and the two-sided slave port
  // (nothing incoming at the slave, nothing outgoing at the master) sees exactly E
  EXPECT_EQ(r.series["E_obs"], r.series["E"]);
  for (std::size_t k = 0; k < L.t.size(); ++k) ASSERT_DOUBLE_EQ(r.series["W_s"][k], r.series["E"][k]) << k;
  // the two-sided test has no E0: W_s = E < 0 from t = 2.5 - T on (E = 0 there exactly: a tie)
  EXPECT_GE(det(r, Detector::kTwoSidedSlave).first_active, 2.496 - 1e-9);
  EXPECT_LE(det(r, Detector::kTwoSidedSlave).first_active, total[0].start);
  EXPECT_EQ(det(r, Detector::kTwoSidedMaster).active_samples, 0u);
  // the active flag follows (4.32)
  EXPECT_EQ(r.series["active"][total[0].first_row], 1.0);
  EXPECT_EQ(r.series["active"][total[0].first_row - 1], 0.0);
}

// Two-sided observer (4.41) with delay d = 0.1 s (D = 25 samples): 1 W enters at the master from
// t = 0; the slave gives 1 W out from sample 10 (t = 0.04 s), before any of the master's energy
// can have arrived: W_s = E_in^m(t - d) - E_out^s = T (k - D + 1) - T (k - 10 + 1) = -15 T for
// k >= D. Without delay (d = 0) the same log is passive at the slave port (W_s = 10 T); slave
// output starting at sample 30 > D is passive too (W_s = 5 T).
TEST(SimReplay, TwoSidedObserverWithDelay) {
  auto log = [](std::size_t k_out) {
    return make_log(1000, 0.0, kT, [k_out](double t, std::size_t k) {
      return std::array<double, 6>{t, 1.0, 1.0, t, 1.0, k >= k_out ? 1.0 : 0.0};
    });
  };
  ts::ReplayConfig c;
  c.delay = 0.1;
  c.two_state = false;
  ts::ReplayResult r = ts::replay(log(10), c);
  ASSERT_EQ(r.status, ts::ReplayStatus::kOk);
  EXPECT_EQ(r.delay_samples, 25u);
  const auto& Ws = r.series["W_s"];
  for (std::size_t k = 10; k < 25; ++k) ASSERT_NEAR(Ws[k], -kT * static_cast<double>(k - 9), 1e-12) << k;
  for (std::size_t k = 25; k < Ws.size(); ++k) ASSERT_NEAR(Ws[k], -15 * kT, 1e-10) << k;
  auto iv = intervals_of(r, Detector::kTwoSidedSlave);
  ASSERT_EQ(iv.size(), 1u);
  EXPECT_EQ(iv[0].first_row, 10u);
  EXPECT_TRUE(iv[0].open);
  EXPECT_EQ(det(r, Detector::kTwoSidedMaster).active_samples, 0u);  // W_m = E_in^s(t - d) - 0 >= 0
  // the central energy E = E_m + E_s = T (k + 1) - T (k - 9) = 10 T >= 0: passive as a whole;
  // the two-sided test is only sufficient (4.41 => 4.40)
  EXPECT_EQ(det(r, Detector::kTotal).active_samples, 0u);
  // the slave-side observer sees E^m(t - d) + E^s(t): 25 samples of master energy missing
  EXPECT_NEAR(r.series["E_obs"].back(), -15 * kT, 1e-10);

  c.delay = 0.0;
  r = ts::replay(log(10), c);
  EXPECT_EQ(det(r, Detector::kTwoSidedSlave).active_samples, 0u);
  EXPECT_NEAR(r.series["W_s"].back(), 10 * kT, 1e-10);
  c.delay = 0.1;
  r = ts::replay(log(30), c);
  EXPECT_EQ(det(r, Detector::kTwoSidedSlave).active_samples, 0u);
  EXPECT_NEAR(r.series["W_s"].back(), 5 * kT, 1e-10);
  // a delay that is not a multiple of T rounds up: 0.0981 s -> 25 samples, 0.1001 s -> 26
  c.delay = 0.0981;
  EXPECT_EQ(ts::replay(log(30), c).delay_samples, 25u);
  c.delay = 0.1001;
  EXPECT_EQ(ts::replay(log(30), c).delay_samples, 26u);
}

// (4.33)-(4.37) on an ideal impedance master, mbar x'' + bbar x' + kbar x = f_h, x = A sin(w t),
// with the slave tracking exactly (x~_s = 0, f_e = 0): E_nc = int bbar x'^2 =
// bbar A^2 w^2 (t/2 + sin(2 w t)/(4 w)) (closed form, trapezoidal error O(T^2)). Off resonance
// (mbar w^2 = 25 != kbar = 100) the stored energy swings between 0.125 and 0.5 J every quarter
// period, so the trend of E fires (the false detections of 4.4.2) while E_nc's does not.
TEST(SimReplay, NonConservativeObserverClosedForm) {
  const double A = 0.1, w = 5.0, mbar = 1.0, bbar = 0.5, kbar = 100.0;
  auto run = [&](double T, double& max_err) {
    const auto n = static_cast<std::size_t>(std::lround(10.0 / T));
    const ts::ReplayLog L = make_log(n, 0.0, T, [&](double t, std::size_t) {
      const double x = A * std::sin(w * t), v = A * w * std::cos(w * t), a = -A * w * w * std::sin(w * t);
      return std::array<double, 6>{x, v, mbar * a + bbar * v + kbar * x, x, v, 0.0};
    });
    ts::ReplayConfig c;
    c.mbar_m = mbar;
    c.kbar_m = kbar;
    c.mbar_s = 0.0;
    c.kbar_s = 0.0;
    c.two_state = false;
    ts::ReplayResult r = ts::replay(L, c);
    max_err = 0.0;
    for (std::size_t k = 0; k < L.t.size(); ++k) {
      const double t = L.t[k];
      const double exact = bbar * A * A * w * w * (t / 2 + std::sin(2 * w * t) / (4 * w));
      max_err = std::max(max_err, std::abs(r.series["E_nc"][k] - exact));
    }
    return r;
  };
  double max_err = 0.0, max_err_half = 0.0;
  const ts::ReplayResult r = run(kT, max_err);
  ASSERT_EQ(r.status, ts::ReplayStatus::kOk);
  run(kT / 2, max_err_half);
  EXPECT_LT(max_err, 1e-4) << max_err;  // final value 0.625 J
  EXPECT_GT(max_err / max_err_half, 3.5) << "trapezoidal rule: error O(T^2)";
  EXPECT_EQ(det(r, Detector::kNonConservative).active_samples, 0u);
  EXPECT_EQ(det(r, Detector::kNonConservativeTrend).active_samples, 0u);
  EXPECT_GT(det(r, Detector::kTotalTrend).active_samples, 100u);  // conservative swings deceive the trend
  std::printf("E_nc closed form: max error %.3g J (%.3g J at T/2); trend of E active %zu samples, of E_nc %zu\n",
              max_err, max_err_half,
              det(r, Detector::kTotalTrend).active_samples, det(r, Detector::kNonConservativeTrend).active_samples);
}

namespace {
ts::ReplayConfig config_of(const ts::TeleopScenario& s) {
  ts::ReplayConfig c;
  c.sample_time = s.T;
  c.delay = s.channel.delay;
  c.kp = s.channel.kp;
  c.energy_threshold = s.adaptation.two_state.E_bar;
  c.recover_fraction = s.adaptation.two_state.recover_fraction;
  c.dwell = s.adaptation.two_state.dwell;
  c.require_contact = s.adaptation.two_state.require_contact;
  c.restore_requires_no_contact = s.adaptation.two_state.restore_requires_no_contact;
  c.trend_tau = s.adaptation.trend_tau;
  c.contact_force = s.adaptation.contact_force;
  c.contact_release_time = s.adaptation.contact_release_time;
  return c;
}
}  // namespace

// The two-state logic replayed offline on a log of the simulator, where the same runtime class
// ran online (d = 1 s, data/scenarios/two_state.json), makes the same switches sample for
// sample, also after a round trip through the CSV file.
TEST(SimReplay, TwoStateMatchesTheOnlineLogic) {
  const ts::TeleopScenario s = ts::load_scenario(std::string(TELETUNE_SOURCE_DIR) + "/data/scenarios/two_state.json");
  ASSERT_EQ(s.adaptation.mode, ts::AdaptationMode::kTwoState);
  const ts::TeleopResult sim = ts::simulate_teleop(s);
  const auto& tr = sim.trace;
  ASSERT_GE(sim.metrics.profile_switches, 2);
  const ts::ReplayConfig c = config_of(s);
  auto check = [&](const ts::ReplayLog& L, const char* what) {
    const ts::ReplayResult r = ts::replay(L, c);
    ASSERT_EQ(r.status, ts::ReplayStatus::kOk) << r.message;
    EXPECT_EQ(r.delay_samples, 250u);
    EXPECT_EQ(static_cast<int>(r.switches.size()), sim.metrics.profile_switches) << what;
    EXPECT_NEAR(r.time_in_L, sim.metrics.time_in_L, 1e-9) << what;
    for (std::size_t k = 0; k < tr.rows(); ++k) {
      ASSERT_EQ(r.series["E_obs"][k], tr["E_obs"][k]) << what << " row " << k;
      ASSERT_EQ(r.series["trend_obs"][k], tr["trend"][k]) << what << " row " << k;
      ASSERT_EQ(r.series["profile"][k], tr["profile"][k]) << what << " row " << k;
    }
    // every switch is where the online profile column changes
    for (const auto& sw : r.switches) {
      ASSERT_GT(sw.row, 0u);
      EXPECT_NE(tr["profile"][sw.row], tr["profile"][sw.row - 1]) << what;
      EXPECT_EQ(sw.to == teletune::control::ImpedanceState::kL ? 1.0 : 0.0, tr["profile"][sw.row]);
    }
    std::printf("%s: %zu switches, first H->L at %.3f s, time in L %.3f s\n", what, r.switches.size(),
                r.switches.empty() ? -1.0 : r.switches.front().t, r.time_in_L);
  };
  check(ts::ReplayLog{tr["t"], tr["xm"], tr["vm"], tr["fh"], tr["xs"], tr["vs"], tr["fe"], {}}, "in memory");
  // this log's time column gives T = 39.996 s / 9999 = 0.004 s to the last bit: same result
  // without the sample time
  ts::ReplayConfig c0 = c;
  c0.sample_time = 0.0;
  const ts::ReplayResult r0 =
      ts::replay(ts::ReplayLog{tr["t"], tr["xm"], tr["vm"], tr["fh"], tr["xs"], tr["vs"], tr["fe"], {}}, c0);
  EXPECT_EQ(r0.T, s.T);
  EXPECT_EQ(r0.series["profile"], tr["profile"]);

  const std::string file = std::string(TELETUNE_BINARY_DIR) + "/test_replay_two_state.csv";
  {
    std::ofstream(file) << ts::trace_csv({{"run", &tr}});
  }
  const teletune::CsvTable t = teletune::read_csv_columns(file, {"t", "xm", "vm", "fh", "xs", "vs", "fe"});
  std::remove(file.c_str());
  check(ts::ReplayLog{t.column("t"), t.column("xm"), t.column("vm"), t.column("fh"), t.column("xs"), t.column("vs"),
                      t.column("fe"), {}},
        "through CSV");
}

// Source "slave" with --trapezoidal (a what-if the runtime does not have): the E_obs/trend_obs
// series follow the option (an observer with the trapezoidal rule, stepped here independently on
// the same delayed signals), while the switching stays the runtime scheduler's (rectangular rule),
// so the switches equal those of the default replay.
TEST(SimReplay, SlaveSourceWithTrapezoidalSeriesFollowTheOptionSwitchesTheRuntime) {
  const ts::TeleopScenario s = ts::load_scenario(std::string(TELETUNE_SOURCE_DIR) + "/data/scenarios/two_state.json");
  const ts::TeleopResult sim = ts::simulate_teleop(s);
  const auto& tr = sim.trace;
  const ts::ReplayLog L{tr["t"], tr["xm"], tr["vm"], tr["fh"], tr["xs"], tr["vs"], tr["fe"], {}};
  ts::ReplayConfig c = config_of(s);
  const ts::ReplayResult base = ts::replay(L, c);
  c.trapezoidal = true;
  const ts::ReplayResult r = ts::replay(L, c);
  ASSERT_EQ(r.status, ts::ReplayStatus::kOk) << r.message;
  teletune::control::PassivityObserverConfig pc;
  pc.T = s.T;
  pc.trapezoidal = true;
  pc.trend = {s.T, c.trend_tau, c.energy_threshold};
  teletune::control::PassivityObserver po(pc);
  const std::size_t D = r.delay_samples;
  std::size_t differ = 0;
  for (std::size_t k = 0; k < tr.rows(); ++k) {
    const std::size_t j = k >= D ? k - D : 0;
    po.step(k >= D ? tr["fh"][j] : 0.0, tr["vm"][j], tr["fe"][k], tr["vs"][k]);
    ASSERT_EQ(r.series["E_obs"][k], po.energy()) << "row " << k;
    ASSERT_EQ(r.series["trend_obs"][k], po.trend()) << "row " << k;
    if (r.series["E_obs"][k] != base.series["E_obs"][k]) ++differ;
  }
  EXPECT_GT(differ, tr.rows() / 2);  // the option changes the series ...
  ASSERT_EQ(r.switches.size(), base.switches.size());  // ... not the runtime's decisions
  for (std::size_t i = 0; i < r.switches.size(); ++i) EXPECT_EQ(r.switches[i].row, base.switches[i].row);
  EXPECT_EQ(r.series["profile"], base.series["profile"]);
}

// External force observer (6.5) on an exactly discretised slave, m v' + b v = u_s - f_e with
// zero-order-hold u_s and f_e: f_e = 0, then a 3 N step at 1 s, then 3 + sin(2 t) from 3 s.
TEST(SimReplay, MomentumObserverRecoversTheExternalForce) {
  const double m = 1.2, b = 2.6, a = std::exp(-b * kT / m);
  auto fe_of = [](double t) { return t < 1.0 ? 0.0 : (t < 3.0 ? 3.0 : 3.0 + std::sin(2.0 * t)); };
  ts::ReplayLog L;
  double v = 0.0, x = 0.0;
  for (std::size_t k = 0; k < 1500; ++k) {  // 6 s
    const double t = static_cast<double>(k) * kT;
    const double u = 2.0 + 5.0 * std::sin(3.0 * t), fe = fe_of(t);
    L.t.push_back(t);
    L.x_m.push_back(x);
    L.v_m.push_back(v);
    L.f_h.push_back(0.0);
    L.x_s.push_back(x);
    L.v_s.push_back(v);
    L.f_e.push_back(fe);
    L.u_s.push_back(u);
    const double v_inf = (u - fe) / b;
    x += v_inf * kT + (v - v_inf) * (m / b) * (1.0 - a);
    v = v_inf + (v - v_inf) * a;
  }
  ts::ReplayConfig c;
  c.two_state = false;
  c.slave_mass = m;
  c.slave_damping = b;
  c.momentum_gain = 50.0;
  ts::ReplayResult r = ts::replay(L, c);
  ASSERT_EQ(r.status, ts::ReplayStatus::kOk);
  ASSERT_TRUE(r.momentum.ran);
  const auto& fe_hat = r.series["f_e_hat"];
  EXPECT_NEAR(fe_hat[740], 3.0, 0.01);   // t = 2.96 s, 39 time constants after the step
  EXPECT_NEAR(fe_hat[240], 0.0, 0.01);   // t = 0.96 s
  // left: the Euler step of the friction term in (6.5), ~ b T^2 v'/2 per sample
  EXPECT_LT(r.momentum.rms_error_filtered, 0.02);
  EXPECT_LT(r.momentum.rms_error, 0.3);  // includes the 1/k = 20 ms lag at the step and on the sine
  EXPECT_NEAR(r.momentum.settle_time, 0.1, 1e-12);
  std::printf("momentum observer: rms %.4g N, rms against the lag-matched force %.4g N, max %.4g N (rms f_e %.4g N)\n",
              r.momentum.rms_error, r.momentum.rms_error_filtered, r.momentum.max_abs_error, r.momentum.rms_fe);
  const double good = r.momentum.rms_error_filtered;
  // a 20 % mass error shows up in the comparison
  c.slave_mass = 1.2 * m;
  r = ts::replay(L, c);
  EXPECT_GT(r.momentum.rms_error_filtered, 10 * good);
  std::printf("momentum observer with m_hat 20 %% high: rms against the lag-matched force %.4g N\n",
              r.momentum.rms_error_filtered);
  // no command column: no momentum observer
  L.u_s.clear();
  r = ts::replay(L, c);
  EXPECT_FALSE(r.momentum.ran);
  EXPECT_FALSE(r.series.has("f_e_hat"));
  // k T >= 2 is refused
  L.u_s.assign(L.t.size(), 0.0);
  c.momentum_gain = 600.0;
  EXPECT_THROW(ts::replay(L, c), std::invalid_argument);
}

TEST(SimReplay, TimeBaseAndDataErrors) {
  auto zero = [](double, std::size_t) { return std::array<double, 6>{}; };
  ts::ReplayLog L = make_log(300, 0.0, kT, zero);
  L.t[100] += 0.5 * kT;  // steps of 1.5 T and 0.5 T
  ts::ReplayResult r = ts::replay(L, {});
  EXPECT_EQ(r.status, ts::ReplayStatus::kIrregularTime);
  EXPECT_EQ(r.bad_row, 100u);
  EXPECT_EQ(r.bad_column, "t");
  EXPECT_NE(r.message.find("irregular"), std::string::npos);
  EXPECT_EQ(r.series.rows(), 0u);
  // within the tolerance: accepted (0.5 % jitter, default tolerance 1 %)
  L = make_log(300, 0.0, kT, zero);
  L.t[100] += 0.005 * kT;
  EXPECT_EQ(ts::replay(L, {}).status, ts::ReplayStatus::kOk);
  L.t[100] = L.t[99];
  r = ts::replay(L, {});
  EXPECT_EQ(r.status, ts::ReplayStatus::kTimeNotIncreasing);
  EXPECT_EQ(r.bad_row, 100u);
  L = make_log(300, 0.0, kT, zero);
  ts::ReplayConfig c;
  c.sample_time = 0.001;
  EXPECT_EQ(ts::replay(L, c).status, ts::ReplayStatus::kSampleTimeMismatch);
  c.sample_time = kT * 1.001;  // within 1 %: used as given
  r = ts::replay(L, c);
  EXPECT_EQ(r.status, ts::ReplayStatus::kOk);
  EXPECT_EQ(r.T, kT * 1.001);
  L.v_s[7] = std::nan("");
  r = ts::replay(L, {});
  EXPECT_EQ(r.status, ts::ReplayStatus::kNonFinite);
  EXPECT_EQ(r.bad_row, 7u);
  EXPECT_EQ(r.bad_column, "v_s");
  EXPECT_EQ(ts::replay(make_log(1, 0.0, kT, zero), {}).status, ts::ReplayStatus::kTooFewSamples);
}
