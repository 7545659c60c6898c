// Tuning speed: one problem (envelope and actual-curve objectives) and a 100-delay sweep.
#include <benchmark/benchmark.h>

#include <cmath>

#include "teletune/tuning/tuner.hpp"

using namespace teletune::tuning;

static void BM_TuneOne(benchmark::State& st) {
  TuneOptions o;
  o.objective = st.range(0) ? Objective::kActual : Objective::kEnvelope;
  for (auto _ : st) benchmark::DoNotOptimize(tune(o).w2);
}
BENCHMARK(BM_TuneOne)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

static void BM_TuneSubstitute(benchmark::State& st) {
  TuneOptions o;
  o.method = Method::kSubstitute;
  o.alpha = 0.5;
  for (auto _ : st) benchmark::DoNotOptimize(tune(o).w2);
}
BENCHMARK(BM_TuneSubstitute)->Unit(benchmark::kMillisecond);

static void BM_Tune100Delays(benchmark::State& st) {
  TuneOptions o;
  for (auto _ : st) {
    double acc = 0;
    for (int i = 0; i < 100; ++i) {
      o.d = 0.01 * std::pow(100.0, i / 99.0);
      acc += tune(o).w2;
    }
    benchmark::DoNotOptimize(acc);
  }
}
BENCHMARK(BM_Tune100Delays)->Unit(benchmark::kMillisecond)->Iterations(1);
