// Controller factory: builds every configured controller from a tuning file, closed-loop steps on
// 1-DOF plants written here (sigma converges), step() and the online setters allocate nothing
// (operator new counted here, malloc/free interposed by c_alloc_hooks.hpp), set_target of every
// DeviceSmc variant, the runtime impedance scheduler, and NaN/inf injection into everything built.
#include "../control/c_alloc_hooks.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>
#include <new>

#include <unistd.h>

#include "teletune/control_io/factory.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"

// Global allocation counter: every operator new in this executable goes through here.
namespace {
std::atomic<long> g_allocations{0};
}
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace teletune;
using namespace teletune::tuning_file;
namespace tc = teletune::control;

namespace {

Json device(const std::string& law, double K = 10.0) {
  Json d;
  d["law"] = law;
  if (law == "super_twisting") d["gains"] = {{"k1", 3.0}, {"k2", 4.0}};
  else if (law == "suboptimal") d["gains"] = {{"u_max", 40.0}, {"alpha_star", 0.5}};
  else if (law == "sign") d["gains"] = {{"K", K}};
  else d["gains"] = {{"K", K}, {"phi", 0.01}};
  d["estimate"] = {{"m_hat", 1.2}, {"b_hat", 2.6}};  // Table 3.1: real m = 1, b = 2
  d["uncertainty"] = {{"zeta_min", 1.1}, {"zeta_max", 1.3}, {"eta_max", 1.0},
                      {"veq_max", 10.0}, {"mu", 0.1},       {"rho_rate_max", 2.0}};
  return d;
}

Tuning base_tuning() {
  Tuning t;
  t.sample_time = 0.001;
  t.design_delay = 0.1;
  t.kp = 1.0;
  t.kf = 0.3;
  t.master = {1.0, 4.0, 4.0};
  t.L = {1.0, 10.0, 20.0, 1.0};
  t.H = {2.0, 40.0, 200.0, 2.0};
  t.switching = {0.07, 0.4, 0.3};
  t.adaptation = {0.02, 0.2, 0.03, 2.0};
  FrictionJoint f;
  f.joint = 2;
  f.model.positive = {0.1, 0.2, 0.3, 50, 0.0};
  f.model.negative = {0.12, -0.21, -0.31, 40, 0.0};
  f.model.qd_threshold = 0.004;
  f.simplified.positive = {0.1, 0.2, 0.2, 0, 0};
  f.simplified.negative = {0.12, -0.21, -0.21, 0, 0};
  f.simplified.qd_threshold = 0.001;
  t.friction.push_back(f);
  return t;
}

std::string write_file(const Tuning& t, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("teletune_factory_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << tuning_to_json(t).dump(2) << "\n";
  return path;
}

// 1-DOF master plant m x'' + b x' = f_m + f_h, integrated over the sample with 10 substeps
// (force held: zero-order hold). Operator force: 1 N step plus 0.5 sin(2 t).
struct MasterLoop {
  double m = 1.0, b = 2.0, x = 0.0, xd = 0.5;  // x'(0) = 0.5 m/s: sigma(0) != 0 without ISMC
  template <class Ctl>
  double run(Ctl& c, double T, int n, double* max_tail = nullptr) {
    double worst = 0.0;
    for (int k = 0; k < n; ++k) {
      const double t = k * T;
      tc::MasterSignals s{x, xd, 1.0 + 0.5 * std::sin(2.0 * t), 0.0};
      EXPECT_NE(c.step(s), tc::StepStatus::kNonFiniteInput);
      const double f = c.force();
      for (int j = 0; j < 10; ++j) {
        const double h = T / 10;
        xd += h * (f + s.fh - b * xd) / m;
        x += h * xd;
      }
      if (k > n / 2) worst = std::max(worst, std::fabs(c.Sigma()));
    }
    if (max_tail) *max_tail = worst;
    return worst;
  }
};

// 1-DOF slave plant ms xs'' + bs xs' = f_s - f_e in free motion (f_e = 0), tracking a master
// trajectory x_m^d = 0.05 sin(t); the actuator may delay the force by `delay` samples.
struct SlaveLoop {
  double m = 1.0, b = 2.0, x = 0.02, xd = 0.0;
  int delay = 0;
  template <class Ctl>
  double run(Ctl& c, double T, int n) {
    std::deque<double> pipe(static_cast<std::size_t>(delay), 0.0);
    double worst = 0.0;
    for (int k = 0; k < n; ++k) {
      const double t = k * T;
      tc::SlaveSignals s{x, xd, 0.05 * std::sin(t), 0.05 * std::cos(t), 0.0, 0.0, 0.0};
      c.step(s);
      pipe.push_back(c.force());
      const double f = pipe.front();
      pipe.pop_front();
      for (int j = 0; j < 10; ++j) {
        const double h = T / 10;
        xd += h * (f - b * xd) / m;
        x += h * xd;
      }
      if (k > n / 2) worst = std::max(worst, std::fabs(c.Sigma()));
    }
    return worst;
  }
};

}  // namespace

TEST(Factory, BuildsEveryConfiguredController) {
  Tuning t = base_tuning();
  t.smc = Json{{"master", device("saturation")}, {"slave", device("super_twisting")}};
  t.smc["master"]["predictive"] = {{"delay_samples", 3}};
  t.smc["master"]["differentiator"] = {{"order", 2}, {"lipschitz", 50.0}};
  t.smc["slave"]["integral_limit"] = 0.2;
  t.smc["slave"]["ismc"] = false;
  const std::string path = write_file(t, "all.json");

  Controllers c = load_controllers(path, {SlaveProfileChoice::kH, 0.5});
  ASSERT_TRUE(c.master && c.slave);
  EXPECT_EQ(c.master->law(), SmcLaw::kSaturation);
  EXPECT_TRUE(c.master->predictive());
  using PM = MasterSmcController::Predictive<tc::FirstOrderSwitching>;
  const PM* pm = std::get_if<PM>(&c.master->controller());
  ASSERT_NE(pm, nullptr);
  EXPECT_EQ(pm->config().delay_steps, 3);
  EXPECT_EQ(pm->config().base.law.K, 10.0);
  EXPECT_EQ(pm->config().base.law.kind, tc::Switching::kSaturation);
  EXPECT_EQ(pm->config().base.device.target.bbar, 4.0);  // master impedance from the file
  EXPECT_EQ(pm->config().base.device.estimate.m_hat, 1.2);
  EXPECT_EQ(pm->config().base.device.kf, 0.3);
  EXPECT_EQ(pm->config().base.surface.dt, 0.001);

  EXPECT_EQ(c.slave->law(), SmcLaw::kSuperTwisting);
  EXPECT_FALSE(c.slave->predictive());
  using SS = SlaveSmcController::Plain<tc::SuperTwisting>;
  const SS* ss = std::get_if<SS>(&c.slave->controller());
  ASSERT_NE(ss, nullptr);
  EXPECT_EQ(ss->config().device.target.kbar, 200.0);  // profile H chosen
  EXPECT_EQ(ss->config().device.master_target.mbar, 1.0);
  EXPECT_EQ(ss->config().surface.integral_limit, 0.2);
  EXPECT_FALSE(ss->config().surface.integral_sliding);
  EXPECT_EQ(ss->config().law.k1, 3.0);

  ASSERT_TRUE(c.master_velocity);
  EXPECT_EQ(c.master_velocity->config().order, 2);
  EXPECT_EQ(c.master_velocity->config().dt, 0.001);
  EXPECT_FALSE(c.slave_velocity);

  EXPECT_EQ(c.passivity.config().T, 0.001);
  EXPECT_EQ(c.passivity.config().trend.threshold, 0.07);
  EXPECT_EQ(c.passivity.config().trend.tau, 0.5);
  EXPECT_EQ(c.passivity_nc.config().kbar_s, 200.0);
  EXPECT_EQ(c.two_state.config().E_bar, 0.07);
  EXPECT_EQ(c.two_state.config().recover_fraction, 0.4);
  EXPECT_EQ(c.two_state.config().dwell, 0.3);
  EXPECT_EQ(c.two_state.config().H.ks, 200.0);
  EXPECT_EQ(c.two_state.config().L.ks, 20.0);
  EXPECT_EQ(c.adaptation.config().tau_to_H, 2.0);
  EXPECT_EQ(c.adaptation.config().E_span, 0.2);
  ASSERT_EQ(c.friction.size(), 1u);
  EXPECT_EQ(c.friction[0].joint, 2);
  EXPECT_NEAR(c.friction[0].torque(0.0, 1.0), 0.2 + 0.1 * std::exp(-50.0) + 0.1, 1e-12);
  EXPECT_NEAR(c.friction[0].torque_simplified(-1.0), -0.21 - 0.12, 1e-12);
  // Without "velocity_lag" the runtime model is the static curve itself.
  EXPECT_FALSE(c.friction[0].runtime.has_memory());
  EXPECT_EQ(c.friction[0].step(0.0, 1.0), c.friction[0].torque(0.0, 1.0));
  // runtime_model simplified_613: the runtime model is the simplified curve (6.13).
  {
    Tuning ts = base_tuning();
    ts.friction[0].runtime_model = "simplified_613";
    Controllers cs = build_controllers(ts, "s.json");
    EXPECT_EQ(cs.friction[0].runtime.curve(), tc::FrictionCurve::kSimplified);
    for (double qd : {-1.0, -0.0005, 0.0, 0.0007, 2.0})
      EXPECT_EQ(cs.friction[0].step(0.3, qd), cs.friction[0].torque_simplified(qd)) << qd;
  }
  // A Tuning built in code with a lag its runtime model would not run is refused, naming the key.
  {
    Tuning tb = base_tuning();
    tb.friction[0].memory_time = 0.03;  // runtime_model left at static_b4
    try {
      build_controllers(tb, "b.json");
      ADD_FAILURE() << "accepted a velocity lag on static_b4";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().json_path, "/friction/joints/0/runtime_model");
    }
  }

