// Real-time safety of the 1-DOF runtime controllers: step() must not allocate (global operator
// new/delete are replaced by counting versions in this executable), and every controller has a
// defined safe behaviour on NaN/inf inputs (StepStatus::kNonFiniteInput, zero output, state kept).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "teletune/control/friction_ff.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"
#include "teletune/control/momentum_observer.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"

namespace {
std::atomic<long> g_allocs{0};
std::atomic<bool> g_counting{false};
void* counted_alloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* counted_aligned(std::size_t n, std::align_val_t a) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = static_cast<std::size_t>(a);
  void* p = std::aligned_alloc(al, ((n ? n : 1) + al - 1) / al * al);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

// The replacement operators pair malloc with free; after inlining GCC cannot see that and warns.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted_alloc(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace tc = teletune::control;

namespace {
struct Counting {
  Counting() {
    g_allocs = 0;
    g_counting = true;
  }
  ~Counting() { g_counting = false; }
};
// A deterministic, varied input sequence (no RNG objects inside the counted region).
double sig(int k, int j) { return std::sin(0.013 * k * (j + 1) + j) * (1.0 + 0.2 * j); }
}  // namespace

TEST(RtSafety, CountingAllocatorWorks) {
  long n;
  {
    Counting c;
    auto* p = new double[8];
    delete[] p;
    n = g_allocs;
  }
  EXPECT_EQ(n, 1);
}

TEST(RtSafety, NoAllocationInAnyStep) {
  std::vector<tc::LevantDifferentiator> levants;
  for (int o = 1; o <= 5; ++o) levants.emplace_back(tc::LevantConfig{o, 10.0, 0.004, 2});
  tc::DirtyDerivative dd({100.0, 0.004});
  tc::SecondOrderDifferentiator sd({50.0, 0.7, 0.004});
  tc::FrictionModel fm;
  fm.positive = {0.0214, 0.1386, 0.1714, 4.0, 0.0183};
  fm.negative = {0.0253, -0.1008, -0.1870, 4.0, 0.0147};
  tc::FrictionCompensator ffm(fm, 0.03, 0.004);
  tc::FrictionCompensator ffl = tc::FrictionCompensator::lugre(fm, 300.0, 0.5, 0.004);
  tc::MasterImpedanceController mi({});
  tc::SlaveImpedanceController si({});
  tc::MasterSmcConfig smc_cfg;
  smc_cfg.law.kind = tc::Switching::kSigmoid;
  smc_cfg.surface.integral_limit = 0.5;
  tc::MasterSmc msmc(smc_cfg);
  tc::SlaveSmc ssmc({});
  tc::MasterSta msta({});
  tc::SlaveSta ssta({});
  tc::MasterSuboptimal msub({});
  tc::SlaveSuboptimal ssub({});
  tc::PredictiveMasterSmcConfig pm_cfg;
  pm_cfg.delay_steps = 3;
  tc::PredictiveMasterSmc<8> pm(pm_cfg);
  tc::PredictiveSlaveSmcConfig ps_cfg;
  ps_cfg.delay_steps = 8;
  tc::PredictiveSlaveSmc<8> ps(ps_cfg);
  tc::MomentumObserver1Dof mo1({20.0, 0.004});
  tc::MomentumObserver<7> mo7({});
  Eigen::Matrix<double, 7, 7> M = Eigen::Matrix<double, 7, 7>::Identity(), C;
  Eigen::Matrix<double, 7, 1> v7;

  double sink = 0;
  long allocs;
  int steps = 0;
  {
    Counting counting;
    for (int k = 0; k < 20000; ++k) {
      const double a = sig(k, 0), b = sig(k, 1), c = sig(k, 2), d = sig(k, 3);
      for (auto& l : levants) {
        l.step(a);
        sink += l.estimate(1);
      }
      dd.step(a);
      sd.step(b);
      sink += dd.derivative() + sd.derivative();
      sink += tc::friction_torque(fm, a, 0.01 * b) + tc::friction_torque_simplified(fm, 0.01 * c) +
              ffm.step(a, 0.01 * d) + ffl.step(a, 0.01 * d);
      const tc::MasterSignals ms{a, b, c, d};
      const tc::SlaveSignals ss{a, b, c, d, a * b, c * d, a - d};
      mi.step(ms);
      si.step(ss);
      msmc.step(ms);
      ssmc.step(ss);
      msta.step(ms);
      ssta.step(ss);
      msub.step(ms);
      ssub.step(ss);
      pm.step(ms);
      ps.step(ss);
      mo1.step(1.0 + 0.1 * a, 0.0, b, c, d, 0.1 * b);
      C.setConstant(0.01 * a);
      v7.setConstant(b);
      mo7.step(M, C, v7, v7, v7, v7);
      sink += mi.force() + si.force() + msmc.force() + ssmc.force() + msta.force() + ssta.force() +
              msub.force() + ssub.force() + pm.force() + ps.force() + mo1.residual() +
              mo7.residual()(3);
      ++steps;
    }
    allocs = g_allocs;
  }
  EXPECT_EQ(allocs, 0) << "heap allocations inside step() over " << steps << " samples";
  EXPECT_TRUE(std::isfinite(sink));
}

// One test per controller: NaN/inf input -> kNonFiniteInput and zero output.
TEST(RtSafety, NonFiniteLevant) {
  tc::LevantDifferentiator l({2, 1.0, 0.004, 1});
  l.step(1.0);
  const double z1 = l.estimate(1);
  EXPECT_EQ(l.step(NAN), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(l.estimate(1), z1);  // an estimator keeps its last estimate
}
TEST(RtSafety, NonFiniteLinearDiff) {
  tc::DirtyDerivative d({});
  tc::SecondOrderDifferentiator s({});
  EXPECT_EQ(d.step(INFINITY), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(s.step(NAN), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(d.derivative(), 0.0);
  EXPECT_EQ(s.derivative(), 0.0);
}
TEST(RtSafety, NonFiniteFrictionFF) {
  tc::FrictionModel fm;
  fm.positive.tau_c = 1.0;
  EXPECT_EQ(tc::friction_torque(fm, NAN, 1.0), 0.0);
  EXPECT_EQ(tc::friction_torque_simplified(fm, -INFINITY), 0.0);
}
template <class Ctl, class Sig>
void expect_safe(Ctl& c, const Sig& good, Sig bad) {
  c.step(good);
  EXPECT_EQ(c.step(bad), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(c.force(), 0.0);
}
TEST(RtSafety, NonFiniteImpedance) {
  tc::MasterImpedanceController m({});
  tc::SlaveImpedanceController s({});
  expect_safe(m, tc::MasterSignals{1, 1, 1, 1}, tc::MasterSignals{1, NAN, 1, 1});
  expect_safe(s, tc::SlaveSignals{1, 1, 1, 1, 1, 1, 1}, tc::SlaveSignals{1, 1, 1, 1, 1, 1, NAN});
}
TEST(RtSafety, NonFiniteSmc) {
  tc::MasterSmc m({});
  tc::SlaveSmc s({});
  expect_safe(m, tc::MasterSignals{1, 1, 1, 1}, tc::MasterSignals{INFINITY, 1, 1, 1});
  expect_safe(s, tc::SlaveSignals{1, 1, 1, 1, 1, 1, 1}, tc::SlaveSignals{1, NAN, 1, 1, 1, 1, 1});
}
TEST(RtSafety, NonFiniteSuperTwisting) {
  tc::MasterSta m({});
  tc::SlaveSta s({});
  expect_safe(m, tc::MasterSignals{1, 1, 1, 1}, tc::MasterSignals{1, 1, NAN, 1});
  expect_safe(s, tc::SlaveSignals{1, 1, 1, 1, 1, 1, 1}, tc::SlaveSignals{1, 1, NAN, 1, 1, 1, 1});
}
TEST(RtSafety, NonFiniteSuboptimal) {
  tc::MasterSuboptimal m({});
  tc::SlaveSuboptimal s({});
  expect_safe(m, tc::MasterSignals{1, 1, 1, 1}, tc::MasterSignals{1, 1, 1, -INFINITY});
  expect_safe(s, tc::SlaveSignals{1, 1, 1, 1, 1, 1, 1}, tc::SlaveSignals{1, 1, 1, NAN, 1, 1, 1});
}
TEST(RtSafety, NonFinitePredictiveSmc) {
  tc::PredictiveMasterSmc<4> m({});
  tc::PredictiveSlaveSmc<4> s({});
  expect_safe(m, tc::MasterSignals{1, 1, 1, 1}, tc::MasterSignals{NAN, 1, 1, 1});
  expect_safe(s, tc::SlaveSignals{1, 1, 1, 1, 1, 1, 1}, tc::SlaveSignals{1, 1, 1, 1, NAN, 1, 1});
}
TEST(RtSafety, NonFiniteMomentumObserver) {
  tc::MomentumObserver1Dof o({});
  o.step(1, 0, 0.5, 1);
  o.step(1, 0, 0.6, 1);
  EXPECT_EQ(o.step(1, 0, NAN, 1), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(o.residual(), 0.0);
  tc::MomentumObserver<3> o3({});
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
  Eigen::Vector3d v(1, 2, 3);
  o3.step(M, M, v, v, v, v);
  M(1, 2) = NAN;
  EXPECT_EQ(o3.step(M, M, v, v, v, v), tc::StepStatus::kNonFiniteInput);
  EXPECT_TRUE(o3.residual().isZero());
}
