// Simulation speed: simulated seconds per wall-clock second (counter "sim_s_per_s").
//   Teleop1Dof: the Fig. 4.3 world (SMC on master and slave, 6e5 N/m wall, RK4 at T/10).
//   Arm2Dof:    the six 10-s runs of the built-in 'arm-2dof' (TaskSmc + STA, QP in four of them).
#include <benchmark/benchmark.h>

#include "teletune/sim/experiments.hpp"
#include "teletune/sim/teleop.hpp"

namespace ts = teletune::sim;

static ts::TeleopScenario teleop_scenario(int substeps) {
  ts::TeleopScenario s;
  s.duration = 20.0;
  s.substeps = substeps;
  for (ts::DeviceSpec* d : {&s.master, &s.slave}) {
    d->m = 1.0;
    d->b = 2.0;
    d->controller.kind = ts::ControllerKind::kSmc;
    d->controller.estimate = {1.2, 2.6};
    d->controller.law.switching = teletune::control::Switching::kSigmoid;
  }
  s.slave.controller.target = {1.0, 20.0, 100.0};
  s.slave.force_sensor_bandwidth = 30.0;
  s.channel.delay = 0.1;
  s.channel.kf = 0.3;
  s.wall.enabled = true;
  s.op.shape = ts::ForceShape::kSine;
  s.op.amplitude = 5.0;
  s.op.frequency = 0.2;
  return s;
}

static void Teleop1Dof(benchmark::State& state) {
  const ts::TeleopScenario s = teleop_scenario(static_cast<int>(state.range(0)));
  double simulated = 0;
  for (auto _ : state) {
    ts::TeleopResult r = ts::simulate_teleop(s);
    benchmark::DoNotOptimize(r.metrics.tracking_rms);
    simulated += s.duration;
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(Teleop1Dof)->Arg(10)->Arg(1)->Unit(benchmark::kMillisecond);

static void Arm2Dof(benchmark::State& state) {
  double simulated = 0;
  for (auto _ : state) {
    ts::ExperimentResult e = ts::run_builtin("arm-2dof");
    benchmark::DoNotOptimize(e.runs.size());
    simulated += 6 * 10.0;
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(Arm2Dof)->Unit(benchmark::kMillisecond);
