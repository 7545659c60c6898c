// NaN contract (common.hpp) by injection: every input field of every 1-DOF controller gets NaN,
// +inf and -inf, and an overflowing finite value; the arms' controllers also get a poisoned robot
// model (NaN inertia, gravity, Jacobian). The command returned must be finite and the defined safe
// one (0 N for the 1-DOF devices; the model's gravity, or 0 where that is not finite, for arms),
// with a fault status, and the controller must resume as if the bad samples had not been there
// (the predictive controller: with its delay line holding what the actuator really received).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include "planar3.hpp"
#include "teletune/control/joint_smc.hpp"
#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"
#include "teletune/control/passivity_observer.hpp"
#include "teletune/control/predictive_smc.hpp"
#include "teletune/control/smc.hpp"
#include "teletune/control/smpc.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/control/task_smc.hpp"

using namespace teletune::control;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
const double kBad[] = {kNaN, kInf, -kInf};

SlaveSignals slave_sig(int k) {
  const double t = 0.004 * k;
  return {0.01 * std::sin(t), 0.01 * std::cos(t), 0.012 * std::sin(0.9 * t), 0.0108 * std::cos(0.9 * t),
          1.0 + 0.2 * std::sin(2 * t), 0.5 + 0.5 * std::sin(3 * t), 0.4 * std::sin(3 * t - 0.1)};
}
MasterSignals master_sig(int k) {
  const double t = 0.004 * k;
  return {0.01 * std::sin(t), 0.01 * std::cos(t), 1.0 + 0.2 * std::sin(2 * t), 0.3 * std::sin(3 * t)};
}
constexpr int kSlaveFields = 7, kMasterFields = 4;
double& field(SlaveSignals& s, int i) {
  double* f[] = {&s.xs, &s.xsd, &s.xm_d, &s.xmd_d, &s.fh_d, &s.fe, &s.fe_dd};
  return *f[i];
}
double& field(MasterSignals& s, int i) {
  double* f[] = {&s.x, &s.xd, &s.fh, &s.fe_d};
  return *f[i];
}

template <class Sig>
Sig good(int k) {
  if constexpr (std::is_same_v<Sig, SlaveSignals>) return slave_sig(k);
  else return master_sig(k);
}
template <class Sig>
constexpr int fields() {
  return std::is_same_v<Sig, SlaveSignals> ? kSlaveFields : kMasterFields;
}

// Plain controller: every bad value in every field -> 0 N, kNonFiniteInput; then identical to a
// twin that never saw the bad samples. Also an overflowing finite input (1e308).
template <class Ctl>
void check_plain(const typename Ctl::Config& c, const char* name) {
  using Sig = typename Ctl::Signals;
  Ctl a(c), twin(c);
  for (int k = 0; k < 200; ++k) {
    a.step(good<Sig>(k));
    twin.step(good<Sig>(k));
  }
  for (double bad : kBad)
    for (int f = 0; f < fields<Sig>(); ++f) {
      Sig s = good<Sig>(200);
      field(s, f) = bad;
      EXPECT_EQ(a.step(s), StepStatus::kNonFiniteInput) << name << " field " << f;
      EXPECT_EQ(a.force(), 0.0) << name;
    }
  Sig huge = good<Sig>(200);
  field(huge, 0) = 1e308;
  field(huge, 1) = -1e308;
  EXPECT_EQ(a.step(huge), StepStatus::kNonFiniteInput) << name << ": overflow";
  EXPECT_EQ(a.force(), 0.0) << name;
  for (int k = 200; k < 260; ++k) {
    a.step(good<Sig>(k));
    twin.step(good<Sig>(k));
    ASSERT_EQ(a.force(), twin.force()) << name << " did not resume at " << k;
  }
}
}  // namespace

TEST(NanContract, EveryPlainSlidingController) {
  check_plain<MasterSmc>({}, "MasterSmc");
  check_plain<SlaveSmc>({}, "SlaveSmc");
  check_plain<MasterSta>({}, "MasterSta");
  check_plain<SlaveSta>({}, "SlaveSta");
  check_plain<MasterSuboptimal>({}, "MasterSuboptimal");
  check_plain<SlaveSuboptimal>({}, "SlaveSuboptimal");
}

