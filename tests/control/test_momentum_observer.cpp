// Momentum-based external torque observer (6.1)-(6.7), 1-DOF and a 2-link planar arm.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "teletune/control/momentum_observer.hpp"

namespace tc = teletune::control;

namespace {
// Discrete (6.6) with forward Euler: the reference the residual must reproduce.
double filtered(double r, double k, double T, double tau_ext) { return r + k * T * (tau_ext - r); }

// 2-link planar arm (Siciliano et al., Robotics, 7.3.2 form): M, C with M' - 2C skew-symmetric.
struct Arm {
  double a1 = 2.5, a2 = 0.6, a3 = 0.5, g1 = 12.0, g2 = 4.0;
  Eigen::Matrix2d M(const Eigen::Vector2d& q) const {
    const double c2 = std::cos(q(1));
    Eigen::Matrix2d m;
    m << a1 + 2 * a2 * c2, a3 + a2 * c2, a3 + a2 * c2, a3;
    return m;
  }
  Eigen::Matrix2d C(const Eigen::Vector2d& q, const Eigen::Vector2d& qd) const {
    const double s2 = std::sin(q(1));
    Eigen::Matrix2d c;
    c << -a2 * s2 * qd(1), -a2 * s2 * (qd(0) + qd(1)), a2 * s2 * qd(0), 0.0;
    return c;
  }
  Eigen::Vector2d g(const Eigen::Vector2d& q) const {
    return {g1 * std::cos(q(0)) + g2 * std::cos(q(0) + q(1)), g2 * std::cos(q(0) + q(1))};
  }
  Eigen::Vector2d fric(const Eigen::Vector2d& qd) const { return 0.3 * qd; }
  Eigen::Vector2d acc(const Eigen::Vector2d& q, const Eigen::Vector2d& qd,
                      const Eigen::Vector2d& tau) const {
    return M(q).ldlt().solve(tau - C(q, qd) * qd - fric(qd) - g(q));
  }
};
}  // namespace

