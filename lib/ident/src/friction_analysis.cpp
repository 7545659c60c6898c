// After the solve of fit_friction (and its Stribeck coverage check, friction_fit.cpp): residual statistics and
// the M-estimator scale, identifiability (rank of the scaled J^T J), inertia confounding, standard
// deviations (ceres::Covariance or the normal matrix) and the per-parameter verdicts.
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "friction_internal.hpp"

namespace teletune::ident::detail {

void analyse_friction_fit(FitState& fs, const FrictionFitOptions& opt, FrictionFitResult& res) {
  // Identifiability: rank of the column-scaled J^T J (plain least squares at the solution).
  std::vector<int> free_idx;
  for (int k = 0; k < kNumFrictionParams; ++k)
    if (fs.status[static_cast<std::size_t>(k)] == Identifiability::kIdentified) free_idx.push_back(k);
  // Residual statistics (for the M-estimator scale below) in the same pass as J^T J.
  int n_free = 0;
  for (std::size_t k = 0; k < fs.p.size(); ++k)
    if (fs.status[k] == Identifiability::kIdentified) ++n_free;
  double ss = 0, sp2 = 0, sdp = 0, cost0 = 0;
  std::size_t nres = 0;
  std::vector<int> pos_in(kNumFrictionParams, -1);
  Eigen::MatrixXd JtJ;
  Eigen::VectorXd Jtqdd;
  bool have_qdd = true;
  double qdd2 = 0;
  {
    const int m = static_cast<int>(free_idx.size());
    JtJ = Eigen::MatrixXd::Zero(m, m);
    Jtqdd = Eigen::VectorXd::Zero(m);
    for (int j = 0; j < m; ++j) pos_in[static_cast<std::size_t>(free_idx[static_cast<std::size_t>(j)])] = j;
    double d[6];
    for (int s = 0; s < 2; ++s) {
      if (!fs.has[s]) continue;
      const double* sp = &fs.p[static_cast<std::size_t>(s * kSideParams)];
      int col[6];
      for (int k = 0; k < kSideParams; ++k) col[k] = pos_in[static_cast<std::size_t>(s * kSideParams + k)];
      col[5] = pos_in[kQo];
      for (std::size_t i = 0; i < fs.side[s].qd.size(); ++i) {
        const double x = side_model(sp, fs.p[kQo], fs.side[s].q[i], fs.side[s].qd[i], d) - fs.side[s].y[i];
        {
          double ps = 0, dps = 0;
          psi(opt.loss, res.loss_scale, x, ps, dps);
          ss += x * x, sp2 += ps * ps, sdp += dps;
          if (!opt.refine) {
            double rt = 0, w = 1;
            robustify(opt.loss, res.loss_scale, x, rt, w);
            cost0 += 0.5 * rt * rt;
          }
          ++nres;
        }
        const double a_i = fs.side[s].qdd[i];
        if (!std::isfinite(a_i)) have_qdd = false;
        for (int a = 0; a < 6; ++a) {
          if (col[a] < 0) continue;
          if (have_qdd) Jtqdd(col[a]) += d[a] * a_i;
          for (int b = 0; b < 6; ++b)
            if (col[b] >= 0) JtJ(col[a], col[b]) += d[a] * d[b];
        }
        if (have_qdd) qdd2 += a_i * a_i;
      }
    }
    {
      // The M-estimator scale: s^2 = sum psi^2 / (N - p) / mean(psi')^2.
      const double N = static_cast<double>(nres);
      res.rms_residual = N > 0 ? std::sqrt(ss / N) : 0;
      const double mdp = N > 0 ? sdp / N : 1.0;
      const double dof = std::max(1.0, N - n_free);
      res.residual_sigma = mdp > 0 ? std::sqrt(sp2 / dof) / mdp : std::sqrt(ss / dof);
      if (!opt.refine) res.initial_cost = res.final_cost = cost0;
    }
    Eigen::VectorXd D = JtJ.diagonal().cwiseSqrt();
    for (int j = 0; j < m; ++j) {
      const int k = free_idx[static_cast<std::size_t>(j)];
      if (!(D(j) > 0)) {
        fs.status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        fs.reason[static_cast<std::size_t>(k)] = "the model does not depend on it on this log (zero Jacobian column)";
        D(j) = 1;
      }
    }
    Eigen::MatrixXd S = D.asDiagonal().inverse() * JtJ * D.asDiagonal().inverse();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
    const Eigen::VectorXd ev = es.eigenvalues();
    const double evmax = m > 0 ? ev.maxCoeff() : 1.0;
    for (int e = 0; e < m; ++e) {
      if (ev(e) > opt.rank_tolerance * evmax) continue;
      // A null (or nearly null) direction: its main participants are not separable.
      const Eigen::VectorXd u = es.eigenvectors().col(e);
      std::vector<int> members;
      for (int j = 0; j < m; ++j)
        if (std::abs(u(j)) > 0.2) members.push_back(free_idx[static_cast<std::size_t>(j)]);
      std::string names;
      for (int k : members) names += std::string(names.empty() ? "" : ", ") + param_name(k);
      for (int k : members) {
        fs.status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        fs.reason[static_cast<std::size_t>(k)] = fmt::format(
            "rank-deficient: {{{}}} cannot be separated on this log (relative eigenvalue {:.2g} of "
            "the scaled J^T J){}",
            names, ev(e) / evmax,
            (k == kQo || std::find(members.begin(), members.end(), kQo) != members.end())
                ? "; eta q_o is a constant offset absorbed into tau_c (B.3): fix q_o"
                : "");
      }
    }
  }

  // Inertia confounding: regress qdd on the model's Jacobian columns. If qdd is (nearly) in their
  // span, an error dJ in the inertia only moves the parameters (by -dJ c) instead of leaving a misfit.
  res.dparam_dinertia.fill(kNaN);
  if (have_qdd && qdd2 > 0 && !free_idx.empty()) {
    const auto m = static_cast<Eigen::Index>(free_idx.size());
    Eigen::VectorXd D = JtJ.diagonal().cwiseSqrt();
    for (Eigen::Index j = 0; j < m; ++j)
      if (!(D(j) > 0)) D(j) = 1;
    const Eigen::MatrixXd S = D.asDiagonal().inverse() * JtJ * D.asDiagonal().inverse();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
    const double evmax = es.eigenvalues().maxCoeff();
    Eigen::VectorXd inv = es.eigenvalues();
    for (Eigen::Index j = 0; j < m; ++j) inv(j) = inv(j) > opt.rank_tolerance * evmax ? 1.0 / inv(j) : 0.0;
    const Eigen::VectorXd bs = D.asDiagonal().inverse() * Jtqdd;
    const Eigen::VectorXd cs = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose() * bs;
    const Eigen::VectorXd c = D.asDiagonal().inverse() * cs;
    res.inertia_r2 = std::clamp(Jtqdd.dot(c) / qdd2, 0.0, 1.0);
    for (Eigen::Index j = 0; j < m; ++j)
      res.dparam_dinertia[static_cast<std::size_t>(free_idx[static_cast<std::size_t>(j)])] = -c(j);
  }

  // Standard deviations: sigma x sqrt(diag (J^T J)^-1) of the plain least-squares problem at the
  // solution, with the rank-deficient/fixed parameters held constant. (J^T J)^-1 comes from
  // ceres::Covariance, or above covariance_max_samples from the normal matrix accumulated above
  // (the same matrix; Ceres' sparse QR of the N x p Jacobian costs seconds per 1e6 samples).
  std::array<double, kNumFrictionParams> sd;
  sd.fill(kNaN);
  const std::size_t n_samples = fs.side[0].qd.size() + fs.side[1].qd.size();
  const bool use_ceres = opt.covariance == CovarianceMethod::kCeres ||
                         (opt.covariance == CovarianceMethod::kAuto && n_samples <= opt.covariance_max_samples);
  std::vector<int> idx;
  for (int k = 0; k < kNumFrictionParams; ++k)
    if (fs.status[static_cast<std::size_t>(k)] == Identifiability::kIdentified) idx.push_back(k);
  if (!idx.empty() && use_ceres) {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem prob(po);
    std::array<double, kNumFrictionParams> pc = fs.p;
    add_friction_residuals(prob, fs, pc, RobustLoss::kNone, fs.status);
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = 1;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (int k : idx) blocks.emplace_back(&pc[static_cast<std::size_t>(k)], &pc[static_cast<std::size_t>(k)]);
    if (cov.Compute(blocks, &prob)) {
      for (int k : idx) {
        double c = 0;
        cov.GetCovarianceBlock(&pc[static_cast<std::size_t>(k)], &pc[static_cast<std::size_t>(k)], &c);
        sd[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, c)) * res.residual_sigma;
      }
    } else {
      for (int k : idx) {
        fs.status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        fs.reason[static_cast<std::size_t>(k)] = "covariance is rank-deficient (ceres::Covariance failed)";
      }
    }
    res.covariance_method = CovarianceMethod::kCeres;
  } else if (!idx.empty()) {
    const auto m = static_cast<Eigen::Index>(idx.size());
    Eigen::MatrixXd A(m, m);
    for (Eigen::Index a = 0; a < m; ++a)
      for (Eigen::Index b = 0; b < m; ++b)
        A(a, b) = JtJ(pos_in[static_cast<std::size_t>(idx[static_cast<std::size_t>(a)])],
                      pos_in[static_cast<std::size_t>(idx[static_cast<std::size_t>(b)])]);
    const Eigen::VectorXd D = A.diagonal().cwiseSqrt();
    const Eigen::MatrixXd S = D.asDiagonal().inverse() * A * D.asDiagonal().inverse();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
    if (es.eigenvalues().minCoeff() > opt.rank_tolerance * es.eigenvalues().maxCoeff()) {
      const Eigen::MatrixXd Sinv = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() *
                                   es.eigenvectors().transpose();
      for (Eigen::Index a = 0; a < m; ++a)
        sd[static_cast<std::size_t>(idx[static_cast<std::size_t>(a)])] =
            std::sqrt(std::max(0.0, Sinv(a, a))) / D(a) * res.residual_sigma;
    } else {
      for (int k : idx) {
        fs.status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        fs.reason[static_cast<std::size_t>(k)] = "covariance is rank-deficient (normal matrix singular)";
      }
    }
    res.covariance_method = CovarianceMethod::kNormalEquations;
  }

