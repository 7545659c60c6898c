// Friction identification speed: one joint from 1e6 samples, and a 7-joint log (10 001 samples
// per joint), initial guess + Ceres refinement + covariance. Data are generated once, outside the
// timed loop.
#include <benchmark/benchmark.h>

#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/synth_friction.hpp"

using namespace teletune::ident;

namespace {

FrictionData make_data(const SynthJoint& j, const SynthFrictionOptions& o, int index) {
  const auto L = synth_friction_log(j, o, index);
  FrictionData d;
  d.q = L.q;
  d.qd = L.qd;
  d.tau_f = friction_from_log(L.tau, L.qdd, j.inertia);
  return d;
}

void BM_FrictionFit_1e6(benchmark::State& state) {
  SynthFrictionOptions o;
  o.dt = 0.001;
  o.substeps = 4;
  o.duration = 999.999;  // 1e6 samples
  o.noise_tau = 0.005;
  static const FrictionData d = make_data(SynthJoint{}, o, 0);
  for (auto _ : state) {
    auto r = fit_friction(d, nullptr);
    benchmark::DoNotOptimize(r.final_cost);
  }
  state.counters["samples"] = static_cast<double>(d.size());
}
BENCHMARK(BM_FrictionFit_1e6)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_FrictionFit_7Joints(benchmark::State& state) {
  SynthFrictionOptions o;
  o.noise_tau = 0.005;
  static const std::vector<FrictionData> data = [&] {
    std::vector<FrictionData> v;
    const auto arm = synthetic_arm();
    for (std::size_t k = 0; k < arm.size(); ++k) v.push_back(make_data(arm[k], o, static_cast<int>(k + 1)));
    return v;
  }();
  for (auto _ : state)
    for (const auto& d : data) {
      auto r = fit_friction(d, nullptr);
      benchmark::DoNotOptimize(r.final_cost);
    }
  state.counters["samples_per_joint"] = static_cast<double>(data.front().size());
}
BENCHMARK(BM_FrictionFit_7Joints)->Unit(benchmark::kMillisecond);

}  // namespace
