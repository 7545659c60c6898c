// Friction identification (appendix B): recovery of Table B.1 from synthetic logs, standard
// deviations, identifiability diagnostics, smoothing (B.7) and the simplified model (6.13).
// Tolerances: noise-free 1e-4 relative on every parameter; noise 0.005 N m: 3 %; over 50 seeds
// |error| <= 2 std for >= 90 % of the parameters; initial guess alone within 20 %.
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Dense>

#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/synth_friction.hpp"

using namespace teletune;
using namespace teletune::ident;

namespace {

FrictionData to_data(const SynthFrictionLog& L, double inertia) {
  FrictionData d;
  d.q = L.q;
  d.qd = L.qd;
  d.tau_f = friction_from_log(L.tau, L.qdd, inertia);
  return d;
}

struct Logs {
  FrictionData torque, sweep;
};

Logs make_logs(double noise, std::uint64_t seed, double duration = 0, double dt = 0.004) {
  SynthJoint j;
  SynthFrictionOptions o;
  o.duration = duration;
  o.dt = dt;
  o.noise_tau = noise;
  o.seed = seed;
  Logs l;
  l.torque = to_data(synth_friction_log(j, o), j.inertia);
  o.experiment = SynthExperiment::kSweep;
  l.sweep = to_data(synth_friction_log(j, o), j.inertia);
  return l;
}

double rel_err(double est, double truth) { return std::abs(est - truth) / std::abs(truth); }

}  // namespace

TEST(FrictionFit, OptionsDefaultsAreValid) {
  EXPECT_EQ(FrictionFitOptions{}.validate(), "");
  FrictionFitOptions o;
  EXPECT_DOUBLE_EQ(o.qd_threshold, 0.005);         // Table B.1
  EXPECT_DOUBLE_EQ(o.qd_threshold_simple, 0.001);  // 6.3.2
  EXPECT_DOUBLE_EQ(o.q_o, 0.0);
  o.min_speed = -1;
  EXPECT_NE(o.validate(), "");
  EXPECT_EQ(SynthFrictionOptions{}.validate(), "");
}

TEST(FrictionFit, ModelMatchesB4AndSmoothingB7) {
  const auto m = table_b1_model();
  // (B.4) by hand at qd = 0.3 rad/s, q = 0.5 rad.
  const double qd = 0.3, q = 0.5;
  const double hand = 0.1386 + (0.1714 - 0.1386) * std::exp(-4 * 0.3) + 0.0214 * 0.3 + 0.0183 * 0.5;
  EXPECT_NEAR(stribeck_spring_torque(m, q, qd), hand, 1e-15);
  EXPECT_NEAR(control::friction_torque(m, q, qd), hand, 1e-15);
  const double hand_n = -0.1008 + (-0.1870 + 0.1008) * std::exp(-4 * 0.3) - 0.0253 * 0.3 + 0.0147 * 0.5;
  EXPECT_NEAR(stribeck_spring_torque(m, q, -qd), hand_n, 1e-15);
  // (B.7): continuous at +-qd_th and linear inside.
  const double th = m.qd_threshold;
  const double tp = stribeck_spring_torque(m, q, th), tn = stribeck_spring_torque(m, q, -th);
  EXPECT_NEAR(control::friction_torque(m, q, th * (1 - 1e-12)), tp, 1e-9);
  EXPECT_NEAR(control::friction_torque(m, q, -th * (1 - 1e-12)), tn, 1e-9);
  EXPECT_NEAR(control::friction_torque(m, q, 0.0), 0.5 * (tp + tn), 1e-15);
  EXPECT_NEAR(control::friction_torque(m, q, 0.5 * th), 0.75 * tp + 0.25 * tn, 1e-12);
}

