// ns per step() of the 1-DOF runtime controllers (target < 1 us each).
#include <benchmark/benchmark.h>

#include <cmath>

#include "teletune/control/friction_ff.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"
#include "teletune/control/momentum_observer.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"

namespace tc = teletune::control;

namespace {
// Inputs vary every call so that nothing is constant-folded; cost of the generator included
// (a few ns: see BM_InputGenerator).
struct Gen {
  double t = 0;
  double next() {
    t += 0.004;
    return std::sin(t) + 0.01 * std::cos(10 * t);
  }
};
tc::MasterSignals master_sig(Gen& g) {
  const double a = g.next();
  return {a, 0.5 * a, 1.0 - a, 0.1 * a};
}
tc::SlaveSignals slave_sig(Gen& g) {
  const double a = g.next();
  return {a, 0.5 * a, 0.9 * a, 0.4 * a, 1.0 - a, 0.1 * a, 0.05 * a};
}
}  // namespace

static void BM_InputGenerator(benchmark::State& st) {
  Gen g;
  for (auto _ : st) benchmark::DoNotOptimize(g.next());
}
BENCHMARK(BM_InputGenerator);

static void BM_Levant(benchmark::State& st) {
  tc::LevantDifferentiator d({static_cast<int>(st.range(0)), 10.0, 0.004, 1});
  Gen g;
  for (auto _ : st) {
    d.step(g.next());
    benchmark::DoNotOptimize(d.estimate(1));
  }
}
BENCHMARK(BM_Levant)->DenseRange(1, 5);

static void BM_DirtyDerivative(benchmark::State& st) {
  tc::DirtyDerivative d({});
  Gen g;
  for (auto _ : st) {
    d.step(g.next());
    benchmark::DoNotOptimize(d.derivative());
  }
}
BENCHMARK(BM_DirtyDerivative);

static void BM_SecondOrderDifferentiator(benchmark::State& st) {
  tc::SecondOrderDifferentiator d({});
  Gen g;
  for (auto _ : st) {
    d.step(g.next());
    benchmark::DoNotOptimize(d.derivative());
  }
}
BENCHMARK(BM_SecondOrderDifferentiator);

static void BM_FrictionTorque(benchmark::State& st) {
  tc::FrictionModel m;
  m.positive = {0.0214, 0.1386, 0.1714, 4.0, 0.0183};
  m.negative = {0.0253, -0.1008, -0.1870, 4.0, 0.0147};
  Gen g;
  for (auto _ : st) {
    const double a = g.next();
    benchmark::DoNotOptimize(tc::friction_torque(m, a, 0.3 * a));
  }
}
BENCHMARK(BM_FrictionTorque);

static void BM_FrictionTorqueSimplified(benchmark::State& st) {
  tc::FrictionModel m;
  m.positive = {0.0214, 0.1386, 0.1386, 0, 0};
  m.negative = {0.0253, -0.1008, -0.1008, 0, 0};
  Gen g;
  for (auto _ : st) benchmark::DoNotOptimize(tc::friction_torque_simplified(m, 0.3 * g.next()));
}
BENCHMARK(BM_FrictionTorqueSimplified);

template <class Ctl, bool kSlave>
static void BM_Controller(benchmark::State& st) {
  typename Ctl::Config c{};
  if constexpr (requires { c.delay_steps; }) c.delay_steps = 3;
  Ctl ctl(c);
  Gen g;
  for (auto _ : st) {
    if constexpr (kSlave) {
      ctl.step(slave_sig(g));
    } else {
      ctl.step(master_sig(g));
    }
    benchmark::DoNotOptimize(ctl.force());
  }
}
BENCHMARK(BM_Controller<tc::MasterImpedanceController, false>)->Name("MasterImpedance");
BENCHMARK(BM_Controller<tc::SlaveImpedanceController, true>)->Name("SlaveImpedance");
BENCHMARK(BM_Controller<tc::MasterSmc, false>)->Name("MasterSmc");
BENCHMARK(BM_Controller<tc::SlaveSmc, true>)->Name("SlaveSmc");
BENCHMARK(BM_Controller<tc::MasterSta, false>)->Name("MasterSta");
BENCHMARK(BM_Controller<tc::SlaveSta, true>)->Name("SlaveSta");
BENCHMARK(BM_Controller<tc::MasterSuboptimal, false>)->Name("MasterSuboptimal");
BENCHMARK(BM_Controller<tc::SlaveSuboptimal, true>)->Name("SlaveSuboptimal");
BENCHMARK(BM_Controller<tc::PredictiveMasterSmc<8>, false>)->Name("PredictiveMasterSmc_D3");
BENCHMARK(BM_Controller<tc::PredictiveSlaveSmc<8>, true>)->Name("PredictiveSlaveSmc_D3");

