// QpSolver (Goldfarb-Idnani dual active set) checked three ways on seeded random problems:
// KKT conditions evaluated directly, the optimum of NLopt SLSQP (an independent SQP method), and
// warm/cold solves agreeing. Tolerances: KKT residuals 1e-8 (scaled), |x - x_nlopt| <= 1e-5
// (SLSQP's accuracy), objective agreement 1e-8 relative.
#include <gtest/gtest.h>
#include <nlopt.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "teletune/control/qp.hpp"

using teletune::control::QpConfig;
using teletune::control::QpResult;
using teletune::control::QpSolver;
using teletune::control::QpStatus;

namespace {

constexpr double kInf = QpSolver::kInf;

struct Problem {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, lb, ub, lbA, ubA;
};

// Random feasible problem: constraints built around a random point x0 (which satisfies them), a
// mix of infinite sides, equalities and rows likely to be active.
Problem random_problem(std::mt19937& rng, int n, int m, bool allow_equalities) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Problem p;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = N(rng);
  p.H = M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  p.g.resize(n);
  for (int i = 0; i < n; ++i) p.g(i) = 3.0 * N(rng);
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) x0(i) = 0.5 * N(rng);
  p.lb.resize(n);
  p.ub.resize(n);
  for (int i = 0; i < n; ++i) {
    p.lb(i) = U(rng) < 0.2 ? -kInf : x0(i) - U(rng);
    p.ub(i) = U(rng) < 0.2 ? kInf : x0(i) + U(rng);
  }
  p.A.resize(m, n);
  p.lbA.resize(m);
  p.ubA.resize(m);
  int n_eq = 0;
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) p.A(j, i) = N(rng);
    const double ax = p.A.row(j).dot(x0);
    const double r = U(rng);
    if (allow_equalities && r < 0.1 && n_eq < n - 1) {
      p.lbA(j) = p.ubA(j) = ax;
      ++n_eq;
    } else if (r < 0.55) {
      p.lbA(j) = -kInf;
      p.ubA(j) = ax + 0.3 * U(rng);
    } else if (r < 0.8) {
      p.lbA(j) = ax - 0.3 * U(rng);
      p.ubA(j) = kInf;
    } else {
      p.lbA(j) = ax - 0.5 * U(rng);
      p.ubA(j) = ax + 0.5 * U(rng);
    }
  }
  return p;
}

void load(QpSolver& qp, const Problem& p) {
  qp.H() = p.H;
  qp.g() = p.g;
  qp.lb() = p.lb;
  qp.ub() = p.ub;
  qp.A() = p.A;
  qp.lbA() = p.lbA;
  qp.ubA() = p.ubA;
}

double objective(const Problem& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(p.H * x) + p.g.dot(x);
}

// Direct KKT check of (x, lambda_bounds, lambda_A); returns the largest scaled violation.
double kkt_violation(const Problem& p, const QpSolver& qp) {
  const Eigen::VectorXd& x = qp.x();
  const Eigen::VectorXd& lb = qp.lambda_bounds();
  const Eigen::VectorXd& la = qp.lambda_A();
  const double scale = 1.0 + p.g.lpNorm<Eigen::Infinity>() + p.H.lpNorm<Eigen::Infinity>() * x.lpNorm<Eigen::Infinity>();
  double v = 0.0;
  // stationarity
  const Eigen::VectorXd grad = p.H * x + p.g + p.A.transpose() * la + lb;
  v = std::max(v, grad.lpNorm<Eigen::Infinity>() / scale);
  // primal feasibility
  for (int i = 0; i < x.size(); ++i) {
    v = std::max(v, p.lb(i) - x(i));
    v = std::max(v, x(i) - p.ub(i));
  }
  const Eigen::VectorXd ax = p.A * x;
  for (int j = 0; j < ax.size(); ++j) {
    const double s = p.A.row(j).norm() + 1e-300;
    v = std::max(v, (p.lbA(j) - ax(j)) / s);
    v = std::max(v, (ax(j) - p.ubA(j)) / s);
  }
  // dual sign and complementarity: lambda > 0 only at the upper side, < 0 only at the lower side
  for (int i = 0; i < x.size(); ++i) {
    if (lb(i) > 0) v = std::max(v, lb(i) * std::fabs(p.ub(i) - x(i)) / scale);
    if (lb(i) < 0) v = std::max(v, -lb(i) * std::fabs(x(i) - p.lb(i)) / scale);
  }
  for (int j = 0; j < ax.size(); ++j) {
    if (la(j) > 0) v = std::max(v, la(j) * std::fabs(p.ubA(j) - ax(j)) / scale);
    if (la(j) < 0) v = std::max(v, -la(j) * std::fabs(ax(j) - p.lbA(j)) / scale);
  }
  return v;
}

