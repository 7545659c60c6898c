// Real-time safety of the constrained, energy-based and multi-DOF controllers:
// (1) step()/solve() never allocate: global operator new/delete are replaced by counting versions
//     and Eigen's own heap path (which calls malloc directly) is checked with
//     EIGEN_RUNTIME_NO_MALLOC for the code instantiated in this file;
// (2) one NaN/inf test per controller: zero output, state untouched (common.hpp).
#include <atomic>
#include <cstdlib>
#include <new>

static std::atomic<long> g_news{0};
static std::atomic<long> g_eigen_mallocs{0};
static std::atomic<bool> g_counting{false};

#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                                          \
  do {                                                           \
    if (!(x) && g_counting.load()) g_eigen_mallocs.fetch_add(1); \
  } while (false)

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "planar3.hpp"
#include "teletune/control/joint_smc.hpp"
#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/qp.hpp"
#include "teletune/control/smpc.hpp"
#include "teletune/control/task_smc.hpp"
#include "teletune/control/tdpc.hpp"
#include "teletune/control/variable_impedance.hpp"

// The replacement operators pair malloc with free; after inlining GCC cannot see that and warns.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (g_counting.load()) g_news.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  if (g_counting.load()) g_news.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_counting.load()) g_news.fetch_add(1);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  if (g_counting.load()) g_news.fetch_add(1);
  return std::malloc(n ? n : 1);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using namespace teletune::control;

namespace {

class Planar : public teletune::test::Planar3Kinematics {  // 3 links of 1 m, unit inertia
 public:
  void inertia(const JointVector&, JointMatrix& B) const noexcept override { B.setIdentity(); }
  void coriolis(const JointVector&, const JointVector&, JointMatrix& C) const noexcept override { C.setZero(); }
  void gravity(const JointVector&, JointVector& g) const noexcept override { g.setZero(); }
};

struct Counting {
  Counting() {
    g_news = 0;
    g_eigen_mallocs = 0;
    Eigen::internal::set_is_malloc_allowed(false);
    g_counting = true;
  }
  ~Counting() {
    g_counting = false;
    Eigen::internal::set_is_malloc_allowed(true);
  }
};

constexpr int kCalls = 2000;

}  // namespace

TEST(RtSafetyMulti, QpSolveDoesNotAllocate) {
  QpSolver qp(7, 6);
  for (int i = 0; i < 7; ++i) {
    qp.H()(i, i) = 2.0 + i;
    qp.g()(i) = -3.0 * (i + 1);
    qp.ub()(i) = 1.0;
    qp.lb()(i) = -1.0;
  }
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 7; ++i) qp.A()(j, i) = std::sin(1.0 + i * j);
    qp.ubA()(j) = 0.5;
  }
  QpResult r;
  {
    Counting c;
    for (int k = 0; k < kCalls; ++k) {
      qp.g()(k % 7) += 0.01 * std::sin(k);
      r = qp.solve();
    }
  }
  EXPECT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_EQ(g_news.load(), 0);
  EXPECT_EQ(g_eigen_mallocs.load(), 0);
}

TEST(RtSafetyMulti, SmpcStepsDoNotAllocate) {
  SmpcConfig sc;
  sc.v_low = -1.0;
  sc.v_high = 1.0;
  sc.rows = 1;
  Smpc smpc(sc);
  smpc.set_row(0, 1.0, -0.5, 2.0);
  SmpcQpConfig qc;
  qc.rows = 3;
  SmpcQp<7, 6> sq(qc);
  Eigen::Matrix<double, 7, 1> lo = Eigen::Matrix<double, 7, 1>::Constant(-2), hi = -lo, v;
  sq.set_box(lo, hi);
  Eigen::Matrix<double, 6, 7> A;
  for (int i = 0; i < 42; ++i) A(i) = std::cos(0.3 * i);
  Eigen::Matrix<double, 6, 1> b;
  SmpcOutput out;
  {
    Counting c;
    for (int k = 0; k < kCalls; ++k) {
      smpc.step({0.01 * k, 0.0, 0.0, 5.0 * std::sin(0.01 * k)}, out);
      for (int i = 0; i < 6; ++i) b(i) = 3.0 * std::sin(0.01 * k + i);
      sq.set_row(k % 3, A.row(k % 6), -1.0, 1.0);
      sq.solve(A, b, v);
    }
  }
  EXPECT_EQ(g_news.load(), 0);
  EXPECT_EQ(g_eigen_mallocs.load(), 0);
}

TEST(RtSafetyMulti, EnergyControllersDoNotAllocate) {
  PassivityObserver po;
  NonConservativePassivityObserver nc;
  TwoSidedPassivityObserver ts;
  EnergyTrend tr;
  Tdpc pc;
  TwoStateImpedance sm;
  ContinuousImpedanceAdaptation ca;
  double f_out = 0.0;
  {
    Counting c;
    for (int k = 0; k < kCalls; ++k) {
      const double s = std::sin(0.01 * k);
      po.step(s, -s, 0.5 * s, s);
      NonConservativeSample smp;
      smp.f_h = s;
      smp.xd_m = s;
      nc.step(smp);
      ts.step(s, s, 1.0);
      tr.step(s);
      pc.step(-s, s, f_out);
      sm.step(po.trend(), k % 500 < 250);
      ca.step(-po.trend());
    }
  }
  EXPECT_EQ(g_news.load(), 0);
  EXPECT_EQ(g_eigen_mallocs.load(), 0);
}