  // profile L by default, and a file without "smc" builds no sliding controller
  Tuning u = base_tuning();
  Controllers d = build_controllers(u, "u.json");
  EXPECT_FALSE(d.master || d.slave);
  EXPECT_EQ(d.passivity_nc.config().kbar_s, 20.0);
  u.smc = Json{{"slave", device("suboptimal")}};
  d = build_controllers(u, "u.json");
  ASSERT_TRUE(d.slave);
  EXPECT_EQ(std::get_if<SlaveSmcController::Plain<tc::Suboptimal>>(&d.slave->controller())->config().device.target.kbar,
            20.0);
}

TEST(Factory, BadSectionIsAnInputErrorNamingTheFile) {
  Tuning t = base_tuning();
  t.smc = Json{{"master", device("saturation")}};
  t.smc["master"]["gains"]["K"] = -1.0;
  try {
    build_controllers(t, "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "bad.json");
    EXPECT_EQ(e.where().json_path, "/smc/master/gains/K");
  }
  EXPECT_THROW(build_controllers(base_tuning(), "x.json", {SlaveProfileChoice::kL, 0.0}), std::invalid_argument);
}

// Master with 20 % mass and 30 % damping over-estimated (Table 3.1), no ISMC and x'(0) = 0.5 so
// that sigma(0) = 0.5. Over the second half of 2 s (T = 1 ms), |Sigma| stays below 0.02 (sign,
// chattering ~ K T), 1e-3 (saturation, sigmoid: phi/10; STA) and 5e-3 (suboptimal); without
// switching (K = 0) the
// mismatch leaves |Sigma| above 0.05 (measured: sign 0.012, saturation/sigmoid 7.5e-5, STA 5.6e-6,
// suboptimal 6.8e-4, K = 0: 0.59).
TEST(Factory, MasterClosedLoopSigmaConverges) {
  struct Case {
    const char* law;
    double K, tol;
  };
  for (const Case& k : {Case{"sign", 10, 0.02}, Case{"saturation", 10, 1e-3}, Case{"sigmoid", 10, 1e-3},
                        Case{"super_twisting", 0, 1e-3}, Case{"suboptimal", 0, 5e-3}}) {
    Tuning t = base_tuning();
    t.smc = Json{{"master", device(k.law, k.K)}};
    t.smc["master"]["ismc"] = false;
    Controllers c = build_controllers(t, "t.json");
    MasterLoop loop;
    const double tail = loop.run(*c.master, t.sample_time, 2000);
    EXPECT_LT(tail, k.tol) << k.law;
    EXPECT_TRUE(std::isfinite(loop.x)) << k.law;
  }
  Tuning t = base_tuning();
  t.smc = Json{{"master", device("saturation", 0.0)}};
  t.smc["master"]["ismc"] = false;
  Controllers c = build_controllers(t, "t.json");
  MasterLoop loop;
  const double tail0 = loop.run(*c.master, t.sample_time, 2000);
  EXPECT_GT(tail0, 0.05);
}

// Slave tracking x_m^d with ISMC (Sigma(0) = 0 by construction) from an initial error of 2 cm,
// and the predictive SMC against a 3-sample actuator delay.
TEST(Factory, SlaveClosedLoopSigmaConverges) {
  for (const char* law : {"saturation", "super_twisting"}) {
    Tuning t = base_tuning();
    t.smc = Json{{"slave", device(law)}};
    Controllers c = build_controllers(t, "t.json");
    SlaveLoop loop;
    const double tail = loop.run(*c.slave, t.sample_time, 3000);
    EXPECT_LT(tail, 1e-3) << law;  // measured 1.7e-4 (saturation), 5.7e-6 (STA)
    EXPECT_LT(std::fabs(loop.x - 0.05 * std::sin(2.999)), 0.01) << law;  // tracking error small
  }
  Tuning t = base_tuning();
  t.smc = Json{{"slave", device("saturation", 5.0)}};
  t.smc["slave"]["gains"]["phi"] = 0.05;
  t.smc["slave"]["predictive"] = {{"delay_samples", 3}};
  Controllers c = build_controllers(t, "t.json");
  ASSERT_TRUE(c.slave->predictive());
  SlaveLoop loop;
  loop.delay = 3;
  const double tail = loop.run(*c.slave, t.sample_time, 3000);
  EXPECT_LT(tail, 0.01);  // measured 2.2e-3
  EXPECT_TRUE(std::isfinite(c.slave->law_input()));
}

TEST(Factory, StepDoesNotAllocate) {
  for (const char* law : {"sign", "saturation", "sigmoid", "super_twisting", "suboptimal"}) {
    for (bool predictive : {false, true}) {
      Tuning t = base_tuning();
      t.smc = Json{{"master", device(law)}, {"slave", device(law)}};
      t.smc["master"]["differentiator"] = {{"order", 3}, {"lipschitz", 10.0}};
      t.smc["slave"]["differentiator"] = {{"order", 1}, {"lipschitz", 10.0}};
      if (predictive) {
        t.smc["master"]["predictive"] = {{"delay_samples", 3}};
        t.smc["slave"]["predictive"] = {{"delay_samples", kMaxPredictiveDelay}};
      }
      const long at_build = g_allocations.load();
      Controllers c = build_controllers(t, "t.json");
      EXPECT_GT(g_allocations.load() - at_build, 0) << "the counter must see construction's allocations";
      double acc = 0.0;
      const long before = g_allocations.load();
      for (int k = 0; k < 2000; ++k) {
        const double s = std::sin(0.01 * k), co = std::cos(0.01 * k);
        c.master->step({0.01 * s, 0.01 * co, s, 0.1 * co});
        c.slave->step({0.01 * co, 0.01 * s, 0.01 * s, 0.01 * co, s, 0.2 * co, 0.1 * s});
        c.master_velocity->step(0.01 * s);
        c.slave_velocity->step(0.01 * co);
        c.passivity.step(s, 0.01 * co, 0.2 * co, 0.01 * s);
        c.passivity_nc.step({s, 0.01 * co, 0.01 * s, 0.2 * co, 0.01 * s, 0.001 * s, 0.001 * co});
        c.two_state.step(c.passivity.trend(), k % 500 < 250);
        c.adaptation.step(std::max(0.0, -c.passivity_nc.energy_nc()));
        acc += c.master->force() + c.slave->force() + c.master->v() + c.slave->v_eq() + c.master->law_input() +
               c.master_velocity->estimate(1) + c.friction[0].torque(s, co) +
               c.friction[0].torque_simplified(co) + c.friction[0].step(s, co) + c.two_state.profile().ks +
               c.adaptation.rho();
      }
      c.master->reset();
      c.slave->reset();
      EXPECT_EQ(g_allocations.load() - before, 0) << law << (predictive ? " predictive" : "");
      EXPECT_TRUE(std::isfinite(acc)) << law;
    }
  }
}

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInfinity = std::numeric_limits<double>::infinity();
const char* kLaws[] = {"sign", "saturation", "sigmoid", "super_twisting", "suboptimal"};
Tuning all_laws_tuning(const char* law, bool predictive) {
  Tuning t = base_tuning();
  t.smc = Json{{"master", device(law)}, {"slave", device(law)}};
  t.smc["master"]["differentiator"] = {{"order", 3}, {"lipschitz", 10.0}};
  t.smc["slave"]["differentiator"] = {{"order", 1}, {"lipschitz", 10.0}};
  if (predictive) {
    t.smc["master"]["predictive"] = {{"delay_samples", 3}};
    t.smc["slave"]["predictive"] = {{"delay_samples", 5}};
  }
  return t;
}
tc::SlaveSignals slave_at(int k) {
  const double s = std::sin(0.01 * k), co = std::cos(0.01 * k);
  return {0.01 * co, 0.01 * s, 0.01 * s, 0.01 * co, s, 2.0 + 2.0 * co, 0.1 * s};
}
tc::MasterSignals master_at(int k) {
  const double s = std::sin(0.01 * k), co = std::cos(0.01 * k);
  return {0.01 * s, 0.01 * co, s, 0.1 * co};
}
}  // namespace

