// Decentralised joint SMC (5.4)-(5.7) on N decoupled double integrators perturbed as in (5.2).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "teletune/control/joint_smc.hpp"

using namespace teletune::control;

namespace {
constexpr int kN = 7;
using Vec = Eigen::Matrix<double, kN, 1>;

JointSmcConfig<kN> thesis_config() {  // section 5.5: Bbar = I7, Cbar = 10 I7, gbar = 25 I7
  JointSmcConfig<kN> c;
  c.Bbar.setOnes();
  c.Cbar.setConstant(10.0);
  c.gbar.setConstant(25.0);
  c.K.setConstant(20.0);
  c.phi = 0.05;  // boundary layer wider than the per-sample step K T Bbar = 0.02, else it chatters
  c.T = 0.001;
  return c;
}

struct Tracking {
  double max_err_vs_ideal = 0.0;
  double max_Sigma = 0.0;
};

// Plant qdd = zeta v + eta (5.2) with a coupled zeta and a state-dependent eta, e.g. the 20 %
// underestimated n of section 5.5 seen through B^-1; the ideal response integrates (5.4).
Tracking run(bool uncertain, double K, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  JointSmcConfig<kN> c = thesis_config();
  c.K.setConstant(K);
  JointSmc<kN> smc(c);
  Eigen::Matrix<double, kN, kN> zeta = Eigen::Matrix<double, kN, kN>::Identity();
  Vec w, ph;
  for (int i = 0; i < kN; ++i) {
    w(i) = 1.0 + std::fabs(N(rng));
    ph(i) = N(rng);
  }
  if (uncertain)
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j) zeta(i, j) += (i == j ? 0.15 : 0.03) * N(rng);
  Vec q = Vec::Zero(), qd = Vec::Zero(), qi = Vec::Zero(), qid = Vec::Zero();
  for (int i = 0; i < kN; ++i) q(i) = qi(i) = 0.1 * N(rng);
  Tracking r;
  JointSmcInput<kN> in;
  Vec v;
  for (int k = 0; k < 5000; ++k) {
    const double t = k * c.T;
    for (int i = 0; i < kN; ++i) {
      in.q_ref(i) = 0.5 * std::sin(w(i) * t + ph(i));
      in.qd_ref(i) = 0.5 * w(i) * std::cos(w(i) * t + ph(i));
      in.qdd_ref(i) = -0.5 * w(i) * w(i) * std::sin(w(i) * t + ph(i));
    }
    if (k == 0) qi = q - in.q_ref, qid = qd - in.qd_ref;  // ideal error state
    in.q = q;
    in.qd = qd;
    EXPECT_EQ(smc.step(in, v), StepStatus::kOk);
    r.max_Sigma = std::max(r.max_Sigma, smc.Sigma().cwiseAbs().maxCoeff());
    Vec eta = Vec::Zero();
    if (uncertain)
      for (int i = 0; i < kN; ++i) eta(i) = -0.2 * (10.0 * qd(i) + 25.0 * std::sin(q(i))) + 0.5 * std::sin(q((i + 1) % kN));
    const Vec qdd = zeta * v + eta;  // held over the sample (ZOH), exact double integrator
    q += c.T * qd + 0.5 * c.T * c.T * qdd;
    qd += c.T * qdd;
    // ideal: Bbar e'' + Cbar e' + gbar e = 0 on e = q - q_ref
    const Vec ea = -(c.Cbar.cwiseProduct(qid) + c.gbar.cwiseProduct(qi)).cwiseQuotient(c.Bbar);
    qi += c.T * qid + 0.5 * c.T * c.T * ea;
    qid += c.T * ea;
    // compare at the next sample
    const double tn = (k + 1) * c.T;
    for (int i = 0; i < kN; ++i) {
      const double e = q(i) - 0.5 * std::sin(w(i) * tn + ph(i));
      r.max_err_vs_ideal = std::max(r.max_err_vs_ideal, std::fabs(e - qi(i)));
    }
  }
  return r;
}
}  // namespace