// Predictive: 0 N and kNonFiniteInput; the delay line advances with v_safe = -f(v = 0)/m_hat at the
// last valid sample (what a 0 N command means in acceleration terms), never NaN; after D valid
// samples it holds only the law's commands again. Checked against an explicit delay line of the
// commands sent, for every law.
template <class Law>
void check_predictive(const char* name) {
  constexpr int D = 4;
  PredictiveSlidingConfig<SlaveDevice, Law> c;
  c.base.device.estimate = {1.2, 2.6};
  c.delay_steps = D;
  PredictiveSlidingController<SlaveDevice, Law, 8> p(c);
  std::vector<double> line;  // v-equivalent of every command sent, oldest first
  SlaveSignals last{};
  int k = 0;
  auto sent = [&](const SlaveSignals& s, StepStatus st) {
    if (st == StepStatus::kNonFiniteInput) {
      EXPECT_EQ(p.force(), 0.0) << name;
      line.push_back(-(c.base.device.estimate.b_hat * last.xsd + last.fe) / c.base.device.estimate.m_hat);
    } else {
      line.push_back(p.v());
      last = s;
    }
  };
  for (; k < 100; ++k) sent(slave_sig(k), p.step(slave_sig(k)));
  for (double bad : kBad)
    for (int f = 0; f < kSlaveFields; ++f) {
      SlaveSignals s = slave_sig(k++);
      field(s, f) = bad;
      const StepStatus st = p.step(s);
      EXPECT_EQ(st, StepStatus::kNonFiniteInput) << name << " field " << f;
      sent(s, st);
      for (int j = 0; j < D; ++j) {
        ASSERT_TRUE(std::isfinite(p.past_command(j))) << name << ": NaN stored in the delay line";
        ASSERT_NEAR(p.past_command(j), line[line.size() - D + j], 1e-15) << name;
      }
      EXPECT_TRUE(std::isfinite(p.sigma_hat()));
    }
  for (int r = 0; r < 3 * D; ++r, ++k) {
    const StepStatus st = p.step(slave_sig(k));
    EXPECT_NE(st, StepStatus::kNonFiniteInput) << name;
    sent(slave_sig(k), st);
    for (int j = 0; j < D; ++j) ASSERT_NEAR(p.past_command(j), line[line.size() - D + j], 1e-15) << name;
    EXPECT_TRUE(std::isfinite(p.force())) << name;
  }
}

TEST(NanContract, PredictiveDelayLineStaysConsistent) {
  check_predictive<FirstOrderSwitching>("predictive first-order");
  check_predictive<SuperTwisting>("predictive STA");
  check_predictive<Suboptimal>("predictive suboptimal");
  // before any valid sample, v_safe is 0
  PredictiveSlaveSmcConfig c;
  c.delay_steps = 3;
  PredictiveSlaveSmc<4> p(c);
  SlaveSignals s = slave_sig(0);
  s.fe = kNaN;
  p.step(s);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(p.past_command(j), 0.0);
}

TEST(NanContract, SmpcAndItsDeviceController) {
  Smpc a{SmpcConfig{}}, twin{SmpcConfig{}};
  SmpcOutput o, ot;
  for (int k = 0; k < 100; ++k) {
    a.step({0.01 * k, 0.1, 0.0, 0.5}, o);
    twin.step({0.01 * k, 0.1, 0.0, 0.5}, ot);
  }
  for (double bad : kBad)
    for (int f = 0; f < 4; ++f) {
      SmpcInput in{0.1, 0.1, 0.0, 0.5};
      double* p[] = {&in.e, &in.de, &in.a_ref, &in.f};
      *p[f] = bad;
      EXPECT_EQ(a.step(in, o), StepStatus::kNonFiniteInput);
      EXPECT_EQ(o.v, 0.0);
    }
  EXPECT_EQ(a.step({1e308, 1e308, 0.0, -1e308}, o), StepStatus::kNonFiniteInput);  // overflow
  EXPECT_EQ(o.v, 0.0);
  a.step({1.0, 0.1, 0.0, 0.5}, o);
  twin.step({1.0, 0.1, 0.0, 0.5}, ot);
  EXPECT_EQ(o.v, ot.v);  // state untouched by the bad samples

  SlaveSmpc s{SmpcControllerConfig<SlaveDevice>{}};
  MasterSmpc m{SmpcControllerConfig<MasterDevice>{}};
  for (int k = 0; k < 50; ++k) {
    s.step(slave_sig(k));
    m.step(master_sig(k));
  }
  for (double bad : kBad) {
    for (int f = 0; f < kSlaveFields; ++f) {
      SlaveSignals x = slave_sig(50);
      field(x, f) = bad;
      EXPECT_EQ(s.step(x), StepStatus::kNonFiniteInput);
      EXPECT_EQ(s.force(), 0.0);
    }
    for (int f = 0; f < kMasterFields; ++f) {
      MasterSignals x = master_sig(50);
      field(x, f) = bad;
      EXPECT_EQ(m.step(x), StepStatus::kNonFiniteInput);
      EXPECT_EQ(m.force(), 0.0);
    }
  }
  EXPECT_NE(s.step(slave_sig(51)), StepStatus::kNonFiniteInput);
  EXPECT_TRUE(std::isfinite(s.force()));
}