// ---- NLopt SLSQP reference ----
struct RowData {
  const Problem* p;
  int j;
  double sign;  // +1: a x - u <= 0, -1: l - a x <= 0
};

double nl_objective(unsigned n, const double* x, double* grad, void* data) {
  const Problem& p = *static_cast<const Problem*>(data);
  Eigen::Map<const Eigen::VectorXd> xv(x, n);
  const Eigen::VectorXd hx = p.H * xv;
  if (grad)
    for (unsigned i = 0; i < n; ++i) grad[i] = hx(i) + p.g(i);
  return 0.5 * xv.dot(hx) + p.g.dot(xv);
}

double nl_row(unsigned n, const double* x, double* grad, void* data) {
  const RowData& r = *static_cast<const RowData*>(data);
  Eigen::Map<const Eigen::VectorXd> xv(x, n);
  const double ax = r.p->A.row(r.j).dot(xv);
  if (grad)
    for (unsigned i = 0; i < n; ++i) grad[i] = r.sign * r.p->A(r.j, i);
  if (r.sign > 0) return ax - r.p->ubA(r.j);
  if (r.sign < 0) return r.p->lbA(r.j) - ax;
  return 0.0;
}

double nl_eq(unsigned n, const double* x, double* grad, void* data) {
  const RowData& r = *static_cast<const RowData*>(data);
  Eigen::Map<const Eigen::VectorXd> xv(x, n);
  if (grad)
    for (unsigned i = 0; i < n; ++i) grad[i] = r.p->A(r.j, i);
  return r.p->A.row(r.j).dot(xv) - r.p->ubA(r.j);
}

bool solve_nlopt(const Problem& p, Eigen::VectorXd& x) {
  const int n = static_cast<int>(p.g.size());
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(n));
  nlopt_set_min_objective(opt, nl_objective, const_cast<Problem*>(&p));
  std::vector<double> lb(n), ub(n);
  for (int i = 0; i < n; ++i) {
    lb[i] = std::isfinite(p.lb(i)) ? p.lb(i) : -HUGE_VAL;
    ub[i] = std::isfinite(p.ub(i)) ? p.ub(i) : HUGE_VAL;
  }
  nlopt_set_lower_bounds(opt, lb.data());
  nlopt_set_upper_bounds(opt, ub.data());
  std::vector<RowData> rows;
  rows.reserve(2 * p.A.rows());
  for (int j = 0; j < p.A.rows(); ++j) {
    if (p.lbA(j) == p.ubA(j)) {
      rows.push_back({&p, j, 0.0});
      nlopt_add_equality_constraint(opt, nl_eq, &rows.back(), 1e-12);
      continue;
    }
    if (std::isfinite(p.ubA(j))) {
      rows.push_back({&p, j, 1.0});
      nlopt_add_inequality_constraint(opt, nl_row, &rows.back(), 1e-12);
    }
    if (std::isfinite(p.lbA(j))) {
      rows.push_back({&p, j, -1.0});
      nlopt_add_inequality_constraint(opt, nl_row, &rows.back(), 1e-12);
    }
  }
  nlopt_set_xtol_rel(opt, 1e-14);
  nlopt_set_ftol_rel(opt, 1e-15);
  nlopt_set_maxeval(opt, 20000);
  // start from the box-clipped origin
  std::vector<double> xs(n, 0.0);
  for (int i = 0; i < n; ++i) xs[i] = std::clamp(0.0, lb[i], ub[i]);
  double f = 0.0;
  const nlopt_result res = nlopt_optimize(opt, xs.data(), &f);
  nlopt_destroy(opt);
  x = Eigen::Map<Eigen::VectorXd>(xs.data(), n);
  return res > 0;
}

}  // namespace

