// Llewellyn analysis speed: curve points/s and exact crossings/s per thread, on random parameter
// sets with delays from 1 ms to 1 s (the target: 1e6 crossings/s/thread).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "teletune/network/pff.hpp"

using namespace teletune::network;

namespace {
std::vector<PffParams> random_sets(std::size_t n, double dmin, double dmax) {
  std::mt19937_64 rng(1);
  auto logu = [&](double a, double b) {
    return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(rng));
  };
  std::vector<PffParams> v(n);
  for (auto& p : v) {
    p.bm = logu(0.1, 100);
    p.ms = logu(0.01, 10);
    p.bs = logu(0.1, 1000);
    p.ks = logu(0.01, 1000);
    p.kp = logu(0.2, 5);
    p.kf = logu(0.05, 2);
    p.d = logu(dmin, dmax);
  }
  return v;
}
}  // namespace

static void BM_CurvePoints(benchmark::State& st) {
  PffParams p;
  double w = 0.1, acc = 0;
  for (auto _ : st) {
    acc += pff_lambda(p, w);
    w = w < 100 ? w * 1.0001 : 0.1;
  }
  benchmark::DoNotOptimize(acc);
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_CurvePoints);

static void BM_Crossing(benchmark::State& st) {
  const double dmin = st.range(0) * 1e-3, dmax = st.range(1) * 1e-3;
  auto sets = random_sets(4096, dmin, dmax);
  std::size_t i = 0;
  long evals = 0;
  for (auto _ : st) {
    StabilityBand b = analyze_pff(sets[i++ & 4095]);
    evals += b.evaluations;
    benchmark::DoNotOptimize(b.w2);
  }
  st.SetItemsProcessed(st.iterations());
  st.counters["evals_per_crossing"] = double(evals) / double(st.iterations());
}
// delay ranges in ms: 1..1000 (the target range), 1..10, 100..1000, 1000..5000
BENCHMARK(BM_Crossing)->Args({1, 1000})->Args({1, 10})->Args({100, 1000})->Args({1000, 5000});

static void BM_CrossingThesisSet(benchmark::State& st) {
  PffParams p;
  for (auto _ : st) benchmark::DoNotOptimize(analyze_pff(p).w2);
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_CrossingThesisSet);

// Near-tangent curve (the robust tune's ks search at d = 1 s ends on such sets): bm 4, ms 1,
// bs 7.24, d 1, kp 1 and kf just below the value where the curve touches zero in its first hump;
// arg 0: first-order search alone, 1: with the second-order certificate (the default).
static void BM_CrossingNearTangent(benchmark::State& st) {
  PffParams p;
  p.bm = 4;
  p.ms = 1;
  p.bs = 7.24;
  p.ks = 9.8;
  p.d = 1;
  p.kp = 1;
  // kf at the tangency, found by bisection on the (certified) verdict "positive before the envelope root"
  double lo = 0.01, hi = 1.0;
  for (int i = 0; i < 60; ++i) {
    p.kf = 0.5 * (lo + hi);
    const StabilityBand b = analyze_pff(p);
    (!b.range_error && !b.early_crossing && b.w2 > 1.0 ? lo : hi) = p.kf;
  }
  p.kf = lo * (1 - std::pow(10.0, -static_cast<double>(st.range(1))));
  const bool old = pff_second_order();
  pff_set_second_order(st.range(0) != 0);
  long evals = 0;
  for (auto _ : st) {
    const StabilityBand b = analyze_pff(p);
    evals += b.evaluations;
    benchmark::DoNotOptimize(b.w2);
  }
  pff_set_second_order(old);
  st.SetItemsProcessed(st.iterations());
  st.counters["evals_per_crossing"] = double(evals) / double(st.iterations());
}
BENCHMARK(BM_CrossingNearTangent)->ArgsProduct({{0, 1}, {5, 7, 8}});
