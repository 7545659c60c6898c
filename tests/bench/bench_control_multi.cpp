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

// ---- operational-space SMC and the worst-case QP ----
// 7-link planar arm (unit links and inertia), 3-D task: x, y and the end orientation.
class Planar7 : public RobotModel<7, 3> {
 public:
  void inertia(const JointVector& q, JointMatrix& B) const noexcept override {
    B.setIdentity();
    for (int i = 0; i + 1 < 7; ++i) B(i, i + 1) = B(i + 1, i) = 0.1 * std::cos(q(i + 1));
  }
  void coriolis(const JointVector&, const JointVector& qd, JointMatrix& C) const noexcept override {
    C.setZero();
    for (int i = 0; i + 1 < 7; ++i) C(i, i + 1) = 0.05 * qd(i + 1);
  }
  void gravity(const JointVector& q, JointVector& g) const noexcept override {
    double ph = 0.0;
    for (int i = 0; i < 7; ++i) ph += q(i), g(i) = 9.81 * std::cos(ph) * (7 - i) / 7.0;
  }
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override {
    double ph = 0;
    x.setZero();
    for (int i = 0; i < 7; ++i) ph += q(i), x(0) += std::cos(ph), x(1) += std::sin(ph);
    x(2) = ph;
  }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override {
    J.setZero();
    double ph = 0;
    for (int i = 0; i < 7; ++i) {
      ph += q(i);
      for (int j = 0; j <= i; ++j) J(0, j) -= std::sin(ph), J(1, j) += std::cos(ph);
      J(2, i) = 1.0;
    }
  }
  void jacobian_dot_qd(const JointVector& q, const JointVector& qd, TaskVector& r) const noexcept override {
    r.setZero();
    double ph = 0, w = 0;
    for (int i = 0; i < 7; ++i) ph += q(i), w += qd(i), r(0) -= std::cos(ph) * w * w, r(1) -= std::sin(ph) * w * w;
  }
};

// TaskSmc<7, 3> with inverse dynamics (step_torque): pseudo-inverse (arg 0) or QP with a box and
// 2 rows (arg 1), null-space surface on.
void BM_TaskSmc7(benchmark::State& state) {
  Planar7 arm;
  TaskSmcConfig<7, 3> c;
  c.mode = state.range(0) ? EquivalentControl::kQp : EquivalentControl::kPseudoInverse;
  c.null_space_surface = true;
  c.qp.rows = 2;
  TaskSmc<7, 3> smc(c, arm);
  const Eigen::Matrix<double, 7, 1> lo = Eigen::Matrix<double, 7, 1>::Constant(-2.0), hi = -lo;
  smc.qp().set_box(lo, hi);
  const Eigen::Matrix<double, 1, 7> r1 = Eigen::Matrix<double, 1, 7>::Ones();
  Eigen::Matrix<double, 1, 7> r2 = Eigen::Matrix<double, 1, 7>::Zero();
  r2(0) = 1.0;
  r2(6) = -1.0;
  smc.qp().set_row(0, r1, -0.5, 0.5);
  smc.qp().set_row(1, r2, -0.3, 0.3);
  TaskSmcInput<7, 3> in;
  for (int i = 0; i < 7; ++i) in.q(i) = 0.3 - 0.05 * i;
  Eigen::Matrix<double, 7, 1> tau, zero = Eigen::Matrix<double, 7, 1>::Zero();
  int k = 0;
  timed(state, [&] {
    in.x_d << 3.0 + 0.5 * std::sin(0.01 * k), 3.0, 0.5;  // far target: constraints active
    ++k;
    smc.step_torque(in, zero, tau);
    benchmark::DoNotOptimize(tau.data());
  });
}
BENCHMARK(BM_TaskSmc7)->Arg(0)->Arg(1);

// Worst-case QP of the runtime: 7 variables (a 7-joint arm), box on every variable and 7 general
// rows, cold start every call (warm start cleared), an unconstrained minimum far outside so that
// the largest possible active set (7 = n constraints) is reached. counters: active, iterations.
void BM_QpWorstCaseCold(benchmark::State& state) {
  QpSolver qp(7, 7);
  for (int i = 0; i < 7; ++i) {
    qp.H()(i, i) = 2.0 + i;
    for (int j = 0; j < i; ++j) qp.H()(i, j) = qp.H()(j, i) = 0.1 * std::cos(1.0 + i + j);
    qp.lb()(i) = -1.0;
    qp.ub()(i) = 1.0;
    for (int j = 0; j < 7; ++j) qp.A()(j, i) = (i == j ? 1.0 : 0.2 * std::sin(1.0 + i * j));
    qp.lbA()(i) = -0.5;
    qp.ubA()(i) = 0.5;
  }
  int k = 0;
  long active = 0, iters = 0, calls = 0, max_active = 0, max_iters = 0;
  timed(state, [&] {
    for (int i = 0; i < 7; ++i) qp.g()(i) = -40.0 * (i + 1) * (1.0 + 0.1 * std::sin(0.01 * k + i));
    ++k;
    qp.clear_warm_start();
    const QpResult r = qp.solve();
    active += r.active_count;
    iters += r.iterations;
    max_active = std::max<long>(max_active, r.active_count);
    max_iters = std::max<long>(max_iters, r.iterations);
    ++calls;
    benchmark::DoNotOptimize(qp.x().data());
  });
  state.counters["active"] = calls ? static_cast<double>(active) / calls : 0.0;
  state.counters["iterations"] = calls ? static_cast<double>(iters) / calls : 0.0;
  state.counters["max_active"] = static_cast<double>(max_active);
  state.counters["max_iterations"] = static_cast<double>(max_iters);
}
BENCHMARK(BM_QpWorstCaseCold);

}  // namespace