TEST(Qp, DefaultsAndValidation) {
  QpSolver qp(3, 2);
  EXPECT_EQ(qp.n(), 3);
  EXPECT_EQ(qp.m(), 2);
  EXPECT_TRUE(qp.H().isIdentity());
  EXPECT_TRUE(std::isinf(qp.lb()(0)) && qp.lb()(0) < 0);
  EXPECT_THROW(QpSolver(0, 0), std::invalid_argument);
  EXPECT_THROW(QpSolver(2, -1), std::invalid_argument);
  QpConfig bad;
  bad.feasibility_tolerance = 0.0;
  EXPECT_THROW(QpSolver(2, 0, bad), std::invalid_argument);
  // default problem: min 1/2 |x|^2 -> 0
  const QpResult r = qp.solve();
  EXPECT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_LT(qp.x().norm(), 1e-15);
}

TEST(Qp, SimpleClosedForm) {
  // min 1/2 (x1^2 + x2^2) - x1 - x2 s.t. x1 + x2 <= 1 -> x = (0.5, 0.5), lambda = 0.5
  QpSolver qp(2, 1);
  qp.g() << -1.0, -1.0;
  qp.A() << 1.0, 1.0;
  qp.ubA()(0) = 1.0;
  const QpResult r = qp.solve();
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_NEAR(qp.x()(0), 0.5, 1e-14);
  EXPECT_NEAR(qp.x()(1), 0.5, 1e-14);
  EXPECT_NEAR(qp.lambda_A()(0), 0.5, 1e-14);
  EXPECT_NEAR(r.objective, 0.25 - 1.0, 1e-14);
}

TEST(Qp, RandomAgainstNloptAndKkt) {
  std::mt19937 rng(20240611);
  int solved = 0, compared = 0;
  double worst_kkt = 0.0, worst_dx = 0.0, worst_df = 0.0;
  int max_iter = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 7;
    const int m = static_cast<int>(rng() % 9);
    const Problem p = random_problem(rng, n, m, trial % 3 == 0);
    QpSolver qp(n, m);
    load(qp, p);
    const QpResult r = qp.solve();
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial;  // feasible by construction
    ++solved;
    max_iter = std::max(max_iter, r.iterations);
    const double kkt = kkt_violation(p, qp);
    worst_kkt = std::max(worst_kkt, kkt);
    EXPECT_LT(kkt, 1e-8) << "trial " << trial;
    EXPECT_NEAR(r.objective, objective(p, qp.x()), 1e-10 * (1.0 + std::fabs(r.objective)));
    Eigen::VectorXd xn;
    if (!solve_nlopt(p, xn)) continue;
    ++compared;
    const double dx = (xn - qp.x()).lpNorm<Eigen::Infinity>();
    const double df = (objective(p, xn) - r.objective) / (1.0 + std::fabs(r.objective));
    worst_dx = std::max(worst_dx, dx);
    worst_df = std::max(worst_df, std::fabs(df));
    EXPECT_LT(dx, 1e-5) << "trial " << trial;
    // our optimum is never worse than SLSQP's (which may be slightly infeasible)
    EXPECT_LT(df, 1e-8) << "trial " << trial;
  }
  EXPECT_EQ(solved, 400);
  EXPECT_GE(compared, 380);  // SLSQP itself may fail on a few
  std::printf("[qp] %d problems, %d compared with SLSQP: max |dx| %.3g, max rel |df| %.3g, "
              "max KKT %.3g, max iterations %d\n",
              solved, compared, worst_dx, worst_df, worst_kkt, max_iter);
}