TEST(Factory, SchedulerFromTheFile) {
  Tuning t = base_tuning();
  t.smc = Json{{"slave", device("saturation")}};
  FactoryOptions o;
  o.energy_trend_tau = 0.7;
  o.contact_force = 0.8;
  o.contact_release_time = 0.3;
  o.scheduler_observer = tc::AdaptationObserver::kNonConservative;
  Controllers c = build_controllers(t, "t.json", o);
  ASSERT_TRUE(c.scheduler);
  const tc::ImpedanceSchedulerConfig& sc = c.scheduler->config();
  EXPECT_EQ(sc.mode, tc::AdaptationMode::kTwoState);
  EXPECT_EQ(sc.observer, tc::AdaptationObserver::kNonConservative);
  EXPECT_EQ(sc.T, 0.001);
  EXPECT_EQ(sc.two_state.H.ks, 200.0);
  EXPECT_EQ(sc.two_state.L.bs, 10.0);
  EXPECT_EQ(sc.two_state.E_bar, 0.07);
  EXPECT_EQ(sc.two_state.dwell, 0.3);
  EXPECT_EQ(sc.continuous.tau_to_H, 2.0);
  EXPECT_EQ(sc.fixed.ks, 20.0);  // slave_profile L
  EXPECT_EQ(sc.trend_tau, 0.7);
  EXPECT_EQ(sc.contact_force, 0.8);
  EXPECT_EQ(sc.contact_release_time, 0.3);
  EXPECT_EQ(sc.master_target.kbar, 4.0);
  EXPECT_EQ(sc.kp, 1.0);
  // the first step applies profile H (two_state starts transparent) to the running slave SMC
  EXPECT_EQ(c.slave->target().kbar, 20.0);
  c.scheduler->step(slave_at(0), *c.slave);
  EXPECT_EQ(c.slave->target().kbar, 200.0);
  EXPECT_EQ(c.slave->target().mbar, 2.0);
  o.scheduler_mode = tc::AdaptationMode::kFixed;
  o.slave_profile = SlaveProfileChoice::kH;
  c = build_controllers(t, "t.json", o);
  EXPECT_EQ(c.scheduler->config().fixed.ks, 200.0);
  o.contact_release_time = -1.0;
  EXPECT_THROW(build_controllers(t, "t.json", o), std::invalid_argument);
}