TEST(NanContract, ObserversDifferentiatorsKeepTheirState) {
  for (double bad : kBad) {
    PassivityObserver po;
    po.step(1.0, 1.0, 0.0, 0.0);
    EXPECT_EQ(po.step(1.0, bad, 0.0, 0.0), StepStatus::kNonFiniteInput);
    EXPECT_NEAR(po.energy(), 0.004, 1e-15);
    NonConservativePassivityObserver nc;
    nc.step({1.0, 1.0, 0.1, 0.0, 0.0, 0.0, 0.0});
    const double E = nc.energy_nc();
    EXPECT_EQ(nc.step({1.0, 1.0, bad, 0.0, 0.0, 0.0, 0.0}), StepStatus::kNonFiniteInput);
    EXPECT_EQ(nc.energy_nc(), E);
    EXPECT_FALSE(nc.set_slave_profile(bad, 1.0));
    EXPECT_FALSE(nc.set_slave_profile(1.0, -1.0));
    EXPECT_EQ(nc.config().mbar_s, 1.0);
    LevantDifferentiator l({2, 1.0, 0.004, 1});
    l.step(1.0);
    const double z1 = l.estimate(1);
    EXPECT_EQ(l.step(bad), StepStatus::kNonFiniteInput);
    EXPECT_EQ(l.estimate(1), z1);
    DirtyDerivative d({});
    d.step(0.5);
    EXPECT_EQ(d.step(bad), StepStatus::kNonFiniteInput);
    EXPECT_TRUE(std::isfinite(d.derivative()));
  }
}

// ---- arms: poisoned models ----
namespace {
class Poisonable : public teletune::test::Planar3Kinematics {
 public:
  bool nan_inertia = false, nan_gravity1 = false, nan_jacobian = false, nan_fk = false, nan_coriolis = false;
  void inertia(const JointVector& q, JointMatrix& B) const noexcept override {
    B.setIdentity();
    B(0, 1) = B(1, 0) = 0.3 * std::cos(q(1));
    if (nan_inertia) B(2, 2) = kNaN;
  }
  void coriolis(const JointVector&, const JointVector& qd, JointMatrix& C) const noexcept override {
    C.setZero();
    C(0, 1) = 0.1 * qd(1);
    if (nan_coriolis) C(1, 1) = kInf;
  }
  void gravity(const JointVector& q, JointVector& g) const noexcept override {
    g << 9.81 * std::cos(q(0)), 4.0 * std::cos(q(0) + q(1)), 1.5;
    if (nan_gravity1) g(1) = kNaN;
  }
  void forward_kinematics(const JointVector& q, TaskVector& x) const noexcept override {
    Planar3Kinematics::forward_kinematics(q, x);
    if (nan_fk) x(0) = kNaN;
  }
  void jacobian(const JointVector& q, Jacobian& J) const noexcept override {
    Planar3Kinematics::jacobian(q, J);
    if (nan_jacobian) J(1, 2) = kNaN;
  }
  /// g(q) of the unpoisoned model: the safe torque expected.
  static Eigen::Vector3d g_at(const Eigen::Vector3d& q) {
    Eigen::Vector3d g;
    Poisonable().gravity(q, g);
    return g;
  }
};
JointSmcInput<3> joint_in(int k) {
  JointSmcInput<3> in;
  in.q << 0.2 + 0.01 * k, 0.8, -0.7;
  in.qd << 0.1, -0.1, 0.05;
  in.q_ref << 0.25, 0.7, -0.6;
  return in;
}
}  // namespace

TEST(NanContract, JointSmcTorqueWithPoisonedModelIsGravityOrZero) {
  Poisonable arm;
  JointSmc<3> a{JointSmcConfig<3>{}}, twin{JointSmcConfig<3>{}};
  Eigen::Vector3d tau, tau_t;
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(a.step_torque(joint_in(k), arm, tau), StepStatus::kOk);
    twin.step_torque(joint_in(k), arm, tau_t);
  }
  const JointSmcInput<3> in = joint_in(50);
  const Eigen::Vector3d g = arm.g_at(in.q);
  arm.nan_inertia = true;
  EXPECT_EQ(a.step_torque(in, arm, tau), StepStatus::kModelFault);
  EXPECT_NEAR((tau - g).norm(), 0.0, 1e-15);  // gravity alone
  arm.nan_coriolis = true;
  arm.nan_gravity1 = true;
  EXPECT_EQ(a.step_torque(in, arm, tau), StepStatus::kModelFault);
  EXPECT_EQ(tau(0), g(0));
  EXPECT_EQ(tau(1), 0.0);  // non-finite gravity entry: 0
  EXPECT_EQ(tau(2), g(2));
  arm.nan_inertia = arm.nan_coriolis = arm.nan_gravity1 = false;
  for (double bad : kBad) {
    JointSmcInput<3> b = in;
    b.tau_ext(1) = bad;
    EXPECT_EQ(a.step_torque(b, arm, tau), StepStatus::kNonFiniteInput);
    EXPECT_NEAR((tau - g).norm(), 0.0, 1e-15);
    b = in;
    b.q(0) = bad;  // no configuration: no gravity either
    EXPECT_EQ(a.step_torque(b, arm, tau), StepStatus::kNonFiniteInput);
    EXPECT_EQ(tau.norm(), 0.0);
  }
  // overflow of the law from finite input
  JointSmcInput<3> huge = in;
  huge.qdd_ref.setConstant(1e308);
  huge.q_ref(0) = -1e308;
  EXPECT_TRUE(is_fault(a.step_torque(huge, arm, tau)));
  EXPECT_TRUE(tau.allFinite());
  // resumes exactly as the twin that never saw the faults
  ASSERT_EQ(a.step_torque(in, arm, tau), StepStatus::kOk);
  twin.step_torque(in, arm, tau_t);
  EXPECT_EQ((tau - tau_t).norm(), 0.0);
}