TEST(Qp, DegenerateConstraints) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 2 + trial % 6;
    // duplicated rows, a row that is a multiple of another, and many rows through one vertex
    Problem p = random_problem(rng, n, 3, false);
    const int m = 3 + 3 + n + 1;
    Problem q = p;
    q.A.resize(m, n);
    q.lbA.resize(m);
    q.ubA.resize(m);
    q.A.topRows(3) = p.A;
    q.lbA.head(3) = p.lbA;
    q.ubA.head(3) = p.ubA;
    q.A.row(3) = p.A.row(0);  // exact duplicate
    q.lbA(3) = p.lbA(0);
    q.ubA(3) = p.ubA(0);
    q.A.row(4) = 2.5 * p.A.row(1);  // scaled duplicate
    q.lbA(4) = 2.5 * p.lbA(1);
    q.ubA(4) = 2.5 * p.ubA(1);
    q.A.row(5).setZero();  // empty row, satisfiable
    q.lbA(5) = -1.0;
    q.ubA(5) = 1.0;
    // n + 1 half-spaces through the vertex v that cut off the unconstrained minimum; the first
    // rows are rebuilt so that v satisfies them (v is feasible: the problem is feasible)
    const Eigen::VectorXd xu = -p.H.ldlt().solve(p.g);
    std::normal_distribution<double> N(0.0, 1.0);
    Eigen::VectorXd v = xu;
    for (int i = 0; i < n; ++i) v(i) += 0.3 * N(rng);
    for (int j = 0; j < 5; ++j) {
      const double av = q.A.row(j).dot(v);
      q.lbA(j) = -kInf;
      q.ubA(j) = av + (j < 3 ? 0.1 * std::fabs(N(rng)) : 0.0);
    }
    q.ubA(3) = q.ubA(0);
    q.ubA(4) = 2.5 * q.ubA(1);
    for (int k = 0; k < n + 1; ++k) {
      Eigen::RowVectorXd a(n);
      for (int i = 0; i < n; ++i) a(i) = N(rng);
      if (a.dot(xu - v) < 0) a = -a;  // xu violates a x <= a v
      q.A.row(6 + k) = a;
      q.lbA(6 + k) = -kInf;
      q.ubA(6 + k) = a.dot(v);
    }
    q.lb.setConstant(-kInf);
    q.ub.setConstant(kInf);
    QpSolver qp(n, m);
    load(qp, q);
    const QpResult r = qp.solve();
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial;
    EXPECT_LT(kkt_violation(q, qp), 1e-8) << "trial " << trial;
    Eigen::VectorXd xn;
    if (solve_nlopt(q, xn)) {
      EXPECT_LT((xn - qp.x()).lpNorm<Eigen::Infinity>(), 1e-5) << trial;
    }
  }
}

