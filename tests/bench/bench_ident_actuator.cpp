// Speed of the actuator identification: Welch on 1e6 samples, and the whole identification of
// one joint (dead-time search over 0..10 samples, Welch, FIR, two Ceres output-error fits) on the
// thesis-sized log of 60 s at 4 ms.
#include <benchmark/benchmark.h>

#include "teletune/ident/actuator.hpp"
#include "teletune/ident/synth_actuator.hpp"

using namespace teletune::ident;

namespace {
const SynthActuatorLog& log_of(double duration) {
  static std::vector<std::pair<double, SynthActuatorLog>> cache;
  for (const auto& [d, l] : cache)
    if (d == duration) return l;
  SynthActuatorOptions o;
  o.duration = duration;
  cache.emplace_back(duration, synth_actuator(o));
  return cache.back().second;
}
}  // namespace

static void BM_Welch_1e6(benchmark::State& state) {
  const auto& log = log_of(999999 * 0.004);
  for (auto _ : state) {
    CrossSpectrum s = welch_cross_spectrum(log.input[0], log.output[0], 0.004);
    benchmark::DoNotOptimize(s.F.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(log.input[0].size()));
}
BENCHMARK(BM_Welch_1e6)->Unit(benchmark::kMillisecond);

static void BM_IdentifyOneJoint_60s(benchmark::State& state) {
  const auto& log = log_of(60.0);
  for (auto _ : state) {
    ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], 0.004);
    benchmark::DoNotOptimize(r.second.fit_percent);
  }
}
BENCHMARK(BM_IdentifyOneJoint_60s)->Unit(benchmark::kMillisecond);

static void BM_SecondOrderOutputError_60s(benchmark::State& state) {
  const auto& log = log_of(60.0);
  for (auto _ : state) {
    OeFitResult r = fit_output_error(log.input[0], log.output[0], 0.004, 1, 2);
    benchmark::DoNotOptimize(r.sse);
  }
}
BENCHMARK(BM_SecondOrderOutputError_60s)->Unit(benchmark::kMillisecond);
