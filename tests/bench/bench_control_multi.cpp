// ns per step() of the constrained, energy-based and multi-DOF controllers (budget: 1 % of a
// 4 ms cycle = 40 us). Each benchmark also reports max_ns, the worst single call measured with
// steady_clock around each call (includes ~20-40 ns of clock overhead).
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "teletune/control/joint_smc.hpp"
#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/qp.hpp"
#include "teletune/control/smpc.hpp"
#include "teletune/control/task_smc.hpp"
#include "teletune/control/tdpc.hpp"

using namespace teletune::control;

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

void BM_JointSmc7(benchmark::State& state) {
  JointSmcConfig<7> c;
  JointSmc<7> smc(c);
  JointSmcInput<7> in;
  Eigen::Matrix<double, 7, 1> v;
  int k = 0;
  timed(state, [&] {
    in.q.setConstant(0.001 * (k++ % 1000));
    smc.step(in, v);
    benchmark::DoNotOptimize(v.data());
  });
}
BENCHMARK(BM_JointSmc7);

// 7-variable SMPC QP (5.25): 7 joints, 6-D task, box and 3 general rows, constraints active.
void BM_SmpcQp7(benchmark::State& state) {
  SmpcQpConfig qc;
  qc.rows = 3;
  SmpcQp<7, 6> qp(qc);
  Eigen::Matrix<double, 7, 1> lo = Eigen::Matrix<double, 7, 1>::Constant(-1.0), hi = -lo, v;
  qp.set_box(lo, hi);
  Eigen::Matrix<double, 6, 7> A;
  for (int i = 0; i < 42; ++i) A(i) = std::cos(0.37 * i) + (i % 7 == i / 6 ? 2.0 : 0.0);
  for (int r = 0; r < 3; ++r) qp.set_row(r, A.row(r + 1), -0.5, 0.5);
  Eigen::Matrix<double, 6, 1> b;
  int k = 0;
  long active = 0, iters = 0, calls = 0;
  timed(state, [&] {
    for (int i = 0; i < 6; ++i) b(i) = 4.0 * std::sin(0.01 * k + i);
    ++k;
    qp.solve(A, b, v);
    active += qp.last_result().active_count;
    iters += qp.last_result().iterations;
    ++calls;
    benchmark::DoNotOptimize(v.data());
  });
  state.counters["active"] = calls ? static_cast<double>(active) / calls : 0.0;
  state.counters["iterations"] = calls ? static_cast<double>(iters) / calls : 0.0;
}
BENCHMARK(BM_SmpcQp7);

void BM_Smpc1(benchmark::State& state) {
  SmpcConfig c;
  c.v_low = -1.0;
  c.v_high = 1.0;
  Smpc s(c);
  SmpcOutput o;
  int k = 0;
  timed(state, [&] {
    s.step({0.0, 0.0, 0.0, 10.0 * std::sin(0.01 * k++)}, o);
    benchmark::DoNotOptimize(o.v);
  });
}
BENCHMARK(BM_Smpc1);

void BM_PassivityObserver(benchmark::State& state) {
  PassivityObserver po;
  int k = 0;
  timed(state, [&] {
    const double s = 0.001 * (k++ % 1000);
    po.step(s, 1.0 - s, 0.5 * s, s);
    benchmark::DoNotOptimize(po.energy());
  });
}
BENCHMARK(BM_PassivityObserver);

void BM_NonConservativeObserver(benchmark::State& state) {
  NonConservativePassivityObserver po;
  NonConservativeSample smp;
  int k = 0;
  timed(state, [&] {
    smp.xd_m = 0.001 * (k++ % 1000);
    smp.f_h = 1.0 - smp.xd_m;
    po.step(smp);
    benchmark::DoNotOptimize(po.energy_nc());
  });
}
BENCHMARK(BM_NonConservativeObserver);

void BM_Tdpc(benchmark::State& state) {
  Tdpc pc;
  double f = 0.0;
  int k = 0;
  timed(state, [&] {
    const double v = 0.5 + 0.001 * (k++ % 1000);
    pc.step(-2.0 * v, v, f);
    benchmark::DoNotOptimize(f);
  });
}
BENCHMARK(BM_Tdpc);

}  // namespace