TEST(NanContract, TaskSmcWithPoisonedModel) {
  for (EquivalentControl mode : {EquivalentControl::kPseudoInverse, EquivalentControl::kQp}) {
    Poisonable arm;
    TaskSmcConfig<3, 2> c;
    c.mode = mode;
    c.null_space_surface = true;
    TaskSmc<3, 2> a(c, arm), twin(c, arm);
    TaskSmcInput<3, 2> in;
    in.q << 0.2, 0.8, -0.7;
    in.qd << 0.1, 0.0, -0.1;
    in.x_d << 1.5, 1.2;
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    Eigen::Vector3d tau, tau_t, v;
    for (int k = 0; k < 30; ++k) {
      ASSERT_FALSE(is_fault(a.step_torque(in, zero, tau)));
      twin.step_torque(in, zero, tau_t);
    }
    const Eigen::Vector3d g = arm.g_at(in.q);
    arm.nan_jacobian = true;
    EXPECT_EQ(a.step(in, v), StepStatus::kModelFault);
    EXPECT_EQ(v.norm(), 0.0);
    EXPECT_EQ(a.step_torque(in, zero, tau), StepStatus::kModelFault);
    EXPECT_NEAR((tau - g).norm(), 0.0, 1e-15);
    arm.nan_jacobian = false;
    arm.nan_fk = true;
    EXPECT_EQ(a.step_torque(in, zero, tau), StepStatus::kModelFault);
    EXPECT_NEAR((tau - g).norm(), 0.0, 1e-15);
    arm.nan_fk = false;
    arm.nan_inertia = true;
    arm.nan_gravity1 = true;
    EXPECT_EQ(a.step_torque(in, zero, tau), StepStatus::kModelFault);
    EXPECT_EQ(tau(1), 0.0);
    EXPECT_EQ(tau(0), g(0));
    arm.nan_inertia = arm.nan_gravity1 = false;
    for (double bad : kBad) {
      TaskSmcInput<3, 2> b = in;
      b.xdd_d(0) = bad;
      EXPECT_EQ(a.step_torque(b, zero, tau), StepStatus::kNonFiniteInput);
      EXPECT_NEAR((tau - g).norm(), 0.0, 1e-15);
    }
    ASSERT_FALSE(is_fault(a.step_torque(in, zero, tau)));
    twin.step_torque(in, zero, tau_t);
    EXPECT_NEAR((tau - tau_t).norm(), 0.0, 1e-12) << "state touched by the faults";
  }
}

TEST(NanContract, CheckedInverseDynamics) {
  Poisonable arm;
  Eigen::Vector3d q(0.1, 0.2, 0.3), qd(0.0, 0.1, 0.0), v(1.0, -1.0, 0.5), z = Eigen::Vector3d::Zero(), tau;
  ASSERT_EQ(checked_inverse_dynamics(arm, q, qd, v, z, tau), StepStatus::kOk);
  Eigen::Vector3d ref;
  inverse_dynamics(arm, q, qd, v, z, ref);
  EXPECT_NEAR((tau - ref).norm(), 0.0, 1e-14);
  v(2) = kNaN;
  EXPECT_EQ(checked_inverse_dynamics(arm, q, qd, v, z, tau), StepStatus::kNonFiniteInput);
  EXPECT_NEAR((tau - arm.g_at(q)).norm(), 0.0, 1e-15);
  v(2) = 0.5;
  arm.nan_coriolis = true;
  EXPECT_EQ(checked_inverse_dynamics(arm, q, qd, v, z, tau), StepStatus::kModelFault);
  EXPECT_TRUE(tau.allFinite());
}