TEST(MomentumObserver, ConfigValidation) {
  tc::MomentumObserverConfig<2> c;
  c.gains << 10, -1;
  try {
    tc::MomentumObserver<2> o(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gains"), std::string::npos);
  }
  c.gains << 10, 600;  // 600 * 0.004 = 2.4 > 2
  EXPECT_THROW(tc::MomentumObserver<2>{c}, std::invalid_argument);
  EXPECT_NO_THROW(tc::MomentumObserver1Dof({}));
}

// 1-DOF mass m = 2 with viscous friction 0.5 moving under tau = sin t, external step of 1.5 N m
// at 1 s: the residual follows the first-order response (6.6) and settles to tau_ext.
TEST(MomentumObserver, OneDofTracksExternalTorque) {
  const double m = 2.0, bv = 0.5, T = 0.001, k = 40.0;
  tc::MomentumObserver1Dof obs({k, T});
  double qd = 0.3, r_ref = 0, worst = 0;
  for (int i = 0; i < 5000; ++i) {
    const double t = i * T, tau = std::sin(t), text = t >= 1.0 ? 1.5 : 0.0;
    ASSERT_EQ(obs.step(m, 0.0, qd, tau, 0.0, bv * qd), tc::StepStatus::kOk);
    worst = std::max(worst, std::fabs(obs.residual() - r_ref));
    // plant: exact for a constant input over T (first order in qd)
    const double a = (tau + text - bv * qd) / m;
    const double qd_new = qd + a * T;  // fine enough with T = 1 ms vs time constant m/bv = 4 s
    qd = qd_new;  // (q does not enter the 1-DOF observer: no gravity, no configuration-dependent M)
    r_ref = filtered(r_ref, k, T, text);
  }
  EXPECT_NEAR(obs.residual(), 1.5, 1e-3);
  EXPECT_LT(worst, 0.02);  // vs 1.5 N m step
  std::printf("1-DOF: max |r - filtered tau_ext| %.2e\n", worst);
}

// 2-link arm in motion (tau = g(q) + PD to a moving target), external torque steps on both
// joints: r -> tau_ext with the per-joint time constants 1/k_i, and C^T q' is needed (with C q'
// instead of C^T q' the residual is biased while the arm moves).
TEST(MomentumObserver, TwoLinkArmTracksExternalTorques) {
  Arm arm;
  const double T = 0.001;
  tc::MomentumObserverConfig<2> c;
  c.gains << 30.0, 60.0;
  c.dt = T;
  tc::MomentumObserver<2> obs(c), wrong(c);  // `wrong` is fed C^T, so it integrates C q'
  double worst_wrong = 0;
  Eigen::Vector2d q(0.3, -0.5), qd(0.0, 0.0), r_ref = Eigen::Vector2d::Zero();
  double worst = 0, text_norm = 0;
  for (int i = 0; i < 6000; ++i) {
    const double t = i * T;
    const Eigen::Vector2d target(0.3 + 0.8 * std::sin(1.5 * t), -0.5 + 0.6 * std::cos(2.0 * t));
    const Eigen::Vector2d tau = arm.g(q) + 40.0 * (target - q) - 8.0 * qd;
    const Eigen::Vector2d text = t >= 2.0 ? Eigen::Vector2d(2.0, -1.0) : Eigen::Vector2d::Zero();
    ASSERT_EQ(obs.step(arm.M(q), arm.C(q, qd), qd, tau, arm.g(q), arm.fric(qd)),
              tc::StepStatus::kOk);
    wrong.step(arm.M(q), arm.C(q, qd).transpose(), qd, tau, arm.g(q), arm.fric(qd));
    worst = std::max(worst, (obs.residual() - r_ref).cwiseAbs().maxCoeff());
    worst_wrong = std::max(worst_wrong, (wrong.residual() - r_ref).cwiseAbs().maxCoeff());
    text_norm = std::max(text_norm, text.cwiseAbs().maxCoeff());
    // RK4 of the arm with tau, tau_ext held over T
    auto f = [&](const Eigen::Vector2d& qq, const Eigen::Vector2d& vv) {
      return arm.acc(qq, vv, tau + text);
    };
    const Eigen::Vector2d k1q = qd, k1v = f(q, qd);
    const Eigen::Vector2d k2q = qd + 0.5 * T * k1v, k2v = f(q + 0.5 * T * k1q, qd + 0.5 * T * k1v);
    const Eigen::Vector2d k3q = qd + 0.5 * T * k2v, k3v = f(q + 0.5 * T * k2q, qd + 0.5 * T * k2v);
    const Eigen::Vector2d k4q = qd + T * k3v, k4v = f(q + T * k3q, qd + T * k3v);
    q += T / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    qd += T / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    for (int j = 0; j < 2; ++j) r_ref(j) = filtered(r_ref(j), c.gains(j), T, text(j));
  }
  EXPECT_NEAR(obs.residual()(0), 2.0, 0.02);
  EXPECT_NEAR(obs.residual()(1), -1.0, 0.02);
  EXPECT_LT(worst, 0.02 * text_norm);
  EXPECT_GT(worst_wrong, 5 * worst);
  std::printf("2-link: max |r - filtered tau_ext| %.2e (tau_ext 2, -1); with C q' instead of "
              "C^T q': %.2e\n", worst, worst_wrong);
}

TEST(MomentumObserver, NonFiniteInputZeroOutputStateUntouched) {
  tc::MomentumObserver1Dof a({20.0, 0.004}), b({20.0, 0.004});
  for (int i = 0; i < 10; ++i) {
    a.step(1.0, 0.0, 0.1 * i, 1.0);
    b.step(1.0, 0.0, 0.1 * i, 1.0);
  }
  EXPECT_EQ(a.step(NAN, 0.0, 1.0, 1.0), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(a.residual(), 0.0);
  a.step(1.0, 0.0, 1.0, 1.0);
  b.step(1.0, 0.0, 1.0, 1.0);
  EXPECT_EQ(a.residual(), b.residual());
}