TEST(FrictionFit, AnalyticJacobianMatchesFiniteDifferences) {
  // Seeded random sides and samples; central differences with step 1e-6 (relative).
  std::uint64_t x = 12345;
  auto uni = [&] {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(x >> 11) * 0x1.0p-53;
  };
  for (int trial = 0; trial < 200; ++trial) {
    const double sg = trial % 2 ? 1.0 : -1.0;
    control::FrictionSide s{0.05 * uni(), sg * 0.2 * uni(), sg * 0.3 * uni(), 0.5 + 8 * uni(), 0.04 * (uni() - 0.5)};
    const double q_o = uni() - 0.5, q = 6 * (uni() - 0.5), qd = sg * 3 * uni();
    std::array<double, 6> g{};
    friction_branch_gradient(s, q_o, q, qd, g);
    double* fields[5] = {&s.kappa, &s.tau_c, &s.tau_s, &s.alpha, &s.eta};
    for (int k = 0; k < 6; ++k) {
      std::array<double, 6> dummy{};
      double* f = k < 5 ? fields[k] : nullptr;
      double qo_p = q_o, qo_m = q_o;
      const double v0 = k < 5 ? *f : q_o, h = 1e-6 * std::max(1.0, std::abs(v0));
      if (f) *f = v0 + h; else qo_p = q_o + h;
      const double fp = friction_branch_gradient(s, qo_p, q, qd, dummy);
      if (f) *f = v0 - h; else qo_m = q_o - h;
      const double fm = friction_branch_gradient(s, qo_m, q, qd, dummy);
      if (f) *f = v0;
      EXPECT_NEAR(g[static_cast<std::size_t>(k)], (fp - fm) / (2 * h), 1e-7) << "trial " << trial << " k " << k;
    }
  }
}

TEST(FrictionFit, NoiseFreeRecoveryTo1e4) {
  const Logs l = make_logs(0.0, 1);
  const auto truth = to_params(table_b1_model());
  FrictionFitResult r = fit_friction(l.torque, &l.sweep);
  EXPECT_EQ(r.status, FitStatus::kConverged) << r.message;
  for (int k = 0; k < 2 * 5; ++k) {
    std::printf("%-7s truth %9.5f fit %12.8f rel.err %.2e std %.2e %s\n", param_name(k), truth[k],
                r.params[k].value, rel_err(r.params[k].value, truth[k]), r.params[k].std,
                to_string(r.params[k].status));
    EXPECT_LT(rel_err(r.params[k].value, truth[k]), 1e-4) << param_name(k);
    EXPECT_EQ(r.params[k].status, Identifiability::kIdentified) << param_name(k) << ": " << r.params[k].reason;
  }
  EXPECT_EQ(r.params[kQo].status, Identifiability::kFixed);
  EXPECT_LT(r.rms_residual, 1e-6);
}

TEST(FrictionFit, NoiseFreeTorqueLogAloneRecoversEta) {
  // The two-component torque excitation separates eta without the sweep log.
  const Logs l = make_logs(0.0, 1);
  const auto truth = to_params(table_b1_model());
  FrictionFitResult r = fit_friction(l.torque, nullptr);
  for (int k = 0; k < 10; ++k) EXPECT_LT(rel_err(r.params[k].value, truth[k]), 1e-4) << param_name(k);
}

TEST(FrictionFit, InitialGuessWithin20Percent) {
  for (double noise : {0.0, 0.005}) {
    const Logs l = make_logs(noise, 3);
    const auto truth = to_params(table_b1_model());
    for (const FrictionData* el : {static_cast<const FrictionData*>(&l.sweep), static_cast<const FrictionData*>(nullptr)}) {
      const auto g = to_params(initial_friction_guess(l.torque, el));
      for (int k = 0; k < 10; ++k) {
        std::printf("noise %.3f %s %-7s truth %9.5f guess %9.5f rel.err %.3f\n", noise,
                    el ? "sweep" : "alone", param_name(k), truth[k], g[k], rel_err(g[k], truth[k]));
        EXPECT_LT(rel_err(g[k], truth[k]), 0.2) << param_name(k) << " noise " << noise;
      }
    }
  }
}

TEST(FrictionFit, ConvergesFromPoorStart) {
  const Logs l = make_logs(0.0, 1);
  const auto truth = to_params(table_b1_model());
  FrictionFitOptions o;
  control::FrictionModel poor;
  poor.positive = {0.1, 0.05, 0.3, 1.0, 0.0};
  poor.negative = {0.1, -0.05, -0.3, 1.0, 0.0};
  o.start = poor;
  FrictionFitResult r = fit_friction(l.torque, &l.sweep, o);
  for (int k = 0; k < 10; ++k) EXPECT_LT(rel_err(r.params[k].value, truth[k]), 1e-4) << param_name(k);
}

