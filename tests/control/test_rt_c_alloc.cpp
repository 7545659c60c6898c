// Real-time proof at the C level: malloc/calloc/realloc/free/aligned_alloc/posix_memalign are
// interposed (c_alloc_hooks.hpp) and counted around every step() and every online setter of the
// runtime controllers: set_target of each controller, the QP box/row/weight updates, the
// impedance scheduler's switches (which retarget a running slave controller), the NC observer's
// profile. Unlike counting operator new, this also sees Eigen's heap path, std::function, iostreams
// and any C library call.
#include "c_alloc_hooks.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/control/impedance.hpp"
#include "teletune/control/impedance_scheduler.hpp"
#include "planar3.hpp"
#include "teletune/control/joint_smc.hpp"
#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"
#include "teletune/control/momentum_observer.hpp"
#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/qp.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/smpc.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/control/task_smc.hpp"
#include "teletune/control/tdpc.hpp"
#include "teletune/control/variable_impedance.hpp"

using namespace teletune::control;

namespace {

#define SKIP_WITHOUT_HOOKS() \
  if (!rt_alloc::kActive) GTEST_SKIP() << "malloc is owned by the sanitizer in this build"

class Planar : public teletune::test::Planar3Kinematics {  // 3 links of 1 m, point masses: gravity along -y
 public:
  void inertia(const JointVector& q, JointMatrix& B) const noexcept override {
    B.setIdentity();
    B(0, 1) = B(1, 0) = 0.3 * std::cos(q(1));
  }
  void coriolis(const JointVector&, const JointVector& qd, JointMatrix& C) const noexcept override {
    C.setZero();
    C(0, 1) = 0.1 * qd(1);
  }
  void gravity(const JointVector& q, JointVector& g) const noexcept override {
    g << 9.81 * (std::cos(q(0)) + std::cos(q(0) + q(1))), 9.81 * std::cos(q(0) + q(1)), 0.0;
  }
};

double sig(int k, int j) { return std::sin(0.013 * k * (j + 1) + j) * (1.0 + 0.2 * j); }

SlaveSignals slave_sig(int k) {
  return {0.01 * sig(k, 0), 0.01 * sig(k, 1), 0.01 * sig(k, 2), 0.01 * sig(k, 3), sig(k, 4), 2.0 + sig(k, 5),
          sig(k, 6)};
}
MasterSignals master_sig(int k) { return {0.01 * sig(k, 0), 0.01 * sig(k, 1), sig(k, 2), sig(k, 3)}; }

constexpr int kSteps = 3000;
const ImpedanceTarget kH{2.0, 40.0, 200.0}, kL{1.0, 10.0, 20.0};

}  // namespace

TEST(RtCAlloc, HooksSeeEveryCEntryPoint) {
  SKIP_WITHOUT_HOOKS();
  long n = 0;
  {
    rt_alloc::Scope s;
    void* a = std::malloc(16);
    void* b = std::calloc(4, 8);
    a = std::realloc(a, 64);
    void* c = std::aligned_alloc(64, 128);
    void* d = nullptr;
    if (posix_memalign(&d, 64, 32) != 0) d = nullptr;
    std::free(a);
    std::free(b);
    std::free(c);
    std::free(d);
    n = s.count();
  }
  EXPECT_EQ(n, 9);  // 5 allocations + 4 frees
  {
    rt_alloc::Scope s;
    auto v = std::make_unique<std::vector<double>>(100);  // operator new goes through malloc
    Eigen::MatrixXd m(30, 30);                             // Eigen's aligned heap path
    m.setZero();
    v.reset();
    n = s.count();
  }
  EXPECT_GE(n, 4);
}

