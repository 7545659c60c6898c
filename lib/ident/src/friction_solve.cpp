// Step 2 of fit_friction: joint refinement of the (B.4) parameters, by the one-pass bounded LM
// (FrictionSolver::kFused) or by Ceres with the residuals of each side handed over in compressed chunks.
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "friction_internal.hpp"
#include "teletune/core/error.hpp"

namespace teletune::ident::detail {
namespace {

// A chunk of samples of one side: residuals model - measured, robustified per sample, handed to
// Ceres compressed. With J (m x 6) the chunk's Jacobian and r its residuals, J = Q1 R (thin
// Householder QR) gives |r + J dx|^2 = |Q1^T r + R dx|^2 + |P r|^2 with P = I - Q1 Q1^T and
// P J = 0: the 7 residuals [Q1^T r; |P r|] with Jacobian [R; 0] have exactly the cost, gradient
// J^T r, normal matrix J^T J and so Gauss-Newton/LM steps and covariance of the m raw ones.
// Ceres then holds 7 rows per 4096 samples instead of a dense N x 11 Jacobian (88 MB at 1e6
// samples, zeroed, copied and scaled on every evaluation: most of the fit time).
// Parameter blocks (all of size 1): kappa, tau_c, tau_s, alpha, eta, q_o.
class FrictionChunkCost final : public ceres::CostFunction {
 public:
  static constexpr int kCols = 6;
  static constexpr int kCompressed = kCols + 1;
  FrictionChunkCost(const double* q, const double* qd, const double* y, int n, RobustLoss loss,
                    double scale)
      : q_(q), qd_(qd), y_(y), n_(n), loss_(loss), scale_(scale), compressed_(n > kCompressed) {
    set_num_residuals(compressed_ ? kCompressed : n);
    for (int k = 0; k < kCols; ++k) mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    const double side[kSideParams] = {p[0][0], p[1][0], p[2][0], p[3][0], p[4][0]};
    const double q_o = p[5][0];
    if (!compressed_) {
      double d[kCols];
      for (int i = 0; i < n_; ++i) {
        const double f = side_model(side, q_o, q_[i], qd_[i], jac ? d : nullptr);
        double rt = 0, w = 1;
        robustify(loss_, scale_, f - y_[i], rt, w);
        residuals[i] = rt;
        if (jac)
          for (int b = 0; b < kCols; ++b)
            if (jac[b]) jac[b][i] = w * d[b];
      }
      return true;
    }
    if (!jac) {  // cost only: any 7 numbers with the chunk's sum of squares
      double ss = 0;
      for (int i = 0; i < n_; ++i) {
        double rt = 0, w = 1;
        robustify(loss_, scale_, side_model(side, q_o, q_[i], qd_[i], nullptr) - y_[i], rt, w);
        ss += rt * rt;
      }
      residuals[0] = std::sqrt(ss);
      for (int k = 1; k < kCompressed; ++k) residuals[k] = 0.0;
      return true;
    }
    // Scratch of this thread, sized once (no allocation per evaluation).
    thread_local Eigen::MatrixXd J;
    thread_local Eigen::VectorXd r;
    J.resize(n_, kCols);
    r.resize(n_);
    double d[kCols];
    for (int i = 0; i < n_; ++i) {
      double rt = 0, w = 1;
      robustify(loss_, scale_, side_model(side, q_o, q_[i], qd_[i], d) - y_[i], rt, w);
      r(i) = rt;
      for (int b = 0; b < kCols; ++b) J(i, b) = w * d[b];
    }
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(J);  // in place
    r.applyOnTheLeft(qr.householderQ().adjoint());
    for (int k = 0; k < kCols; ++k) residuals[k] = r(k);
    residuals[kCols] = r.tail(n_ - kCols).norm();
    const auto& R = qr.matrixQR();
    for (int b = 0; b < kCols; ++b) {
      if (!jac[b]) continue;
      for (int k = 0; k < kCols; ++k) jac[b][k] = k <= b ? R(k, b) : 0.0;
      jac[b][kCols] = 0.0;
    }
    return true;
  }