  // Verdicts: at a bound, interval spanning zero.
  for (int k = 0; k < kNumFrictionParams; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    if (fs.status[ku] != Identifiability::kIdentified) continue;
    const double v = fs.p[ku];
    const bool at_lo = std::isfinite(fs.lo[ku]) && std::abs(v - fs.lo[ku]) <= 1e-12 * (1 + std::abs(fs.lo[ku]));
    const bool at_hi = std::isfinite(fs.hi[ku]) && std::abs(v - fs.hi[ku]) <= 1e-12 * (1 + std::abs(fs.hi[ku]));
    if (opt.refine && (at_lo || at_hi)) {
      fs.status[ku] = Identifiability::kAtBound;
      fs.reason[ku] = fmt::format("ended on its physical bound {} (the data push it beyond)", at_lo ? fs.lo[ku] : fs.hi[ku]);
    } else if (std::isfinite(sd[ku]) && std::abs(v) <= opt.z_interval * sd[ku]) {
      fs.status[ku] = Identifiability::kSpansZero;
      fs.reason[ku] = fmt::format("interval {:.4g} +- {:g} x {:.3g} contains zero", v, opt.z_interval, sd[ku]);
    }
  }

  for (int k = 0; k < kNumFrictionParams; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    ParameterReport& pr = res.params[ku];
    pr.value = fs.status[ku] == Identifiability::kNoData ? kNaN : fs.p[ku];
    pr.std = sd[ku];
    pr.status = fs.status[ku];
    pr.reason = fs.reason[ku];
  }
}

}  // namespace teletune::ident::detail