TEST(FrictionFit, NoisyRecoveryWithin3Percent) {
  // 200 s at 500 Hz (50 torque cycles): alpha's std is then ~1 %.
  const Logs l = make_logs(0.005, 7, 200.0, 0.002);
  const auto truth = to_params(table_b1_model());
  FrictionFitResult r = fit_friction(l.torque, &l.sweep);
  for (int k = 0; k < 10; ++k) {
    std::printf("%-7s truth %9.5f fit %9.5f rel.err %.4f std %.2e (%.2f std)\n", param_name(k), truth[k],
                r.params[k].value, rel_err(r.params[k].value, truth[k]), r.params[k].std,
                std::abs(r.params[k].value - truth[k]) / r.params[k].std);
    EXPECT_LT(rel_err(r.params[k].value, truth[k]), 0.03) << param_name(k);
    EXPECT_EQ(r.params[k].status, Identifiability::kIdentified) << param_name(k);
  }
  EXPECT_NEAR(r.residual_sigma, 0.005, 0.0005);
}

TEST(FrictionFit, StdCoverageOver50Seeds) {
  const auto truth = to_params(table_b1_model());
  int inside = 0, total = 0;
  for (std::uint64_t seed = 100; seed < 150; ++seed) {
    const Logs l = make_logs(0.005, seed);
    FrictionFitResult r = fit_friction(l.torque, &l.sweep);
    for (int k = 0; k < 10; ++k) {
      ++total;
      if (std::abs(r.params[k].value - truth[k]) <= 2 * r.params[k].std) ++inside;
    }
  }
  std::printf("2-std coverage: %d / %d = %.3f\n", inside, total, double(inside) / total);
  EXPECT_GE(inside, 0.9 * total);
}

TEST(FrictionFit, FreeQoIsRankDeficient) {
  const Logs l = make_logs(0.0, 1);
  FrictionFitOptions o;
  o.free_q_o = true;
  FrictionFitResult r = fit_friction(l.torque, &l.sweep, o);
  EXPECT_EQ(r.params[kQo].status, Identifiability::kRankDeficient) << r.params[kQo].reason;
  EXPECT_NE(r.params[kQo].reason.find("tau_c"), std::string::npos) << r.params[kQo].reason;
  std::printf("q_o: %s\n", r.params[kQo].reason.c_str());
}

TEST(FrictionFit, NoMotionInOneDirection) {
  // Keep only positive-speed (and stuck) samples.
  const Logs l = make_logs(0.0, 1);
  FrictionData pos;
  for (std::size_t i = 0; i < l.torque.size(); ++i)
    if (l.torque.qd[i] >= 0) {
      pos.q.push_back(l.torque.q[i]);
      pos.qd.push_back(l.torque.qd[i]);
      pos.tau_f.push_back(l.torque.tau_f[i]);
    }
  FrictionFitResult r = fit_friction(pos, nullptr);
  const auto truth = to_params(table_b1_model());
  for (int k = 0; k < 5; ++k) EXPECT_LT(rel_err(r.params[k].value, truth[k]), 1e-4) << param_name(k);
  for (int k = 5; k < 10; ++k) {
    EXPECT_EQ(r.params[k].status, Identifiability::kNoData) << param_name(k);
    EXPECT_TRUE(std::isnan(r.params[k].value));
    EXPECT_NE(r.params[k].reason.find("negative direction"), std::string::npos) << r.params[k].reason;
  }
  // No motion at all: a ComputationError, not garbage.
  FrictionData still;
  still.q.assign(100, 0.0);
  still.qd.assign(100, 0.0);
  still.tau_f.assign(100, 0.01);
  EXPECT_THROW(fit_friction(still, nullptr), ComputationError);
}