 private:
  const double *q_, *qd_, *y_;
  int n_;
  RobustLoss loss_;
  double scale_;
  bool compressed_;
};

constexpr int kChunk = 4096;

}  // namespace

void add_friction_residuals(ceres::Problem& prob, const FitState& st_, Params& pp, RobustLoss loss,
                            const StatusArray& st) {
  for (int s = 0; s < 2; ++s) {
    if (!st_.has[s]) continue;
    const auto& S = st_.side[s];
    const int n = static_cast<int>(S.qd.size());
    for (int i0 = 0; i0 < n; i0 += kChunk) {
      const int m = std::min(kChunk, n - i0);
      auto* cost = new FrictionChunkCost(S.q.data() + i0, S.qd.data() + i0, S.y.data() + i0, m, loss,
                                         st_.loss_scale);
      double* b = &pp[static_cast<std::size_t>(s * kSideParams)];
      prob.AddResidualBlock(cost, nullptr, {b, b + 1, b + 2, b + 3, b + 4, &pp[kQo]});
    }
  }
  for (std::size_t k = 0; k < pp.size(); ++k) {
    if (!prob.HasParameterBlock(&pp[k])) continue;
    if (st[k] == Identifiability::kFixed || st[k] == Identifiability::kNoData ||
        st[k] == Identifiability::kRankDeficient) {
      prob.SetParameterBlockConstant(&pp[k]);
      continue;
    }
    if (std::isfinite(st_.lo[k])) prob.SetParameterLowerBound(&pp[k], 0, st_.lo[k]);
    if (std::isfinite(st_.hi[k])) prob.SetParameterUpperBound(&pp[k], 0, st_.hi[k]);
  }
}

namespace {

// One pass over the samples at parameters x: the robust cost 1/2 sum rt^2 and, for the Gauss-Newton
// model of the sqrt-rho residuals rt (Jacobian rows w d, the same rows Ceres receives), the gradient
// g = J^T rt and the normal matrix H = J^T J over all kNumFrictionParams parameters.
struct NormalEquations {
  double cost = 0;
  Eigen::Matrix<double, kNumFrictionParams, 1> g;
  Eigen::Matrix<double, kNumFrictionParams, kNumFrictionParams> H;
};

template <bool kWithQo>
void accumulate_side(const SideSamples& S, const double* sp, double q_o, RobustLoss loss, double scale,
                     double& cost, double* g, double (*H)[6]) {
  constexpr int C = kWithQo ? 6 : 5;
  double gl[6] = {0, 0, 0, 0, 0, 0};
  double Hl[6][6] = {};
  double c = 0;
  const std::size_t n = S.qd.size();
  const double* q = S.q.data();
  const double* qd = S.qd.data();
  const double* y = S.y.data();
  for (std::size_t i = 0; i < n; ++i) {
    double d[6];
    const double f = side_model(sp, q_o, q[i], qd[i], d);
    double rt = 0, w = 1;
    robustify(loss, scale, f - y[i], rt, w);
    c += rt * rt;
    for (int a = 0; a < C; ++a) d[a] *= w;
    for (int a = 0; a < C; ++a) {
      gl[a] += d[a] * rt;
      for (int b = a; b < C; ++b) Hl[a][b] += d[a] * d[b];
    }
  }
  cost += 0.5 * c;
  for (int a = 0; a < C; ++a) {
    g[a] += gl[a];
    for (int b = a; b < C; ++b) H[a][b] += Hl[a][b];
  }
}

NormalEquations evaluate_normal_equations(const FitState& s, const Params& x, RobustLoss loss, bool with_qo) {
  NormalEquations ne;
  ne.g.setZero();
  ne.H.setZero();
  for (int side = 0; side < 2; ++side) {
    if (!s.has[side]) continue;
    double g[6] = {0, 0, 0, 0, 0, 0};
    double H[6][6] = {};
    const double* sp = &x[static_cast<std::size_t>(side * kSideParams)];
    if (with_qo)
      accumulate_side<true>(s.side[side], sp, x[kQo], loss, s.loss_scale, ne.cost, g, H);
    else
      accumulate_side<false>(s.side[side], sp, x[kQo], loss, s.loss_scale, ne.cost, g, H);
    int idx[6];
    for (int k = 0; k < kSideParams; ++k) idx[k] = side * kSideParams + k;
    idx[5] = kQo;
    for (int a = 0; a < 6; ++a) {
      ne.g(idx[a]) += g[a];
      for (int b = a; b < 6; ++b) {
        ne.H(idx[a], idx[b]) += H[a][b];
        if (b != a) ne.H(idx[b], idx[a]) += H[a][b];
      }
    }
  }
  return ne;
}

// Bounded Levenberg-Marquardt on the compact normal equations, with the evaluation of a trial point
// fused with its normal equations: one pass over the samples per iteration (Ceres needs two, the
// trial cost and then the Jacobian at the accepted point). The step control and scaling are
// Ceres' (TrustRegionMinimizer with LEVENBERG_MARQUARDT): D = diag(J^T J) clamped to
// [1e-6, 1e32], mu = 1 / radius, radius 1e4 at the start, a step accepted for a relative decrease
// > 1e-3; function and parameter tolerances as passed to Ceres.
//
// Bounds by an active set (projected Newton, Bertsekas 1982): a parameter on a bound whose gradient
// points out of the box is held there, and the LM step is solved on the others only. A step that
// would cross a bound puts that parameter on it and the others are solved again with it held (at
// most one re-solve per parameter). Projecting the unconstrained step instead (what Ceres does)
// leaves the other parameters' steps computed as if the bounded one had moved: on a real log
// (TIAGo arm_1, tau_s+ on its bound 0) most trial steps then predicted an increase, and the LM
// crawled to its iteration limit. Termination adds a KKT test on the free parameters: the
// Gauss-Newton decrement 1/2 g_f^T H_ff^-1 g_f (the decrease the undamped step on the free
// parameters predicts) below the function tolerance times the cost, while every held parameter's
// gradient points out of the box.
struct ReducedStep {
  Eigen::VectorXd dx;       // over the m free-set parameters (0 for held ones)
  std::vector<char> held;   // held on a bound in this step
  bool ok = false;          // the damped system could be solved
};

void solve_fused(FitState& s, const FrictionFitOptions& opt, const StatusArray& st, FrictionFitResult& res) {
  constexpr double kFunctionTol = 1e-14, kGradientTol = 1e-16, kParameterTol = 1e-12;
  std::vector<int> F;
  for (int k = 0; k < kNumFrictionParams; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const bool in_problem = k == kQo ? (s.has[0] || s.has[1]) : s.has[k / kSideParams];
    if (!in_problem || st[ku] == Identifiability::kFixed || st[ku] == Identifiability::kNoData ||
        st[ku] == Identifiability::kRankDeficient)
      continue;
    F.push_back(k);
  }
  const bool with_qo = std::find(F.begin(), F.end(), static_cast<int>(kQo)) != F.end();
  const auto m = static_cast<Eigen::Index>(F.size());
  auto fk = [&](Eigen::Index a) { return static_cast<std::size_t>(F[static_cast<std::size_t>(a)]); };
  Params x = s.p;
  NormalEquations cur = evaluate_normal_equations(s, x, opt.loss, with_qo);
  res.initial_cost = cur.cost;
  double radius = 1e4, decrease_factor = 2.0;
  int iterations = 0;
  bool converged = false;
  std::string why = "iteration limit";
  Eigen::MatrixXd H(m, m);
  Eigen::VectorXd g(m), D(m);
  // Held at a bound: on it (exactly: steps put parameters on their bound, never near it) with the
  // gradient pointing out of the box.
  auto load = [&](std::vector<char>& held) {
    held.assign(static_cast<std::size_t>(m), 0);
    for (Eigen::Index a = 0; a < m; ++a) {
      g(a) = cur.g(F[static_cast<std::size_t>(a)]);
      for (Eigen::Index b = 0; b < m; ++b) H(a, b) = cur.H(F[static_cast<std::size_t>(a)], F[static_cast<std::size_t>(b)]);
      D(a) = std::clamp(H(a, a), 1e-6, 1e32);
      const std::size_t k = fk(a);
      held[static_cast<std::size_t>(a)] = (x[k] <= s.lo[k] && g(a) > 0) || (x[k] >= s.hi[k] && g(a) < 0);
    }
  };
  // Minimises g^T dx + 1/2 dx^T (H + mu D) dx over the parameters not held, the held ones moved by
  // dx (0 or onto their bound).
  auto solve_free = [&](const std::vector<char>& held, const Eigen::VectorXd& dx_held, double mu,
                        Eigen::VectorXd& dx) {
    std::vector<Eigen::Index> fr;
    for (Eigen::Index a = 0; a < m; ++a)
      if (!held[static_cast<std::size_t>(a)]) fr.push_back(a);
    dx = dx_held;
    if (fr.empty()) return true;
    const auto n = static_cast<Eigen::Index>(fr.size());
    Eigen::MatrixXd A(n, n);
    Eigen::VectorXd rhs(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      rhs(i) = -g(fr[static_cast<std::size_t>(i)]) - H.row(fr[static_cast<std::size_t>(i)]).dot(dx_held);
      for (Eigen::Index j = 0; j < n; ++j) A(i, j) = H(fr[static_cast<std::size_t>(i)], fr[static_cast<std::size_t>(j)]);
      A(i, i) += mu * D(fr[static_cast<std::size_t>(i)]);
    }
    Eigen::LLT<Eigen::MatrixXd> llt(A);
    if (llt.info() != Eigen::Success) return false;
    const Eigen::VectorXd z = llt.solve(rhs);
    for (Eigen::Index i = 0; i < n; ++i) dx(fr[static_cast<std::size_t>(i)]) = z(i);
    return z.allFinite();
  };
  // The bounded LM step at damping mu, from the held set `held0`.
  auto bounded_step = [&](const std::vector<char>& held0, double mu) {
    ReducedStep r;
    r.held = held0;
    Eigen::VectorXd dx_held = Eigen::VectorXd::Zero(m);
    for (Eigen::Index pass = 0; pass <= m; ++pass) {
      if (!solve_free(r.held, dx_held, mu, r.dx)) return r;
      bool crossed = false;
      for (Eigen::Index a = 0; a < m; ++a) {
        const auto au = static_cast<std::size_t>(a);
        if (r.held[au]) continue;
        const std::size_t k = fk(a);
        const double t = x[k] + r.dx(a);
        if (t < s.lo[k] || t > s.hi[k]) {
          dx_held(a) = (t < s.lo[k] ? s.lo[k] : s.hi[k]) - x[k];
          r.held[au] = 1;
          crossed = true;
        }
      }
      if (!crossed) break;
    }
    r.ok = true;
    return r;
  };
  // KKT test: the undamped Gauss-Newton decrement on the parameters not held.
  auto kkt = [&](const std::vector<char>& held) {
    if (m == 0) return true;
    Eigen::VectorXd dx;
    if (!solve_free(held, Eigen::VectorXd::Zero(m), 0.0, dx)) return false;
    const double decrement = -g.dot(dx) - 0.5 * dx.dot(H * dx);
    return decrement <= kFunctionTol * cur.cost;
  };
  auto projected_gradient_norm = [&](const NormalEquations& ne, const Params& xx) {
    double mx = 0;
    for (int k : F) {
      const auto ku = static_cast<std::size_t>(k);
      const double t = std::clamp(xx[ku] - ne.g(k), s.lo[ku], s.hi[ku]);
      mx = std::max(mx, std::abs(xx[ku] - t));
    }
    return mx;
  };
  std::vector<char> held;
  load(held);
  if (m == 0 || projected_gradient_norm(cur, x) <= kGradientTol || kkt(held)) {
    converged = true;
    why = m == 0 ? "no free parameter" : "first-order optimality (KKT) at the start";
  }
  while (!converged && iterations < opt.max_iterations) {
    ++iterations;
    ReducedStep rs = bounded_step(held, 1.0 / radius);
    Params xn = x;
    double xnorm = 0;
    Eigen::VectorXd step = Eigen::VectorXd::Zero(m);
    if (rs.ok) {
      for (Eigen::Index a = 0; a < m; ++a) {
        const std::size_t k = fk(a);
        const double t = x[k] + rs.dx(a);
        // A parameter put on its bound lands on it exactly (the held test compares with it).
        xn[k] = t <= s.lo[k] ? s.lo[k] : (t >= s.hi[k] ? s.hi[k] : t);
        step(a) = xn[k] - x[k];
        xnorm += x[k] * x[k];
      }
    }
    if (!rs.ok || !step.allFinite()) {
      radius /= decrease_factor;
      decrease_factor *= 2;
      if (radius < 1e-32) converged = true, why = "trust region radius below 1e-32";
      continue;
    }
    double model_decrease = -(g.dot(step) + 0.5 * step.dot(H * step));
    if (!(model_decrease > 0)) {
      // Putting parameters on their bound made the model predict no decrease: take the step from
      // the first solve, cut at the first bound it meets (a convex model decreases along it).
      std::vector<char> h0 = held;
      Eigen::VectorXd dx;
      if (solve_free(h0, Eigen::VectorXd::Zero(m), 1.0 / radius, dx)) {
        double t = 1.0;
        for (Eigen::Index a = 0; a < m; ++a) {
          const std::size_t k = fk(a);
          if (dx(a) < 0 && x[k] + dx(a) < s.lo[k]) t = std::min(t, (s.lo[k] - x[k]) / dx(a));
          if (dx(a) > 0 && x[k] + dx(a) > s.hi[k]) t = std::min(t, (s.hi[k] - x[k]) / dx(a));
        }
        for (Eigen::Index a = 0; a < m; ++a) {
          const std::size_t k = fk(a);
          xn[k] = std::clamp(x[k] + t * dx(a), s.lo[k], s.hi[k]);
          step(a) = xn[k] - x[k];
        }
        model_decrease = -(g.dot(step) + 0.5 * step.dot(H * step));
      }
    }
    if (step.norm() <= kParameterTol * (std::sqrt(xnorm) + kParameterTol)) {
      converged = true;
      why = "parameter tolerance";
      break;
    }
    if (model_decrease >= 0 && model_decrease <= kFunctionTol * cur.cost && radius >= 1e4) {
      // The quadratic model predicts a relative decrease below the function tolerance, with the trust
      // region at least as wide as at the start (so not a shrunken step): no step can lower the cost
      // measurably (at 1e6 samples the rounding of the cost sum is ~1e-13 relative, and trial steps
      // only chase it), so this is convergence without evaluating the trial point.
      converged = true;
      why = "predicted decrease below the function tolerance";
      break;
    }
    NormalEquations trial = evaluate_normal_equations(s, xn, opt.loss, with_qo);
    const double change = cur.cost - trial.cost;
    const double rho = model_decrease > 0 ? change / model_decrease : -1.0;
    // Ceres' function tolerance is tested on every candidate, accepted or not: a change of the
    // cost below 1e-14 relative is convergence (at 1e6 samples the rounding of the cost sum is of
    // that order, so further steps only chase it).
    if (std::isfinite(trial.cost) && std::abs(change) <= kFunctionTol * cur.cost) {
      if (change > 0) x = xn, cur = trial, load(held);
      converged = true;
      why = "function tolerance";
      break;
    }
    if (std::isfinite(trial.cost) && rho > 1e-3) {
      x = xn;
      cur = trial;
      load(held);
      radius = std::min(1e16, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)));
      decrease_factor = 2.0;
      if (projected_gradient_norm(cur, x) <= kGradientTol) converged = true, why = "gradient tolerance";
      else if (kkt(held)) converged = true, why = "first-order optimality (KKT on the free parameters)";
    } else {
      radius /= decrease_factor;
      decrease_factor *= 2;
      if (radius < 1e-32) converged = true, why = "trust region radius below 1e-32";
    }
  }
  s.p = x;
  res.final_cost = cur.cost;
  res.iterations = iterations;
  res.status = converged ? FitStatus::kConverged : FitStatus::kNoConvergence;
  int on_bound = 0;
  for (char h : held) on_bound += h != 0;
  res.message = fmt::format(
      "Levenberg-Marquardt (one pass per iteration): {} iterations, cost {:.6g} -> {:.6g}, {}{}", iterations,
      res.initial_cost, res.final_cost, why,
      on_bound ? fmt::format(" ({} parameter{} held on a bound)", on_bound, on_bound > 1 ? "s" : "") : std::string());
}

}  // namespace

