// ImpedanceScheduler (runtime variable impedance, thesis 4.5): its observers against a brute-force
// recomputation from the slave-site signals (the delayed packet for the master), the contact
// release timer, the two-state and continuous laws against the adapters run by hand, retargeting
// of real slave controllers, NaN freezing, config validation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "teletune/control/impedance_scheduler.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/smc.hpp"

using namespace teletune::control;

namespace {

// A slave controller stand-in that records the targets it is given.
struct Recorder {
  std::vector<ImpedanceTarget> got;
  bool accept = true;
  bool set_target(const ImpedanceTarget& t) noexcept {
    if (!accept) return false;
    got.push_back(t);  // allocation is fine here: this is a test double, not real-time code
    return true;
  }
};

ImpedanceSchedulerConfig config(AdaptationMode m, AdaptationObserver o) {
  ImpedanceSchedulerConfig c;
  c.T = 0.004;
  c.mode = m;
  c.observer = o;
  c.two_state.H = {2.0, 40.0, 200.0};
  c.two_state.L = {1.0, 10.0, 20.0};
  c.two_state.E_bar = 0.01;
  c.two_state.dwell = 0.1;
  c.continuous.H = c.two_state.H;
  c.continuous.L = c.two_state.L;
  c.continuous.E_dead = 0.001;
  c.continuous.E_span = 0.02;
  c.fixed = {1.5, 15.0, 50.0};
  c.trend_tau = 0.5;
  c.contact_force = 1.0;
  c.contact_release_time = 0.2;
  c.master_target = {1.0, 4.0, 4.0};
  c.kp = 1.2;
  return c;
}

// Seeded random slave-site samples with a contact episode (f_e > 1 N) in [200, 600).
std::vector<SlaveSignals> samples(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<SlaveSignals> out;
  double xs = 0, xm = 0;
  for (int k = 0; k < n; ++k) {
    SlaveSignals s;
    s.xsd = 0.05 * std::sin(0.02 * k) + 0.01 * g(rng);
    s.xmd_d = 0.05 * std::sin(0.02 * k - 0.3) + 0.01 * g(rng);
    xs += 0.004 * s.xsd;
    xm += 0.004 * s.xmd_d;
    s.xs = xs;
    s.xm_d = xm;
    s.fh_d = 2.0 * std::sin(0.015 * k) + 0.3 * g(rng);
    s.fe = (k >= 200 && k < 600) ? 3.0 + 2.0 * std::sin(0.1 * k) + 0.5 * g(rng) : 0.2 * std::fabs(g(rng));
    s.fe_dd = 0.0;
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(ImpedanceScheduler, DefaultsAreValidAndBadConfigsNameTheField) {
  EXPECT_NO_THROW(ImpedanceScheduler{ImpedanceSchedulerConfig{}});
  auto expect_bad = [](ImpedanceSchedulerConfig c, const char* field) {
    try {
      ImpedanceScheduler s(c);
      ADD_FAILURE() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ImpedanceSchedulerConfig c;
  c.T = 0.0;
  expect_bad(c, "T");
  c = {};
  c.trend_tau = -1.0;
  expect_bad(c, "trend_tau");
  c = {};
  c.contact_release_time = std::numeric_limits<double>::quiet_NaN();
  expect_bad(c, "contact_release_time");
  c = {};
  c.fixed.ms = 0.0;
  expect_bad(c, "fixed.ms");
  c = {};
  c.two_state.L.bs = -1.0;
  expect_bad(c, "L.bs");
  c = {};
  c.mode = AdaptationMode::kContinuous;
  c.continuous.E_span = 0.0;
  expect_bad(c, "E_span");
}

// kSlaveReceived: E = sum T (f_h^d x_m'^d - f_e x_s') (rectangular), trend = E - leaky peak.
TEST(ImpedanceScheduler, SlaveReceivedObserverIsThePacketEnergy) {
  const auto sig = samples(1000, 7);
  ImpedanceScheduler s(config(AdaptationMode::kFixed, AdaptationObserver::kSlaveReceived));
  const double T = 0.004, a = std::exp(-T / 0.5);
  double E = 0.0, ref = 0.0;
  for (std::size_t k = 0; k < sig.size(); ++k) {
    ASSERT_EQ(s.step(sig[k]), StepStatus::kOk);
    E += T * (sig[k].fh_d * sig[k].xmd_d - sig[k].fe * sig[k].xsd);
    ref = k == 0 ? E : std::max(E, E + a * (ref - E));
    ASSERT_NEAR(s.energy(), E, 1e-12 * (1.0 + std::fabs(E))) << k;
    ASSERT_NEAR(s.trend(), E - ref, 1e-12 * (1.0 + std::fabs(E))) << k;
  }
  EXPECT_LT(s.trend(), 0.0);  // the seeded signals do lose energy somewhere
}

// kNonConservative: trapezoidal port energies minus the stored energy of the master (from the
// delayed packet) and of the slave with its current profile.
TEST(ImpedanceScheduler, NonConservativeObserverUsesTheDelayedPacket) {
  const auto sig = samples(800, 11);
  const ImpedanceSchedulerConfig c = config(AdaptationMode::kFixed, AdaptationObserver::kNonConservative);
  ImpedanceScheduler s(c);
  const double T = c.T;
  double Em = 0, Es = 0, Ec0 = 0;
  for (std::size_t k = 0; k < sig.size(); ++k) {
    const SlaveSignals& x = sig[k];
    s.step(x);
    if (k > 0) {
      const SlaveSignals& p = sig[k - 1];
      Em += 0.5 * T * (x.fh_d * x.xmd_d + p.fh_d * p.xmd_d);
      Es -= 0.5 * T * (x.fe * x.xsd + p.fe * p.xsd);
    }
    const double xt = x.xs - c.kp * x.xm_d, xtd = x.xsd - c.kp * x.xmd_d;
    const double Ec = 0.5 * (c.master_target.mbar * x.xmd_d * x.xmd_d + c.master_target.kbar * x.xm_d * x.xm_d +
                             c.fixed.ms * xtd * xtd + c.fixed.ks * xt * xt);
    if (k == 0) Ec0 = Ec;
    ASSERT_NEAR(s.energy(), Em + Es - (Ec - Ec0), 1e-12) << k;
  }
}

// Contact while f_e > contact_force and for contact_release_time after the last such sample.
TEST(ImpedanceScheduler, ContactReleaseTime) {
  ImpedanceScheduler s(config(AdaptationMode::kFixed, AdaptationObserver::kSlaveReceived));
  SlaveSignals x{};
  for (int k = 0; k < 100; ++k) {
    x.fe = (k >= 10 && k < 20) ? 2.0 : (k == 30 ? 1.5 : 0.5);  // a bounce at 30 keeps the contact
    s.step(x);
    const int last = k < 10 ? -1 : (k < 20 ? k : (k < 30 ? 19 : 30));
    // release_time 0.2 s = 50 samples: in contact for k - last < 50 (boundary sample skipped)
    if (last < 0) {
      EXPECT_FALSE(s.in_contact()) << k;
    } else if (k - last < 49) {
      EXPECT_TRUE(s.in_contact()) << k;
    } else if (k - last > 50) {
      EXPECT_FALSE(s.in_contact()) << k;
    }
  }
  EXPECT_FALSE(s.in_contact());
}

// Two-state: the scheduler equals TwoStateImpedance run by hand on (trend, contact), and the slave
// controller is retargeted exactly at the first step and at each switch.
TEST(ImpedanceScheduler, TwoStateMatchesTheAdapterAndRetargetsOnSwitches) {
  for (AdaptationObserver o : {AdaptationObserver::kSlaveReceived, AdaptationObserver::kNonConservative}) {
    const ImpedanceSchedulerConfig c = config(AdaptationMode::kTwoState, o);
    ImpedanceScheduler s(c);
    TwoStateImpedanceConfig tc = c.two_state;
    tc.T = c.T;
    TwoStateImpedance ref(tc);
    Recorder slave;
    const auto sig = samples(3000, 3);
    double last_contact = -1.0;
    std::size_t expected_calls = 1;  // the first step applies the initial profile
    for (std::size_t k = 0; k < sig.size(); ++k) {
      ASSERT_EQ(s.step(sig[k], slave), StepStatus::kOk);
      const double t = static_cast<double>(k) * c.T;
      if (sig[k].fe > c.contact_force) last_contact = t;
      const bool contact = last_contact >= 0.0 && t - last_contact < c.contact_release_time;
      const ImpedanceState before = ref.state();
      ref.step(s.trend(), contact);
      if (ref.state() != before) ++expected_calls;
      ASSERT_EQ(s.state(), ref.state()) << k;
      ASSERT_EQ(slave.got.size(), expected_calls) << k;
      ASSERT_EQ(slave.got.back().kbar, ref.profile().ks) << k;
      ASSERT_EQ(s.target().bbar, ref.profile().bs);
      ASSERT_EQ(s.nc_observer().config().kbar_s, ref.profile().ks);
    }
    EXPECT_GE(s.switches(), 2) << "the seeded run must switch to L and back";
    EXPECT_EQ(s.switches(), ref.switches());
  }
}

TEST(ImpedanceScheduler, ContinuousBlendsEveryStep) {
  const ImpedanceSchedulerConfig c = config(AdaptationMode::kContinuous, AdaptationObserver::kSlaveReceived);
  ImpedanceScheduler s(c);
  ContinuousAdaptationConfig cc = c.continuous;
  cc.T = c.T;
  ContinuousImpedanceAdaptation ref(cc);
  SlaveSmcConfig sc;
  SlaveSmc slave(sc);
  double max_rho = 0.0;
  for (const SlaveSignals& x : samples(2000, 5)) {
    s.step(x, slave);
    ref.step(std::max(0.0, -s.trend()));
    ASSERT_EQ(s.rho(), ref.rho());
    ASSERT_EQ(slave.config().device.target.kbar, ref.profile().ks);
    ASSERT_EQ(slave.surface().target().mbar, ref.profile().ms);
    slave.step(x);
    max_rho = std::max(max_rho, s.rho());
  }
  EXPECT_GT(max_rho, 0.1);
}

// A predictive slave SMC retargeted by the scheduler keeps its delay line and its surface integral.
TEST(ImpedanceScheduler, RetargetsAPredictiveControllerWithoutTouchingItsBuffer) {
  ImpedanceScheduler s(config(AdaptationMode::kTwoState, AdaptationObserver::kSlaveReceived));
  PredictiveSlaveSmcConfig pc;
  pc.delay_steps = 4;
  PredictiveSlaveSmc<8> slave(pc);
  int switches_seen = 0;
  ImpedanceState prev = s.state();
  for (const SlaveSignals& x : samples(3000, 3)) {
    double buf[4];
    for (int j = 0; j < 4; ++j) buf[j] = slave.past_command(j);
    const double iota = slave.surface().integral();
    s.step(x, slave);
    if (s.state() != prev) {
      ++switches_seen;
      for (int j = 0; j < 4; ++j) ASSERT_EQ(slave.past_command(j), buf[j]);
      ASSERT_EQ(slave.surface().integral(), iota);
      ASSERT_EQ(slave.config().base.device.target.kbar, s.profile().ks);
      prev = s.state();
    }
    slave.step(x);
  }
  EXPECT_GE(switches_seen, 2);
}

TEST(ImpedanceScheduler, NonFiniteSampleFreezesIt) {
  ImpedanceScheduler s(config(AdaptationMode::kTwoState, AdaptationObserver::kNonConservative));
  Recorder slave;
  const auto sig = samples(400, 9);
  for (int k = 0; k < 300; ++k) s.step(sig[static_cast<std::size_t>(k)], slave);
  const double E = s.energy(), tr = s.trend();
  const bool contact = s.in_contact();
  const std::size_t calls = slave.got.size();
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (int field = 0; field < 6; ++field) {
      SlaveSignals x = sig[300];
      double* f[] = {&x.xs, &x.xsd, &x.fe, &x.xm_d, &x.xmd_d, &x.fh_d};
      *f[field] = bad;
      EXPECT_EQ(s.step(x, slave), StepStatus::kNonFiniteInput) << field;
      EXPECT_FALSE(s.target_changed());
    }
  }
  EXPECT_EQ(s.energy(), E);
  EXPECT_EQ(s.trend(), tr);
  EXPECT_EQ(s.in_contact(), contact);
  EXPECT_EQ(slave.got.size(), calls);
  // it resumes as if the bad samples had not been there
  ImpedanceScheduler twin(config(AdaptationMode::kTwoState, AdaptationObserver::kNonConservative));
  for (int k = 0; k < 300; ++k) twin.step(sig[static_cast<std::size_t>(k)]);
  for (int k = 300; k < 400; ++k) {
    s.step(sig[static_cast<std::size_t>(k)]);
    twin.step(sig[static_cast<std::size_t>(k)]);
  }
  EXPECT_EQ(s.energy(), twin.energy());
  EXPECT_EQ(s.state(), twin.state());
}

TEST(ImpedanceScheduler, ARefusedTargetIsReported) {
  ImpedanceScheduler s(config(AdaptationMode::kFixed, AdaptationObserver::kSlaveReceived));
  Recorder slave;
  slave.accept = false;
  EXPECT_EQ(s.step(SlaveSignals{}, slave), StepStatus::kSaturated);  // first step applies `fixed`
  EXPECT_EQ(s.target().kbar, 50.0);
  EXPECT_EQ(s.step(SlaveSignals{}, slave), StepStatus::kOk);  // nothing to apply
}

// The contact rule the scheduler and the offline replay share: f_e above the threshold starts a
// contact, a bounce shorter than the release time keeps it, a release this long ends it.
TEST(ContactDetector, BounceIsNotAReleaseAndTheReleaseTimeCounts) {
  const double T = 0.01;
  teletune::control::ContactDetector c(0.5, 0.1, T);  // release after 10 samples at or below 0.5 N
  EXPECT_FALSE(c.step(0.0));
  EXPECT_FALSE(c.step(0.5));  // at the threshold: not contact
  EXPECT_TRUE(c.step(0.6));   // sample 2: contact
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(c.step(0.0)) << "bounce sample " << i;  // 5 samples off
  EXPECT_TRUE(c.step(2.0));  // back in contact at sample 8
  int released_after = -1;
  for (int i = 1; i <= 20 && released_after < 0; ++i)
    if (!c.step(0.0)) released_after = i;
  EXPECT_EQ(released_after, 10);  // t - t_last = 10 T = 0.1 s is no longer < release time
  c.reset();
  EXPECT_FALSE(c.in_contact());
  EXPECT_FALSE(c.step(0.4));
}