TEST(FrictionFit, NoLowSpeedDataFlagsStribeck) {
  // Keep only |qd| > 1 rad/s: exp(-4 |qd|) < 0.02, the Stribeck part is not in the data.
  const Logs l = make_logs(0.005, 1);
  FrictionData fast;
  for (std::size_t i = 0; i < l.torque.size(); ++i)
    if (std::abs(l.torque.qd[i]) > 1.0) {
      fast.q.push_back(l.torque.q[i]);
      fast.qd.push_back(l.torque.qd[i]);
      fast.tau_f.push_back(l.torque.tau_f[i]);
    }
  FrictionFitResult r = fit_friction(fast, nullptr);
  bool flagged = false;
  for (int k : {kTauSPos, kAlphaPos, kTauSNeg, kAlphaNeg}) {
    std::printf("%s: %s: %s\n", param_name(k), to_string(r.params[k].status), r.params[k].reason.c_str());
    if (r.params[k].status != Identifiability::kIdentified) flagged = true;
  }
  EXPECT_TRUE(flagged);
  // "tau_s = tau_c is used": the model handed over has no Stribeck hump on such a side, and its
  // tau_c, kappa, eta are those of the model without one, tau_c + kappa qd + eta q (q_o = 0),
  // fitted here independently by linear least squares on the side's samples (within 3 std).
  for (int s = 0; s < 2; ++s) {
    const int b = s * 5;  // kappa, tau_c, tau_s, alpha, eta
    if (r.params[b + 2].status != Identifiability::kNoData) continue;
    const control::FrictionSide& fs = s == 0 ? r.model.positive : r.model.negative;
    EXPECT_EQ(fs.tau_s, fs.tau_c) << (s == 0 ? "positive" : "negative");
    Eigen::MatrixXd X(0, 3);
    Eigen::VectorXd y(0);
    std::vector<std::array<double, 4>> rows;
    for (std::size_t i = 0; i < fast.size(); ++i)
      if ((s == 0) == (fast.qd[i] > 0)) rows.push_back({1.0, fast.qd[i], fast.q[i], fast.tau_f[i]});
    X.resize(static_cast<Eigen::Index>(rows.size()), 3);
    y.resize(X.rows());
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const auto& w = rows[static_cast<std::size_t>(i)];
      X.row(i) << w[0], w[1], w[2];
      y(i) = w[3];
    }
    const Eigen::Vector3d ls = X.colPivHouseholderQr().solve(y);
    std::printf("%s side: tau_s = tau_c = %.6f (LS %.6f), kappa %.6f (LS %.6f), eta %.6f (LS %.6f)\n",
                s == 0 ? "positive" : "negative", fs.tau_c, ls(0), fs.kappa, ls(1), fs.eta, ls(2));
    EXPECT_NEAR(fs.tau_c, ls(0), 3 * r.params[b + 1].std);
    EXPECT_NEAR(fs.kappa, ls(1), 3 * r.params[b].std);
    EXPECT_NEAR(fs.eta, ls(2), 3 * r.params[b + 4].std);
  }
}

TEST(FrictionFit, SimplifiedModel613) {
  const Logs l = make_logs(0.0, 1);
  FrictionFitResult r = fit_friction(l.torque, &l.sweep);
  const auto& s = r.simple;
  EXPECT_DOUBLE_EQ(s.qd_threshold, 0.001);
  EXPECT_GT(s.positive.tau_c, 0);
  EXPECT_LT(s.negative.tau_c, 0);
  // Continuity of (6.13) at the thresholds and the midpoint value.
  const double th = s.qd_threshold;
  const double tp = s.positive.tau_c + s.positive.kappa * th, tn = s.negative.tau_c - s.negative.kappa * th;
  EXPECT_NEAR(control::friction_torque_simplified(s, th * (1 - 1e-12)), tp, 1e-9);
  EXPECT_NEAR(control::friction_torque_simplified(s, 0.0), 0.5 * (tp + tn), 1e-15);
}

