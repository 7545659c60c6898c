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
