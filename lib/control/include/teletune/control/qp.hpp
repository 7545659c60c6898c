#pragma once
// Dense strictly convex QP solver for the one-step MPC problems of (3.69) and (5.25):
//
//   minimise   1/2 x' H x + g' x
//   subject to lb  <= x   <= ub      (bounds; lb_i == ub_i fixes x_i)
//              lbA <= A x <= ubA     (general rows; lbA_j == ubA_j is an equality, one-sided rows
//                                     use -inf / +inf, i.e. A x <= b is lbA = -inf, ubA = b)
//
// H must be symmetric positive definite (only its lower triangle is read).
//
// Algorithm: the dual active-set method of Goldfarb & Idnani (Math. Programming 27, 1983), the
// method of quadprog / QuadProg++. It starts from the unconstrained minimum -H^-1 g (dual
// feasible), first adds the equalities, then repeatedly adds a violated inequality, dropping active
// ones whose multiplier would turn negative (partial steps). Each step strictly increases the dual
// objective, so it terminates; a violated constraint that can be reached by no primal or dual step
// proves the problem infeasible (reported as kInfeasible, not as an iteration limit). A constraint
// that is linearly dependent on the active set (degenerate vertex, duplicated rows) is handled by a
// pure dual step. The factorisation J = L^-T Q, R of the active set is updated by Givens rotations,
// O(n^2) per iteration.
//
// Warm start: the dual method must start from the unconstrained minimum, but it may add the violated
// constraints in any order. With warm_start on, violated constraints that were active at the
// previous solution are added first (most violated first), which in a control loop usually
// reproduces the previous active set in |active| iterations and then terminates.
//
// Real-time: all storage is allocated in the constructor for the sizes given there; solve() is
// noexcept, allocation-free and bounded by max_iterations.
#include <Eigen/Core>
#include <limits>

namespace teletune::control {

enum class QpStatus : int {
  kOptimal = 0,
  kInfeasible = 1,     ///< no x satisfies the constraints (proved by the dual method)
  kMaxIterations = 2,  ///< iteration limit reached; x() is the last (dual-feasible) iterate
  kInvalidInput = 3,   ///< NaN in the data, +inf/-inf where not allowed, lb > ub, or H not SPD
};

const char* to_string(QpStatus s) noexcept;

struct QpConfig {
  /// Iteration limit (add or drop steps); 0 means 5 (n + 2 m) + 20.
  int max_iterations = 0;
  /// A row is violated when its residual, measured as a distance (rows are normalised), is below
  /// -feasibility_tolerance [units of x]. Also the tolerance of the KKT checks in the tests.
  double feasibility_tolerance = 1e-9;
  /// A constraint is linearly dependent on the active set when the part of L^-1 a orthogonal to
  /// the active set is below this fraction of |L^-1 a|.
  double dependency_tolerance = 1e-10;
  /// Add the previously active constraints first (see the header comment).
  bool warm_start = true;
};

struct QpResult {
  QpStatus status = QpStatus::kInvalidInput;
  int iterations = 0;       ///< add/drop steps of this solve
  int active_count = 0;     ///< active constraints at exit (bounds + rows, equalities included)
  double objective = 0.0;   ///< 1/2 x'Hx + g'x at x()
  bool ok() const noexcept { return status == QpStatus::kOptimal; }
};

class QpSolver {
 public:
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  /// n >= 1 variables, m >= 0 general rows; throws std::invalid_argument naming the size or field.
  explicit QpSolver(int n, int m = 0, QpConfig config = {});

  int n() const noexcept { return n_; }
  int m() const noexcept { return m_; }
  const QpConfig& config() const noexcept { return config_; }

  // Problem data, preallocated; fill them in place before solve() (do not resize).
  // Defaults: H = I, g = 0, lb = -inf, ub = +inf, A = 0, lbA = -inf, ubA = +inf.
  Eigen::MatrixXd& H() noexcept { return H_; }
  Eigen::VectorXd& g() noexcept { return g_; }
  Eigen::VectorXd& lb() noexcept { return lb_; }
  Eigen::VectorXd& ub() noexcept { return ub_; }
  Eigen::MatrixXd& A() noexcept { return A_; }
  Eigen::VectorXd& lbA() noexcept { return lbA_; }
  Eigen::VectorXd& ubA() noexcept { return ubA_; }
  const Eigen::MatrixXd& H() const noexcept { return H_; }
  const Eigen::VectorXd& g() const noexcept { return g_; }
  const Eigen::VectorXd& lb() const noexcept { return lb_; }
  const Eigen::VectorXd& ub() const noexcept { return ub_; }
  const Eigen::MatrixXd& A() const noexcept { return A_; }
  const Eigen::VectorXd& lbA() const noexcept { return lbA_; }
  const Eigen::VectorXd& ubA() const noexcept { return ubA_; }

  /// Solves the problem currently stored. noexcept, allocation-free.
  QpResult solve() noexcept;

  /// Solution of the last solve() (the last iterate if it did not reach kOptimal).
  const Eigen::VectorXd& x() const noexcept { return x_; }
  /// Signed multipliers: H x + g + A' lambda_A + lambda_bounds = 0 at the optimum, with
  /// lambda > 0 when the upper side is active, < 0 when the lower side is, 0 when inactive.
  const Eigen::VectorXd& lambda_bounds() const noexcept { return lam_b_; }
  const Eigen::VectorXd& lambda_A() const noexcept { return lam_A_; }
  const QpResult& last_result() const noexcept { return result_; }

  /// Forget the active set used for warm starting.
  void clear_warm_start() noexcept;

 private:
  // Internal constraint k (0 <= k < 2 (n + m)): side s of bound i (k = 2 i + s) or of row j
  // (k = 2 (n + j) + s); s = 0 upper (a x <= u), s = 1 lower (a x >= l). Stored in GI form
  // nvec_k' x + c_k >= 0 with |nvec_k| = 1.
  int num_internal() const noexcept { return 2 * (n_ + m_); }
  void normal_of(int k, double* out) const noexcept;
  double residual(int k) const noexcept;  // nvec_k' x + c_k
  bool add_constraint() noexcept;         // uses d_, updates J_, R_, iq_
  void delete_constraint(int pos) noexcept;
  void compute_step(int k) noexcept;      // d_ = J' n_k, z_ = J2 d2, r_ = R^-1 d1
  bool prepare() noexcept;                // validate, normalise, Cholesky; false -> invalid
  void finish(QpStatus status, int iterations) noexcept;

  int n_;
  int m_;
  QpConfig config_;
  int max_iterations_;

  Eigen::MatrixXd H_, A_;
  Eigen::VectorXd g_, lb_, ub_, lbA_, ubA_;

  Eigen::VectorXd x_, lam_b_, lam_A_;
  QpResult result_;

  // workspace
  Eigen::MatrixXd L_, J_, R_;
  Eigen::VectorXd row_scale_;   // 1 / |A_j|, 0 for an all-zero row
  Eigen::VectorXd d_, z_, r_, u_, nvec_;
  Eigen::VectorXi active_;      // internal constraint index per active position
  Eigen::VectorXi is_equality_; // per internal constraint: 1 if part of an equality pair
  Eigen::VectorXi was_active_;  // warm start flags per internal constraint
  Eigen::VectorXi in_active_;   // current membership per internal constraint
  int iq_ = 0;                  // number of active constraints
  double R_norm_ = 1.0;
};

}  // namespace teletune::control
