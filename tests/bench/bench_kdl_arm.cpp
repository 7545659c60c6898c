// The generic arm evaluated by orocos-kdl (kdl_arm.hpp), on data/arms/arm7.json (7 joints):
//   KdlArm7_<term>:   evaluations per second of B, C qd + g, the Christoffel C, forward
//                     dynamics, one RK4 step (counter "items_per_second")
//   KdlArm7_Simulate: closed loop (computed torque / joint SMC, T = 4 ms, RK4 at T/10), simulated
//                     seconds per wall-clock second (counter "sim_s_per_s")
//   Planar2_ForwardDynamics_{Kdl,ClosedForm}: the cost of the generic model against arm2dof.hpp
// The model file is found beside this source (data/arms/), or at $TELETUNE_ARM_MODEL.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "teletune/sim/arm2dof.hpp"
#include "teletune/sim/kdl_arm.hpp"

namespace ts = teletune::sim;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

std::string arm_file(const char* name) {
  if (const char* env = std::getenv("TELETUNE_ARM_MODEL"); env && std::string(name) == "arm7.json") return env;
  return (std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "data" / "arms" / name).string();
}

const ts::KdlArm& arm7() {
  static const ts::KdlArm arm(ts::load_arm_model(arm_file("arm7.json")));
  return arm;
}

VectorXd pose7() {
  VectorXd q(7);
  q << 0.3, 0.8, -0.4, -1.2, 0.5, 0.9, -0.3;
  return q;
}
VectorXd speed7() {
  VectorXd qd(7);
  qd << 0.5, -0.5, 0.8, 0.3, -1.0, 1.0, 2.0;
  return qd;
}

}  // namespace

static void KdlArm7_Inertia(benchmark::State& state) {
  const ts::KdlArm arm = arm7();
  const VectorXd q = pose7();
  MatrixXd B(7, 7);
  for (auto _ : state) {
    arm.inertia(q, B);
    benchmark::DoNotOptimize(B.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(KdlArm7_Inertia);

static void KdlArm7_NonlinearTerms(benchmark::State& state) {
  const ts::KdlArm arm = arm7();
  const VectorXd q = pose7(), qd = speed7();
  VectorXd n(7);
  for (auto _ : state) {
    arm.nonlinear_terms(q, qd, n);
    benchmark::DoNotOptimize(n.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(KdlArm7_NonlinearTerms);

static void KdlArm7_CoriolisMatrix(benchmark::State& state) {
  const ts::KdlArm arm = arm7();
  const VectorXd q = pose7(), qd = speed7();
  MatrixXd C(7, 7);
  for (auto _ : state) {
    arm.coriolis_matrix(q, qd, C);
    benchmark::DoNotOptimize(C.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(KdlArm7_CoriolisMatrix);

static void KdlArm7_ForwardDynamics(benchmark::State& state) {
  const ts::KdlArm arm = arm7();
  const VectorXd q = pose7(), qd = speed7(), tau = VectorXd::Constant(7, 1.0);
  VectorXd qdd(7);
  for (auto _ : state) {
    arm.forward_dynamics(q, qd, tau, qdd);
    benchmark::DoNotOptimize(qdd.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(KdlArm7_ForwardDynamics);

static void KdlArm7_Rk4Step(benchmark::State& state) {
  const ts::KdlArm arm = arm7();
  VectorXd q = pose7(), qd = speed7();
  const VectorXd tau = VectorXd::Zero(7);
  for (auto _ : state) {
    arm.rk4_step(q, qd, tau, 1e-4);
    benchmark::DoNotOptimize(q.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(KdlArm7_Rk4Step);

// Arg: 0 computed torque, 1 joint SMC; 5 s of the 0.5 Hz sine tracking of the unit tests.
static void KdlArm7_Simulate(benchmark::State& state) {
  const ts::KdlArm plant = arm7();
  const ts::KdlArm model(ts::scaled_inertial(plant.model(), 0.8));
  VectorXd center(7), amp(7);
  center << 0.2, 0.6, -0.3, -1.2, 0.4, 0.8, 0.0;
  amp << 0.5, 0.3, 0.5, 0.4, 0.6, 0.5, 0.8;
  const ts::JointReference ref = ts::sine_reference(center, amp, 0.5);
  ts::ArmSimOptions o;
  o.duration = 5.0;
  o.controller = state.range(0) == 0 ? ts::ArmControllerKind::kComputedTorque : ts::ArmControllerKind::kJointSmc;
  double simulated = 0;
  for (auto _ : state) {
    const ts::ArmSimResult r = ts::simulate_arm(plant, model, ref, o);
    benchmark::DoNotOptimize(r.rms_error);
    simulated += o.duration;
  }
  state.counters["sim_s_per_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["fd_per_sim_s"] = 4.0 * o.substeps / o.T;  // forward-dynamics evaluations
}
BENCHMARK(KdlArm7_Simulate)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

static void Planar2_ForwardDynamics_Kdl(benchmark::State& state) {
  const ts::KdlArm arm(ts::load_arm_model(arm_file("planar2_table51.json")));
  const Eigen::Vector2d q(0.3, -0.7), qd(1.0, -2.0), tau(10.0, 5.0);
  Eigen::Vector2d qdd;
  for (auto _ : state) {
    arm.forward_dynamics(q, qd, tau, qdd);
    benchmark::DoNotOptimize(qdd.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(Planar2_ForwardDynamics_Kdl);

static void Planar2_ForwardDynamics_ClosedForm(benchmark::State& state) {
  const ts::TwoLinkParams p = ts::table51_nominal();
  Eigen::Vector2d q(0.3, -0.7), qd(1.0, -2.0), tau(10.0, 5.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(q.data());
    Eigen::Vector2d qdd = ts::two_link_forward_dynamics(p, q, qd, tau);
    benchmark::DoNotOptimize(qdd.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(Planar2_ForwardDynamics_ClosedForm);
