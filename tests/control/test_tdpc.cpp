// Time-domain passivity control (Hannaford & Ryu 2002) on a port made active by negative damping.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/tdpc.hpp"

using namespace teletune::control;

namespace {
struct Result {
  double E_min = 0.0;   // minimum observed energy (with the PC)
  double v_max_late = 0.0;
  double E_port_min = 0.0;  // independent observer of the modified port
};

// Device m xdd = f_op - f_out; the virtual environment is a spring with negative damping,
// f = k x - b v (active); an operator pulse starts the motion.
Result run(bool with_pc, double b, double k_env, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.5, 2.0);
  const double m = U(rng), T = 0.001, amp = U(rng);
  TdpcConfig c;
  c.T = T;
  Tdpc pc(c);
  PassivityObserverConfig oc;
  oc.T = T;
  PassivityObserver check(oc);  // independent observer on (f_out, v)
  double x = 0.0, v = 0.0;
  Result r;
  for (int n = 0; n < 20000; ++n) {
    const double t = n * T;
    const double f_op = t < 0.1 ? amp : 0.0;
    const double f = k_env * x - b * v;
    double f_out = f;
    if (with_pc) {
      pc.step(f, v, f_out);
      r.E_min = std::min(r.E_min, pc.energy());
    }
    check.step(f_out, v, 0.0, 0.0);
    r.E_port_min = std::min(r.E_port_min, check.energy());
    if (t > 15.0) r.v_max_late = std::max(r.v_max_late, std::fabs(v));
    v += T * (f_op - f_out) / m;
    x += T * v;
  }
  return r;
}
}  // namespace

TEST(Tdpc, ConfigValidation) {
  TdpcConfig c;
  EXPECT_NO_THROW(Tdpc{c});
  c.T = -1.0;
  EXPECT_THROW(Tdpc{c}, std::invalid_argument);
}

TEST(Tdpc, ClosedFormStep) {
  Tdpc pc({0.01, 1e-9, INFINITY});
  double f_out = 0.0;
  // passive sample: nothing changes
  EXPECT_EQ(pc.step(2.0, 1.0, f_out), StepStatus::kOk);
  EXPECT_DOUBLE_EQ(f_out, 2.0);
  EXPECT_NEAR(pc.energy(), 0.02, 1e-15);
  // active sample: E_pre = 0.02 - 0.01 * 6 * 1 = -0.04 -> alpha = 0.04 / (0.01 * 1) = 4
  EXPECT_EQ(pc.step(-6.0, 1.0, f_out), StepStatus::kOk);
  EXPECT_NEAR(pc.alpha(), 4.0, 1e-12);
  EXPECT_NEAR(f_out, -2.0, 1e-12);
  EXPECT_NEAR(pc.energy(), 0.0, 1e-15);
}

TEST(Tdpc, KeepsObservedEnergyNonnegativeOnActiveSystem) {
  for (unsigned seed = 0; seed < 10; ++seed) {
    const Result without = run(false, 0.6, -20.0, seed);
    const Result with = run(true, 0.6, -20.0, seed);
    EXPECT_LT(without.E_port_min, -1.0) << seed;  // active: energy flows out of the port
    EXPECT_GT(without.v_max_late, 10.0) << seed;  // and the oscillation grows
    EXPECT_GE(with.E_min, -1e-12) << seed;
    EXPECT_GE(with.E_port_min, -1e-9) << seed;   // an independent observer agrees
    EXPECT_LT(with.v_max_late, 1.0) << seed;
  }
}

TEST(Tdpc, NonFiniteInput) {
  Tdpc pc;
  double f_out = 1.0;
  pc.step(1.0, 1.0, f_out);
  const double E = pc.energy();
  EXPECT_EQ(pc.step(std::nan(""), 1.0, f_out), StepStatus::kNonFiniteInput);
  EXPECT_EQ(f_out, 0.0);
  EXPECT_EQ(pc.energy(), E);
}