TEST(FrictionFit, ValidationOnSpline) {
  SynthJoint j;
  SynthFrictionOptions o;
  o.noise_tau = 0.005;
  const Logs l = make_logs(0.005, 11);
  FrictionFitResult r = fit_friction(l.torque, &l.sweep);
  o.experiment = SynthExperiment::kSpline;
  o.seed = 12;
  const FrictionData val = to_data(synth_friction_log(j, o), j.inertia);
  const FrictionValidation v = validate_friction(r.model, r.simple, val);
  std::printf("validation RMS %.4f max %.4f (moving %.4f), simplified RMS %.4f\n", v.rms, v.max_abs,
              v.rms_moving, v.rms_simple);
  EXPECT_LT(v.rms, 0.0439);  // the thesis's figure on real data; synthetic must do better
  EXPECT_NEAR(v.rms_moving, 0.005, 0.001);
  std::size_t n = 0;
  for (const auto& b : v.bins) n += b.count;
  EXPECT_EQ(n, val.size());
}

TEST(FrictionFit, DifferentiatedDerivativesStillFit) {
  // No qd/qdd columns: estimate them from q (appendix A). Loose tolerance (differentiator error).
  SynthJoint j;
  SynthFrictionOptions o;
  o.dt = 0.001;
  o.substeps = 10;
  const auto L = synth_friction_log(j, o);
  for (DiffMethod m : {DiffMethod::kLinear, DiffMethod::kLevant}) {
    DifferentiationOptions d;
    d.method = m;
    d.dt = o.dt;
    const Derivatives der = differentiate_position(L.q, d);
    FrictionData fd;
    fd.q = L.q;
    fd.qd = der.qd;
    fd.tau_f = friction_from_log(L.tau, der.qdd, j.inertia);
    FrictionFitOptions fo;
    fo.min_speed = 0.02;
    FrictionFitResult r = fit_friction(fd, nullptr, fo);
    const auto truth = to_params(table_b1_model());
    for (int k : {kKappaPos, kTauCPos, kKappaNeg, kTauCNeg}) {
      std::printf("%s %-7s truth %.4f fit %.4f\n", to_string(m), param_name(k), truth[k], r.params[k].value);
      EXPECT_LT(rel_err(r.params[k].value, truth[k]), 0.1) << to_string(m) << " " << param_name(k);
    }
  }
}

TEST(FrictionFit, InertiaConfoundingDiagnostic) {
  // A wrong inertia is absorbed into the parameters along dparam_dinertia (first order); the R^2
  // of qdd on the model's regressors says how much of it would stay invisible in the residual.
  SynthFrictionOptions o;
  auto fit_with = [&](const SynthJoint& j, double J_used, bool sweep) {
    const auto L = synth_friction_log(j, o);
    FrictionData d;
    d.q = L.q, d.qd = L.qd, d.qdd = L.qdd;
    d.tau_f = friction_from_log(L.tau, L.qdd, J_used);
    FrictionData e;
    if (sweep) {
      SynthFrictionOptions os = o;
      os.experiment = SynthExperiment::kSweep;
      const auto S = synth_friction_log(j, os);
      e.q = S.q, e.qd = S.qd, e.qdd = S.qdd;
      e.tau_f = friction_from_log(S.tau, S.qdd, J_used);
    }
    return fit_friction(d, sweep ? &e : nullptr);
  };
  SynthJoint pure;
  pure.amplitude2 = 0.0;
  const SynthJoint two;
  const auto rp = fit_with(pure, pure.inertia, false), rt = fit_with(two, two.inertia, false),
             rs = fit_with(two, two.inertia, true);
  std::printf("R^2 of qdd on the regressors: pure sine %.4f, two sines %.4f, two sines + sweep %.4f\n",
              rp.inertia_r2, rt.inertia_r2, rs.inertia_r2);
  EXPECT_GT(rp.inertia_r2, 0.9);   // pure sine: J and the friction parameters inseparable
  EXPECT_LT(rt.inertia_r2, 0.7);   // the default two-component excitation
  EXPECT_LT(rs.inertia_r2, rt.inertia_r2);
  // Cross-check the first-order prediction against a refit with J 2 % too large.
  const double dJ = 0.02 * two.inertia;
  const auto rw = fit_with(two, two.inertia + dJ, false);
  for (int k : {kEtaPos, kEtaNeg, kKappaPos}) {
    const double predicted = rt.params[k].value + dJ * rt.dparam_dinertia[k];
    std::printf("%s: J exact %.6f, J +2%% %.6f, predicted %.6f\n", param_name(k), rt.params[k].value,
                rw.params[k].value, predicted);
    EXPECT_NEAR(rw.params[k].value, predicted, 0.5 * std::abs(rw.params[k].value - rt.params[k].value) + 1e-6);
  }
}