namespace {
// Ceres' LM on the residual chunks (FrictionSolver::kCeres), from s.p.
void solve_ceres(FitState& s, const FrictionFitOptions& opt, const StatusArray& st_solve, FrictionFitResult& res) {
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem prob(po);
  add_friction_residuals(prob, s, s.p, opt.loss, st_solve);
  ceres::Solver::Options so;
  // 10 parameters: the normal equations are 10 x 10 whatever the number of samples.
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-14;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &prob, &sum);
  res.initial_cost = sum.initial_cost;
  res.final_cost = sum.final_cost;
  res.iterations = static_cast<int>(sum.iterations.size());
  res.message = sum.BriefReport();
  if (sum.termination_type == ceres::CONVERGENCE)
    res.status = FitStatus::kConverged;
  else if (sum.termination_type == ceres::NO_CONVERGENCE)
    res.status = FitStatus::kNoConvergence;
  else
    throw ComputationError("friction refinement failed: " + sum.message);
}
}  // namespace

void solve_friction(FitState& s, const FrictionFitOptions& opt, FrictionFitResult& res) {
  if (!opt.refine) {
    res.status = FitStatus::kInitialGuessOnly;
    res.message = "refinement skipped (initial guess only)";
    return;
  }
  // q_o free is rank-deficient: keep it constant in the solve (the diagnosis reports it).
  auto st_solve = s.status;
  if (opt.free_q_o) st_solve[kQo] = Identifiability::kFixed;
  if (opt.solver == FrictionSolver::kFused) {
    solve_fused(s, opt, st_solve, res);
    if (res.status != FitStatus::kNoConvergence) return;
    // Guard: the one-pass LM stopped at its iteration limit. Ceres' LM goes on from its end point,
    // so the result is never worse than the one-pass LM's; the result and a warning say so. With
    // the active set the one-pass LM converges on its own on the logs of the tests (the TIAGo log
    // of data/real included, where it used to crawl with tau_s+ on its bound); this is for a
    // problem where it still would not, with a lower --max-iterations for instance.
    const double initial = res.initial_cost;
    const int fused_iterations = res.iterations;
    const std::string fused_message = res.message;
    solve_ceres(s, opt, st_solve, res);
    res.initial_cost = initial;
    res.fallback_iterations = res.iterations;
    res.iterations += fused_iterations;
    res.message = fmt::format("{}; then Ceres from its end point: {}", fused_message, res.message);
    res.warnings.push_back(fmt::format(
        "the one-pass Levenberg-Marquardt did not converge in {} iterations; Ceres went on from its end point "
        "({} more iterations)",
        fused_iterations, res.fallback_iterations));
    return;
  }
  solve_ceres(s, opt, st_solve, res);
}

}  // namespace teletune::ident::detail