// Every 1-DOF controller: step() of all laws, plain and predictive, master and slave, the SMPC with
// its inverse dynamics; set_target on each, alternating H and L every 100 samples.
TEST(RtCAlloc, OneDofStepsAndSetTargets) {
  SKIP_WITHOUT_HOOKS();
  SlaveSmc ssmc({});
  SlaveSta ssta({});
  SlaveSuboptimal ssub({});
  MasterSmc msmc({});
  MasterSta msta({});
  MasterSuboptimal msub({});
  PredictiveSlaveSmcConfig pc;
  pc.delay_steps = 8;
  PredictiveSlaveSmc<8> psmc(pc);
  PredictiveSlidingConfig<SlaveDevice, SuperTwisting> pstac;
  pstac.delay_steps = 5;
  PredictiveSlidingController<SlaveDevice, SuperTwisting, 8> psta(pstac);
  PredictiveSlidingConfig<SlaveDevice, Suboptimal> psubc;
  psubc.delay_steps = 3;
  PredictiveSlidingController<SlaveDevice, Suboptimal, 8> psub(psubc);
  PredictiveMasterSmcConfig pmc;
  pmc.delay_steps = 2;
  PredictiveMasterSmc<4> pm(pmc);
  SlaveImpedanceController simp({});
  SmpcControllerConfig<SlaveDevice> spc;
  spc.smpc.v_low = -2.0;
  spc.smpc.v_high = 2.0;
  spc.smpc.rows = 1;
  SlaveSmpc smpc(spc);
  SmpcControllerConfig<MasterDevice> mpc;
  MasterSmpc msmpc(mpc);
  double sink = 0.0;
  long n = 0;
  int rejected = 0;
  {
    rt_alloc::Scope s;
    for (int k = 0; k < kSteps; ++k) {
      const SlaveSignals ss = slave_sig(k);
      const MasterSignals ms = master_sig(k);
      if (k % 100 == 50) {
        const ImpedanceTarget& t = (k / 100) % 2 ? kL : kH;
        rejected += !ssmc.set_target(t) + !ssta.set_target(t) + !ssub.set_target(t) + !msmc.set_target(t) +
                    !msta.set_target(t) + !msub.set_target(t) + !psmc.set_target(t) + !psta.set_target(t) +
                    !psub.set_target(t) + !pm.set_target(t) + !smpc.set_target(t) + !msmpc.set_target(t);
        rejected += !smpc.set_box(-1.5 - 0.001 * k, 2.0) + !smpc.set_row(0, 1.0, -3.0, 3.0);
        rejected += smpc.set_row(3, 1.0, 0.0, 1.0);  // out of range: refused, no throw
      }
      ssmc.step(ss);
      ssta.step(ss);
      ssub.step(ss);
      msmc.step(ms);
      msta.step(ms);
      msub.step(ms);
      psmc.step(ss);
      psta.step(ss);
      psub.step(ss);
      pm.step(ms);
      simp.step(ss);
      smpc.step(ss);
      msmpc.step(ms);
      sink += ssmc.force() + ssta.force() + ssub.force() + msmc.force() + msta.force() + msub.force() +
              psmc.force() + psta.force() + psub.force() + pm.force() + simp.force() + smpc.force() + msmpc.force();
    }
    n = s.count();
  }
  EXPECT_EQ(n, 0) << "C-level allocations or frees in step()/set_target()";
  EXPECT_EQ(rejected, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// The scheduler in every mode and with both observers, retargeting a running predictive slave
// SMC (the switches are the online setters here), plus the observers, trend, TDPC, two-state and
// continuous adapters on their own and the NC observer's profile setter.
TEST(RtCAlloc, SchedulerSwitchesAndObservers) {
  SKIP_WITHOUT_HOOKS();
  std::vector<ImpedanceScheduler> schedulers;
  std::vector<PredictiveSlaveSmc<8>> slaves;
  for (AdaptationMode m : {AdaptationMode::kFixed, AdaptationMode::kTwoState, AdaptationMode::kContinuous})
    for (AdaptationObserver o : {AdaptationObserver::kSlaveReceived, AdaptationObserver::kNonConservative}) {
      ImpedanceSchedulerConfig c;
      c.mode = m;
      c.observer = o;
      c.two_state.E_bar = 1e-4;  // small thresholds: the synthetic signals switch often
      c.two_state.dwell = 0.02;
      c.continuous.E_dead = 0.0;
      c.continuous.E_span = 1e-3;
      c.contact_force = 2.0;
      c.contact_release_time = 0.05;
      schedulers.emplace_back(c);
      PredictiveSlaveSmcConfig pc;
      pc.delay_steps = 4;
      slaves.emplace_back(pc);
    }
  PassivityObserver po;
  NonConservativePassivityObserver nc;
  TwoSidedPassivityObserver ts;
  EnergyTrend tr;
  Tdpc pc;
  TwoStateImpedance sm;
  ContinuousImpedanceAdaptation ca;
  double f_out = 0.0, sink = 0.0;
  long n = 0;
  {
    rt_alloc::Scope s;
    for (int k = 0; k < kSteps; ++k) {
      const SlaveSignals ss = slave_sig(k);
      for (std::size_t i = 0; i < schedulers.size(); ++i) {
        schedulers[i].step(ss, slaves[i]);
        slaves[i].step(ss);
        sink += slaves[i].force() + schedulers[i].trend();
      }
      po.step(ss.fh_d, ss.xmd_d, ss.fe, ss.xsd);
      nc.step({ss.fh_d, ss.xmd_d, ss.xm_d, ss.fe, ss.xsd, ss.xs - ss.xm_d, ss.xsd - ss.xmd_d});
      if (k % 50 == 0) nc.set_slave_profile(1.0 + 0.001 * k, 20.0 + (k / 50) % 2);
      ts.step(ss.fh_d, ss.xmd_d, 1.0);
      tr.step(po.energy());
      pc.step(-ss.fe, ss.xsd, f_out);
      sm.step(po.trend(), k % 500 < 250);
      ca.step(-po.trend());
      sink += nc.energy_nc() + f_out + sm.profile().ks + ca.rho();
    }
    n = s.count();
  }
  EXPECT_EQ(n, 0) << "C-level allocations or frees in the scheduler or the observers";
  EXPECT_TRUE(std::isfinite(sink));
  // the test must exercise switches, or it proves nothing about them
  int switches = 0;
  for (const auto& sch : schedulers) switches += sch.switches();
  EXPECT_GT(switches, 4);
  EXPECT_GT(schedulers[4].time_in_L(), 0.0);  // continuous moved away from H
}

TEST(RtCAlloc, EstimatorsAndFeedForward) {
  SKIP_WITHOUT_HOOKS();
  std::vector<LevantDifferentiator> levants;
  for (int o = 1; o <= 5; ++o) levants.emplace_back(LevantConfig{o, 10.0, 0.004, 2});
  DirtyDerivative dd({100.0, 0.004});
  SecondOrderDifferentiator sd({50.0, 0.7, 0.004});
  FrictionModel fm;
  fm.positive = {0.0214, 0.1386, 0.1714, 4.0, 0.0183};
  fm.negative = {0.0253, -0.1008, -0.1870, 4.0, 0.0147};
  FrictionCompensator ffm(fm, 0.03, 0.004);
  FrictionCompensator ffl = FrictionCompensator::lugre(fm, 300.0, 0.5, 0.004);
  MomentumObserver<3> mo({});
  Planar arm;
  Eigen::Matrix3d B, C;
  Eigen::Vector3d q, qd, g, tau = Eigen::Vector3d::Zero(), fr = Eigen::Vector3d::Zero();
  double sink = 0.0;
  long n = 0;
  {
    rt_alloc::Scope s;
    for (int k = 0; k < kSteps; ++k) {
      for (auto& l : levants) {
        l.step(sig(k, 0));
        sink += l.estimate(1);
      }
      dd.step(sig(k, 1));
      sd.step(sig(k, 2));
      sink += dd.derivative() + sd.derivative() + friction_torque(fm, sig(k, 0), 0.01 * sig(k, 1)) +
              friction_torque_simplified(fm, 0.01 * sig(k, 2)) + ffm.step(sig(k, 0), 0.01 * sig(k, 3)) +
              ffl.step(sig(k, 0), 0.01 * sig(k, 3));
      q << sig(k, 0), sig(k, 1), sig(k, 2);
      qd << sig(k, 3), sig(k, 4), sig(k, 5);
      arm.inertia(q, B);
      arm.coriolis(q, qd, C);
      arm.gravity(q, g);
      mo.step(B, C, qd, tau, g, fr);
      sink += mo.residual()(1);
    }
    n = s.count();
  }
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// Arms: JointSmc and TaskSmc (pseudo-inverse and QP) with inverse dynamics, their set_target, the
// QP's box/row/weight updates, and a cold-started QP with its largest active set.
TEST(RtCAlloc, MultiDofStepsAndSetters) {
  SKIP_WITHOUT_HOOKS();
  Planar arm;
  JointSmc<3> joint{JointSmcConfig<3>{}};
  JointSmcInput<3> jin;
  TaskSmcConfig<3, 2> tc;
  tc.mode = EquivalentControl::kQp;
  tc.qp.rows = 2;
  tc.null_space_surface = true;
  TaskSmc<3, 2> task_qp(tc, arm);
  tc.mode = EquivalentControl::kPseudoInverse;
  TaskSmc<3, 2> task_pinv(tc, arm);
  TaskSmcInput<3, 2> tin;
  tin.q << 0.2, 0.8, -0.7;
  tin.x_d << 1.5, 1.2;
  JointImpedance<3> jH, jL;
  jL.Bbar.setConstant(0.5);
  jL.gbar.setConstant(5.0);
  TaskImpedance<2> tH, tL;
  tL.Kbar.setConstant(40.0);
  tL.Dbar.setConstant(12.0);
  QpSolver qp(7, 7);
  for (int i = 0; i < 7; ++i) {
    qp.H()(i, i) = 2.0 + i;
    qp.g()(i) = -30.0 * (i + 1);
    qp.ub()(i) = 1.0;
    qp.lb()(i) = -1.0;
    for (int j = 0; j < 7; ++j) qp.A()(j, i) = (i == j ? 1.0 : 0.1 * std::sin(1.0 + i * j));
    qp.ubA()(i) = 0.5;
  }
  Eigen::Vector3d v, tau, tau_ext = Eigen::Vector3d::Zero(), lo = Eigen::Vector3d::Constant(-50.0), hi = -lo;
  const Eigen::RowVector3d row(1, 1, 1);
  int refused = 0;
  double sink = 0.0;
  long n = 0;
  {
    rt_alloc::Scope s;
    for (int k = 0; k < kSteps; ++k) {
      jin.q.setConstant(0.001 * k);
      jin.q_ref.setConstant(0.1 * std::sin(0.01 * k));
      if (k % 100 == 0) {
        const bool low = (k / 100) % 2;
        refused += !joint.set_target(low ? jL : jH) + !task_qp.set_target(low ? tL : tH) +
                   !task_pinv.set_target(low ? tL : tH);
        refused += !task_qp.qp().set_box(lo * (1.0 + 0.001 * k), hi) +
                   !task_qp.qp().set_task_weights(Eigen::Vector2d(1.0, 1.0 + 0.01 * (k % 7)));
      }
      refused += !task_qp.qp().set_row(0, row, 0.1, 0.1) + !task_qp.qp().set_row(1, row, -1.0, 1.0);
      joint.step_torque(jin, arm, tau);
      sink += tau.sum();
      task_qp.step_torque(tin, tau_ext, tau);
      sink += tau.sum();
      task_pinv.step(tin, v);
      checked_inverse_dynamics(arm, tin.q, tin.qd, v, tau_ext, tau);
      tin.qd += 0.001 * v;
      tin.q += 0.001 * tin.qd;
      qp.clear_warm_start();  // cold start, all 7 rows and bounds candidates
      sink += qp.solve().active_count;
    }
    n = s.count();
  }
  EXPECT_EQ(n, 0);
  EXPECT_EQ(refused, 0);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GE(qp.last_result().active_count, 5);  // a large active set was exercised
}