TEST(FrictionFit, CeresCovarianceMatchesNormalEquations) {
  const Logs l = make_logs(0.005, 21);
  FrictionFitOptions a, b;
  a.covariance = CovarianceMethod::kCeres;
  b.covariance = CovarianceMethod::kNormalEquations;
  const FrictionFitResult ra = fit_friction(l.torque, &l.sweep, a), rb = fit_friction(l.torque, &l.sweep, b);
  EXPECT_EQ(ra.covariance_method, CovarianceMethod::kCeres);
  EXPECT_EQ(rb.covariance_method, CovarianceMethod::kNormalEquations);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(ra.params[k].std / rb.params[k].std, 1.0, 1e-6) << param_name(k);
}

TEST(FrictionFit, ZeroParameterIsReportedAsSpanningZero) {
  // No spring on the positive side: eta+ = 0 must come out as "interval contains zero", not as a
  // small identified stiffness.
  SynthJoint j;
  j.model.positive.eta = 0.0;
  SynthFrictionOptions o;
  o.noise_tau = 0.005;
  o.seed = 5;
  const auto L = synth_friction_log(j, o);
  FrictionData d;
  d.q = L.q, d.qd = L.qd;
  d.tau_f = friction_from_log(L.tau, L.qdd, j.inertia);
  const FrictionFitResult r = fit_friction(d, nullptr);
  EXPECT_EQ(r.params[kEtaPos].status, Identifiability::kSpansZero) << r.params[kEtaPos].value << " +- " << r.params[kEtaPos].std;
  EXPECT_NE(r.params[kEtaPos].reason.find("contains zero"), std::string::npos);
  EXPECT_EQ(r.params[kEtaNeg].status, Identifiability::kIdentified);
}

TEST(FrictionFit, FusedSolverMatchesCeres) {
  // The default one-pass-per-iteration Levenberg-Marquardt and ceres::Solve minimise the same robust
  // cost: the same optimum to 1e-3 std on every parameter (and 1e-5 relative), the same cost to
  // 1e-10 relative, on a noisy log with the sweep, alone, with the Cauchy loss and from a poor start.
  for (int variant = 0; variant < 4; ++variant) {
    const Logs l = make_logs(0.005, 31 + static_cast<std::uint64_t>(variant));
    FrictionFitOptions a, b;
    a.solver = FrictionSolver::kFused;
    b.solver = FrictionSolver::kCeres;
    if (variant == 2) a.loss = b.loss = RobustLoss::kCauchy;
    if (variant == 3) {
      control::FrictionModel poor;
      poor.positive = {0.1, 0.05, 0.3, 1.0, 0.0};
      poor.negative = {0.1, -0.05, -0.3, 1.0, 0.0};
      a.start = b.start = poor;
    }
    const FrictionData* el = variant == 1 ? nullptr : &l.sweep;
    const FrictionFitResult ra = fit_friction(l.torque, el, a), rb = fit_friction(l.torque, el, b);
    EXPECT_EQ(ra.status, FitStatus::kConverged) << ra.message;
    EXPECT_EQ(rb.status, FitStatus::kConverged) << rb.message;
    std::printf("variant %d: fused %d iterations cost %.12g, ceres %d iterations cost %.12g\n", variant,
                ra.iterations, ra.final_cost, rb.iterations, rb.final_cost);
    EXPECT_NEAR(ra.final_cost / rb.final_cost, 1.0, 1e-10);
    for (int k = 0; k < 10; ++k) {
      EXPECT_LE(std::abs(ra.params[k].value - rb.params[k].value), 1e-3 * rb.params[k].std) << param_name(k);
      EXPECT_NEAR(ra.params[k].value, rb.params[k].value, 1e-5 * std::abs(rb.params[k].value)) << param_name(k);
      EXPECT_NEAR(ra.params[k].std / rb.params[k].std, 1.0, 1e-6) << param_name(k);
      EXPECT_EQ(ra.params[k].status, rb.params[k].status) << param_name(k);
    }
  }
}