// set_target on all six variants of both devices: the controller held changes its target, keeps
// its state (the surface integral, the predictive delay line), and stays equal to a lib/control
// controller retargeted the same way.
TEST(Factory, DeviceSmcSetTargetOnEveryVariant) {
  const tc::ImpedanceTarget L{1.0, 10.0, 20.0}, bad{0.0, 1.0, 1.0};
  int variants = 0;
  for (const char* law : kLaws)
    for (bool predictive : {false, true}) {
      Controllers c = build_controllers(all_laws_tuning(law, predictive), "t.json", {SlaveProfileChoice::kH, 1.0});
      SlaveSmcController twin = *c.slave;
      for (int k = 0; k < 300; ++k) {
        c.slave->step(slave_at(k));
        twin.step(slave_at(k));
        c.master->step(master_at(k));
      }
      const double iota = std::visit([](const auto& x) { return x.surface().integral(); }, c.slave->controller());
      std::vector<double> line;
      using P = SlaveSmcController::Predictive<tc::FirstOrderSwitching>;
      if (const P* p = std::get_if<P>(&c.slave->controller())) {
        for (int j = 0; j < p->delay_steps(); ++j) line.push_back(p->past_command(j));
      }
      EXPECT_FALSE(c.slave->set_target(bad)) << law;
      ASSERT_TRUE(c.slave->set_target(L)) << law;
      ASSERT_TRUE(c.master->set_target({1.0, 8.0, 0.0})) << law;
      EXPECT_EQ(c.slave->target().kbar, 20.0);
      EXPECT_EQ(c.master->target().bbar, 8.0);
      EXPECT_EQ(std::visit([](const auto& x) { return x.surface().integral(); }, c.slave->controller()), iota);
      if (const P* p = std::get_if<P>(&c.slave->controller())) {
        for (int j = 0; j < p->delay_steps(); ++j) EXPECT_EQ(p->past_command(j), line[static_cast<std::size_t>(j)]);
      }
      std::visit([&](auto& x) { ASSERT_TRUE(x.set_target(L)); }, twin.controller());
      for (int k = 300; k < 400; ++k) {
        c.slave->step(slave_at(k));
        twin.step(slave_at(k));
        ASSERT_EQ(c.slave->force(), twin.force()) << law << (predictive ? " predictive" : "");
      }
      ++variants;
    }
  EXPECT_EQ(variants, 10);  // 5 laws x {plain, predictive}: the six variant types, all laws
}