TEST(RtSafetyMulti, MultiDofControllersDoNotAllocate) {
  JointSmcConfig<7> jc;
  JointSmc<7> joint(jc);
  JointSmcInput<7> jin;
  Eigen::Matrix<double, 7, 1> jv;
  Planar arm;
  TaskSmcConfig<3, 2> tc;
  tc.mode = EquivalentControl::kQp;
  tc.qp.rows = 1;
  tc.null_space_surface = true;
  TaskSmc<3, 2> task_qp(tc, arm);
  tc.mode = EquivalentControl::kPseudoInverse;
  TaskSmc<3, 2> task_pinv(tc, arm);
  TaskSmcInput<3, 2> tin;
  tin.q << 0.2, 0.8, -0.7;
  tin.x_d << 1.5, 1.2;
  Eigen::Vector3d tv, tau;
  const Eigen::RowVector3d jphi(1, 1, 1);
  {
    Counting c;
    for (int k = 0; k < kCalls; ++k) {
      jin.q.setConstant(0.001 * k);
      joint.step(jin, jv);
      task_qp.qp().set_row(0, jphi, 0.1, 0.1);
      task_qp.step(tin, tv);
      task_pinv.step(tin, tv);
      inverse_dynamics(arm, tin.q, tin.qd, tv, Eigen::Vector3d::Zero().eval(), tau);
      tin.qd += 0.001 * tv;
      tin.q += 0.001 * tin.qd;
    }
  }
  EXPECT_EQ(g_news.load(), 0);
  EXPECT_EQ(g_eigen_mallocs.load(), 0);
}

TEST(RtSafetyMulti, CountersWork) {
  // the counters themselves must see an allocation, or the tests above prove nothing
  {
    Counting c;
    void* p = ::operator new(16);  // a direct call: new-expressions may be elided
    ::operator delete(p);
    Eigen::MatrixXd m(20, 20);
    m.setZero();
  }
  EXPECT_EQ(g_news.load(), 1);
  EXPECT_GE(g_eigen_mallocs.load(), 1);
}

// ---- NaN / inf: defined safe behaviour per controller ----
namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInfv = std::numeric_limits<double>::infinity();
}  // namespace

TEST(RtSafetyMulti, QpNaNIsInvalidInput) {
  QpSolver qp(2, 1);
  qp.g() << 1.0, kNaN;
  EXPECT_EQ(qp.solve().status, QpStatus::kInvalidInput);
  qp.g() << 1.0, 1.0;
  qp.A() << kInfv, 1.0;
  EXPECT_EQ(qp.solve().status, QpStatus::kInvalidInput);
  qp.A() << 1.0, 1.0;
  EXPECT_EQ(qp.solve().status, QpStatus::kOptimal);  // recovers
}

TEST(RtSafetyMulti, SmpcNaN) {
  Smpc s{SmpcConfig{}};
  SmpcOutput o;
  s.step({0.1, 0.0, 0.0, 0.0}, o);
  const double sigma = o.sigma;
  EXPECT_EQ(s.step({kNaN, 0.0, 0.0, 0.0}, o), StepStatus::kNonFiniteInput);
  EXPECT_EQ(o.v, 0.0);
  s.step({0.1, 0.0, 0.0, 0.0}, o);
  EXPECT_NEAR(o.sigma, sigma + SmpcConfig{}.kbar / SmpcConfig{}.mbar * SmpcConfig{}.T * 0.1, 1e-15);
}

TEST(RtSafetyMulti, ObserversNaN) {
  PassivityObserver po;
  po.step(1.0, 1.0, 0.0, 0.0);
  EXPECT_EQ(po.step(kInfv, 1.0, 0.0, 0.0), StepStatus::kNonFiniteInput);
  EXPECT_NEAR(po.energy(), 0.004, 1e-15);
  NonConservativePassivityObserver nc;
  NonConservativeSample s;
  s.f_e = kNaN;
  EXPECT_EQ(nc.step(s), StepStatus::kNonFiniteInput);
  TwoSidedPassivityObserver ts;
  EXPECT_EQ(ts.step(1.0, 1.0, kNaN), StepStatus::kNonFiniteInput);
  EXPECT_EQ(ts.observed(), 0.0);
}

TEST(RtSafetyMulti, TdpcNaN) {
  Tdpc pc;
  double f = 5.0;
  EXPECT_EQ(pc.step(1.0, kInfv, f), StepStatus::kNonFiniteInput);
  EXPECT_EQ(f, 0.0);
  EXPECT_EQ(pc.energy(), 0.0);
}

TEST(RtSafetyMulti, VariableImpedanceNaN) {
  TwoStateImpedance sm;
  EXPECT_EQ(sm.step(kNaN, true), StepStatus::kNonFiniteInput);
  EXPECT_EQ(sm.state(), ImpedanceState::kH);
  ContinuousImpedanceAdaptation ca;
  EXPECT_EQ(ca.step(kNaN), StepStatus::kNonFiniteInput);
  EXPECT_EQ(ca.rho(), 0.0);
}

TEST(RtSafetyMulti, JointAndTaskSmcNaN) {
  JointSmc<7> j{JointSmcConfig<7>{}};
  JointSmcInput<7> in;
  Eigen::Matrix<double, 7, 1> v;
  in.qdd_ref(6) = kNaN;
  EXPECT_EQ(j.step(in, v), StepStatus::kNonFiniteInput);
  EXPECT_EQ(v.norm(), 0.0);
  Planar arm;
  TaskSmc<3, 2> t(TaskSmcConfig<3, 2>{}, arm);
  TaskSmcInput<3, 2> tin;
  tin.q << 0.2, 0.8, -0.7;
  tin.h(1) = kInfv;
  Eigen::Vector3d tv;
  EXPECT_EQ(t.step(tin, tv), StepStatus::kNonFiniteInput);
  EXPECT_EQ(tv.norm(), 0.0);
  tin.h(1) = 0.0;
  EXPECT_EQ(t.step(tin, tv), StepStatus::kOk);
}