static void BM_MomentumObserver1Dof(benchmark::State& st) {
  tc::MomentumObserver1Dof o({});
  Gen g;
  for (auto _ : st) {
    const double a = g.next();
    o.step(1.0, 0.0, a, 0.5 * a, 0.1, 0.01 * a);
    benchmark::DoNotOptimize(o.residual());
  }
}
BENCHMARK(BM_MomentumObserver1Dof);

static void BM_MomentumObserver7(benchmark::State& st) {
  tc::MomentumObserver<7> o({});
  Eigen::Matrix<double, 7, 7> M = Eigen::Matrix<double, 7, 7>::Identity() * 2.0;
  Eigen::Matrix<double, 7, 7> C = Eigen::Matrix<double, 7, 7>::Constant(0.01);
  Eigen::Matrix<double, 7, 1> v;
  Gen g;
  for (auto _ : st) {
    v.setConstant(g.next());
    o.step(M, C, v, v, v, v);
    benchmark::DoNotOptimize(o.residual().data());
  }
}
BENCHMARK(BM_MomentumObserver7);

// ---- the factory's DeviceSmc (variant dispatch) and the runtime impedance scheduler ----
// Worst case of the 1-DOF slave loop: predictive suboptimal SMC with the largest delay line
// (kMaxPredictiveDelay = 32), stepped after the two-state scheduler, which retargets it on its
// switches. max_ns is the worst single call (steady_clock around each call).
#include <algorithm>
#include <chrono>

#include "teletune/control/impedance_scheduler.hpp"
#include "teletune/control_io/factory.hpp"

namespace {
template <class F>
void timed(benchmark::State& state, F&& f) {
  double worst = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    worst = std::max(worst, std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  state.counters["max_ns"] = worst;
}
teletune::tuning_file::SlaveSmcController device_smc(teletune::tuning_file::SmcLaw law, bool predictive) {
  teletune::tuning_file::SmcDevice d;
  d.law = law;
  if (predictive) d.predictive_delay = teletune::tuning_file::kMaxPredictiveDelay;
  tc::SlaveImpedanceConfig p;
  return teletune::tuning_file::SlaveSmcController(d, p, 0.004);
}
}  // namespace

static void BM_DeviceSmc(benchmark::State& st) {
  auto c = device_smc(static_cast<teletune::tuning_file::SmcLaw>(st.range(0)), st.range(1) != 0);
  Gen g;
  timed(st, [&] {
    c.step(slave_sig(g));
    benchmark::DoNotOptimize(c.force());
  });
}
// law 1 = saturation, 4 = suboptimal; 0 plain, 1 predictive D = 32
BENCHMARK(BM_DeviceSmc)->Args({1, 0})->Args({1, 1})->Args({4, 0})->Args({4, 1});

static void BM_DeviceSmcSetTarget(benchmark::State& st) {
  auto c = device_smc(teletune::tuning_file::SmcLaw::kSuboptimal, true);
  Gen g;
  for (int k = 0; k < 100; ++k) c.step(slave_sig(g));
  const tc::ImpedanceTarget H{2.0, 40.0, 200.0}, L{1.0, 10.0, 20.0};
  bool low = false;
  timed(st, [&] {
    low = !low;
    benchmark::DoNotOptimize(c.set_target(low ? L : H));
  });
}
BENCHMARK(BM_DeviceSmcSetTarget);

static void BM_SchedulerAndSlave(benchmark::State& st) {
  tc::ImpedanceSchedulerConfig sc;
  sc.mode = static_cast<tc::AdaptationMode>(st.range(0));
  sc.observer = tc::AdaptationObserver::kNonConservative;
  sc.two_state.E_bar = 1e-3;
  sc.two_state.dwell = 0.0;
  sc.two_state.restore_requires_no_contact = false;
  sc.contact_force = -1.0;  // always in contact: the switches happen
  tc::ImpedanceScheduler s(sc);
  auto c = device_smc(teletune::tuning_file::SmcLaw::kSuboptimal, true);
  Gen g;
  timed(st, [&] {
    const tc::SlaveSignals x = slave_sig(g);
    s.step(x, c);
    c.step(x);
    benchmark::DoNotOptimize(c.force());
  });
  st.counters["switches"] = s.switches();
}
// 1 = two_state, 2 = continuous (retargets every sample)
BENCHMARK(BM_SchedulerAndSlave)->Arg(1)->Arg(2);