// NaN/inf injection into everything the factory builds: 0 N and kNonFiniteInput from both devices'
// controllers in all variants, the predictive delay line finite, estimators and observers keep
// their state, the feed-forward gives 0, the scheduler freezes; all resume with finite output.
TEST(Factory, NonFiniteInjectionIntoEverythingBuilt) {
  for (const char* law : kLaws)
    for (bool predictive : {false, true}) {
      Controllers c = build_controllers(all_laws_tuning(law, predictive), "t.json");
      for (int k = 0; k < 200; ++k) {
        c.scheduler->step(slave_at(k), *c.slave);
        c.slave->step(slave_at(k));
        c.master->step(master_at(k));
        c.master_velocity->step(0.01 * k);
        c.slave_velocity->step(0.01 * k);
        c.passivity.step(1.0, 0.1, 0.0, 0.0);
        c.passivity_nc.step({1.0, 0.1, 0.01, 0.0, 0.0, 0.0, 0.0});
      }
      const double z1 = c.master_velocity->estimate(1), E = c.passivity.energy(), Enc = c.passivity_nc.energy_nc(),
                   Es = c.scheduler->energy();
      for (double bad : {kNaN, kInfinity, -kInfinity}) {
        for (int f = 0; f < 7; ++f) {
          tc::SlaveSignals s = slave_at(200);
          double* fs[] = {&s.xs, &s.xsd, &s.xm_d, &s.xmd_d, &s.fh_d, &s.fe, &s.fe_dd};
          *fs[f] = bad;
          EXPECT_EQ(c.slave->step(s), tc::StepStatus::kNonFiniteInput) << law << " field " << f;
          EXPECT_EQ(c.slave->force(), 0.0);
          if (f < 6) {
            EXPECT_EQ(c.scheduler->step(s, *c.slave), tc::StepStatus::kNonFiniteInput);
          }
        }
        for (int f = 0; f < 4; ++f) {
          tc::MasterSignals m = master_at(200);
          double* fm[] = {&m.x, &m.xd, &m.fh, &m.fe_d};
          *fm[f] = bad;
          EXPECT_EQ(c.master->step(m), tc::StepStatus::kNonFiniteInput) << law;
          EXPECT_EQ(c.master->force(), 0.0);
        }
        EXPECT_EQ(c.master_velocity->step(bad), tc::StepStatus::kNonFiniteInput);
        EXPECT_EQ(c.slave_velocity->step(bad), tc::StepStatus::kNonFiniteInput);
        EXPECT_EQ(c.passivity.step(bad, 0.1, 0.0, 0.0), tc::StepStatus::kNonFiniteInput);
        EXPECT_EQ(c.passivity_nc.step({1.0, bad, 0.0, 0.0, 0.0, 0.0, 0.0}), tc::StepStatus::kNonFiniteInput);
        EXPECT_EQ(c.two_state.step(bad, true), tc::StepStatus::kNonFiniteInput);
        EXPECT_EQ(c.adaptation.step(bad), tc::StepStatus::kNonFiniteInput);
        EXPECT_EQ(c.friction[0].torque(bad, 1.0), 0.0);
        EXPECT_EQ(c.friction[0].torque(0.0, bad), 0.0);
        EXPECT_EQ(c.friction[0].torque_simplified(bad), 0.0);
        EXPECT_EQ(c.friction[0].step(bad, 1.0), 0.0);
        EXPECT_EQ(c.friction[0].step(0.0, bad), 0.0);
      }
      EXPECT_EQ(c.master_velocity->estimate(1), z1);
      EXPECT_EQ(c.passivity.energy(), E);
      EXPECT_EQ(c.passivity_nc.energy_nc(), Enc);
      EXPECT_EQ(c.scheduler->energy(), Es);
      using P = SlaveSmcController::Predictive<tc::FirstOrderSwitching>;
      if (const P* p = std::get_if<P>(&c.slave->controller())) {
        for (int j = 0; j < p->delay_steps(); ++j) EXPECT_TRUE(std::isfinite(p->past_command(j))) << j;
      }
      for (int k = 201; k < 260; ++k) {
        EXPECT_EQ(c.scheduler->step(slave_at(k), *c.slave), tc::StepStatus::kOk);
        EXPECT_NE(c.slave->step(slave_at(k)), tc::StepStatus::kNonFiniteInput) << law;
        EXPECT_NE(c.master->step(master_at(k)), tc::StepStatus::kNonFiniteInput) << law;
        EXPECT_TRUE(std::isfinite(c.slave->force()) && std::isfinite(c.master->force()));
      }
    }
}