TEST(Qp, InfeasibleReported) {
  // contradictory rows
  QpSolver qp(2, 2);
  qp.A() << 1.0, 1.0, 1.0, 1.0;
  qp.ubA()(0) = 0.0;   // x1 + x2 <= 0
  qp.lbA()(1) = 1.0;   // x1 + x2 >= 1
  EXPECT_EQ(qp.solve().status, QpStatus::kInfeasible);
  // bounds against a row
  QpSolver qb(2, 1);
  qb.lb().setConstant(0.0);
  qb.ub().setConstant(1.0);
  qb.A() << 1.0, 1.0;
  qb.lbA()(0) = 2.5;
  EXPECT_EQ(qb.solve().status, QpStatus::kInfeasible);
  // inconsistent equalities
  QpSolver qe(3, 2);
  qe.A() << 1.0, 2.0, 3.0, 2.0, 4.0, 6.0;
  qe.lbA() << 1.0, 3.0;
  qe.ubA() << 1.0, 3.0;
  EXPECT_EQ(qe.solve().status, QpStatus::kInfeasible);
  // ... and consistent but dependent ones are fine
  qe.lbA() << 1.0, 2.0;
  qe.ubA() << 1.0, 2.0;
  EXPECT_EQ(qe.solve().status, QpStatus::kOptimal);
  EXPECT_NEAR(qe.A().row(0).dot(qe.x()), 1.0, 1e-12);
  // empty row that cannot hold, and lb > ub
  QpSolver qz(2, 1);
  qz.lbA()(0) = 1.0;
  EXPECT_EQ(qz.solve().status, QpStatus::kInfeasible);
  QpSolver qi(2, 0);
  qi.lb()(1) = 1.0;
  qi.ub()(1) = 0.0;
  EXPECT_EQ(qi.solve().status, QpStatus::kInfeasible);
  // random infeasible problems: a feasible one plus a row excluding its feasible set's side
  std::mt19937 rng(99);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 7;
    Problem p = random_problem(rng, n, 4, false);
    p.lb.setConstant(-1.0);
    p.ub.setConstant(1.0);
    const int m = 5;
    p.A.conservativeResize(m, n);
    p.lbA.conservativeResize(m);
    p.ubA.conservativeResize(m);
    std::normal_distribution<double> N(0.0, 1.0);
    for (int i = 0; i < n; ++i) p.A(4, i) = N(rng);
    p.lbA(4) = p.A.row(4).lpNorm<1>() + 0.1;  // a x > max over the box
    p.ubA(4) = kInf;
    QpSolver qp(n, m);
    load(qp, p);
    EXPECT_EQ(qp.solve().status, QpStatus::kInfeasible) << "trial " << trial;
  }
}

TEST(Qp, InvalidInputAndIterationLimit) {
  QpSolver qp(2, 0);
  qp.H()(1, 0) = std::nan("");
  EXPECT_EQ(qp.solve().status, QpStatus::kInvalidInput);
  qp.H() << 1.0, 0.0, 2.0, 1.0;  // lower triangle read: not positive definite
  EXPECT_EQ(qp.solve().status, QpStatus::kInvalidInput);
  qp.H().setIdentity();
  qp.lb()(0) = QpSolver::kInf;
  EXPECT_EQ(qp.solve().status, QpStatus::kInvalidInput);

  QpConfig cfg;
  cfg.max_iterations = 1;
  QpSolver q1(3, 0, cfg);
  q1.g() << -5.0, -5.0, -5.0;
  q1.ub().setConstant(1.0);  // three active bounds need three steps
  const QpResult r = q1.solve();
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_EQ(r.iterations, 1);
}

TEST(Qp, WarmStartSameSolutionFewerIterations) {
  std::mt19937 rng(3);
  const int n = 7, m = 6;
  Problem p = random_problem(rng, n, m, false);
  QpConfig cold_cfg;
  cold_cfg.warm_start = false;
  QpSolver warm(n, m), cold(n, m, cold_cfg);
  long it_warm = 0, it_cold = 0;
  std::normal_distribution<double> N(0.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    // slowly varying linear term, as in a control loop
    for (int i = 0; i < n; ++i) p.g(i) += 0.02 * N(rng);
    load(warm, p);
    load(cold, p);
    const QpResult rw = warm.solve(), rc = cold.solve();
    ASSERT_EQ(rw.status, QpStatus::kOptimal);
    ASSERT_EQ(rc.status, QpStatus::kOptimal);
    EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-9);
    it_warm += rw.iterations;
    it_cold += rc.iterations;
  }
  EXPECT_LE(it_warm, it_cold);
  std::printf("[qp] warm start: %ld iterations over 300 solves, cold: %ld\n", it_warm, it_cold);
}