TEST(JointSmc, ConfigValidation) {
  EXPECT_NO_THROW(JointSmc<kN>{thesis_config()});
  auto c = thesis_config();
  c.Bbar(3) = 0.0;
  EXPECT_THROW(JointSmc<kN>{c}, std::invalid_argument);
  c = thesis_config();
  c.K(0) = -1.0;
  EXPECT_THROW(JointSmc<kN>{c}, std::invalid_argument);
}

TEST(JointSmc, EquivalentControlFormula) {
  std::mt19937 rng(2);
  std::normal_distribution<double> N(0.0, 1.0);
  JointSmcConfig<3> c;
  c.Bbar << 1.0, 2.0, 0.5;
  c.Cbar << 3.0, 4.0, 5.0;
  c.gbar << 10.0, 20.0, 30.0;
  c.k = 0.8;
  c.K.setZero();
  JointSmc<3> smc(c);
  for (int trial = 0; trial < 100; ++trial) {
    JointSmcInput<3> in;
    for (int i = 0; i < 3; ++i) {
      in.q(i) = N(rng);
      in.qd(i) = N(rng);
      in.q_ref(i) = N(rng);
      in.qd_ref(i) = N(rng);
      in.qdd_ref(i) = N(rng);
      in.tau_ext(i) = N(rng);
    }
    Eigen::Vector3d v;
    ASSERT_EQ(smc.step(in, v), StepStatus::kOk);
    // (5.7) with Bbar^-1 as a matrix
    const Eigen::Matrix3d Bi = c.Bbar.asDiagonal().inverse();
    const Eigen::Vector3d qt = in.q - c.k * in.q_ref, qtd = in.qd - c.k * in.qd_ref;
    const Eigen::Vector3d ref = -Bi * c.Cbar.asDiagonal() * qtd - Bi * c.gbar.asDiagonal() * qt - Bi * in.tau_ext + c.k * in.qdd_ref;
    EXPECT_LT((v - ref).norm(), 1e-12 * (1 + ref.norm()));
  }
}

TEST(JointSmc, NominalFollowsImpedanceWithoutReaching) {
  for (unsigned seed = 0; seed < 5; ++seed) {
    const Tracking r = run(false, 20.0, seed);
    EXPECT_LT(r.max_err_vs_ideal, 1e-3) << seed;
    EXPECT_LT(r.max_Sigma, 1e-3) << seed;  // ISMC: on the surface from t0
  }
}

TEST(JointSmc, RejectsCoupledUncertainty) {
  for (unsigned seed = 0; seed < 5; ++seed) {
    const Tracking without = run(true, 0.0, seed);
    const Tracking with = run(true, 20.0, seed);
    std::printf("[joint_smc] seed %u: max |e - e_ideal| without SMC %.4f rad, with %.5f rad\n", seed,
                without.max_err_vs_ideal, with.max_err_vs_ideal);
    EXPECT_GT(without.max_err_vs_ideal, 0.02) << seed;
    EXPECT_LT(with.max_err_vs_ideal, 0.1 * without.max_err_vs_ideal) << seed;
    EXPECT_LT(with.max_err_vs_ideal, 5e-3) << seed;
  }
}

TEST(JointSmc, IntegralClampAndNonFinite) {
  JointSmcConfig<2> c;
  c.integral_limit = 0.01;
  JointSmc<2> smc(c);
  JointSmcInput<2> in;
  in.q << 1.0, 0.0;  // large constant error: the integral of gbar q~ hits the clamp
  Eigen::Vector2d v;
  StepStatus s = StepStatus::kOk;
  for (int k = 0; k < 10; ++k) s = smc.step(in, v);
  EXPECT_EQ(s, StepStatus::kSaturated);
  const Eigen::Vector2d sig = smc.sigma();
  in.qd(1) = std::nan("");
  EXPECT_EQ(smc.step(in, v), StepStatus::kNonFiniteInput);
  EXPECT_EQ(v.norm(), 0.0);
  EXPECT_EQ((smc.sigma() - sig).norm(), 0.0);
}