// C level: no malloc/calloc/realloc/free in step(), set_target() or the scheduler's switches of
// any configuration the factory builds.
TEST(Factory, NoCAllocationInStepsSettersOrSwitches) {
  if (!rt_alloc::kActive) GTEST_SKIP() << "malloc is owned by the sanitizer in this build";
  for (const char* law : kLaws)
    for (bool predictive : {false, true})
      for (tc::AdaptationMode mode : {tc::AdaptationMode::kTwoState, tc::AdaptationMode::kContinuous}) {
        FactoryOptions o;
        o.scheduler_mode = mode;
        o.scheduler_observer = predictive ? tc::AdaptationObserver::kNonConservative
                                          : tc::AdaptationObserver::kSlaveReceived;
        Tuning t = all_laws_tuning(law, predictive);
        t.switching.energy_threshold = 1e-4;  // switches often on these signals
        t.switching.dwell = 0.01;
        t.adaptation.e_dead = 0.0;
        t.adaptation.e_span = 1e-3;
        Controllers c = build_controllers(t, "t.json", o);
        double acc = 0.0;
        long n = 0;
        {
          rt_alloc::Scope scope;
          for (int k = 0; k < 2000; ++k) {
            c.scheduler->step(slave_at(k), *c.slave);
            c.slave->step(slave_at(k));
            c.master->step(master_at(k));
            if (k % 97 == 0) c.master->set_target({1.0, 4.0 + (k % 2), 4.0});
            c.master_velocity->step(0.01 * std::sin(0.01 * k));
            c.slave_velocity->step(0.01 * std::cos(0.01 * k));
            c.passivity.step(1.0, 0.01, 0.2, 0.01);
            c.passivity_nc.step({1.0, 0.01, 0.01, 0.2, 0.01, 0.001, 0.001});
            if (k % 101 == 0) c.passivity_nc.set_slave_profile(1.0, 20.0 + (k % 2));
            acc += c.slave->force() + c.master->force() + c.master_velocity->estimate(1) +
                   c.friction[0].torque(0.1, 0.01 * k) + c.friction[0].step(0.1, 0.01 * k) +
                   c.scheduler->profile().ks;
          }
          n = scope.count();
        }
        EXPECT_EQ(n, 0) << law << (predictive ? " predictive " : " ") << static_cast<int>(mode);
        EXPECT_TRUE(std::isfinite(acc));
        if (mode == tc::AdaptationMode::kTwoState) {
          EXPECT_GT(c.scheduler->switches(), 0) << law;
        } else {
          EXPECT_GT(c.scheduler->time_in_L(), 0.0) << law;
        }
      }
}
