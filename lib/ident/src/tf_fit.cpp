#include "teletune/ident/tf_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <type_traits>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "teletune/core/error.hpp"
#include "streaming_lsq.hpp"

namespace teletune::ident {
namespace {

constexpr double kMinRate = 1e-6;  // lower bound on p, a1, a0 (keeps the model stable)

inline double scalar_of(double v) { return v; }
template <class S, int N>
double scalar_of(const ceres::Jet<S, N>& v) {
  return v.a;
}

/// Matrix exponential by scaling and squaring with a degree-18 Taylor series (norm <= 1/2
/// after scaling: truncation below 1e-22). Templated so Ceres' Jets differentiate through it.
template <class T, int M>
Eigen::Matrix<T, M, M> expm(const Eigen::Matrix<T, M, M>& X) {
  double norm = 0;
  for (int i = 0; i < M; ++i) {
    double row = 0;
    for (int j = 0; j < M; ++j) row += std::abs(scalar_of(X(i, j)));
    norm = std::max(norm, row);
  }
  const int s = norm > 0.5 ? static_cast<int>(std::ceil(std::log2(norm / 0.5))) : 0;
  const Eigen::Matrix<T, M, M> A = X * T(std::ldexp(1.0, -s));
  Eigen::Matrix<T, M, M> E = Eigen::Matrix<T, M, M>::Identity();
  Eigen::Matrix<T, M, M> term = E;
  for (int k = 1; k <= 18; ++k) {
    term = (term * A) * T(1.0 / k);
    E += term;
  }
  for (int i = 0; i < s; ++i) E = (E * E).eval();
  return E;
}

/// ZOH discretisation of the parameter vector (order 1: {K, p}; order 2: {b1, b0, a1, a0}).
template <class T, int N>
void discretise(const T* q, double Ts, Eigen::Matrix<T, N, N>& Ad, Eigen::Matrix<T, N, 1>& Bd,
                Eigen::Matrix<T, 1, N>& C) {
  Eigen::Matrix<T, N + 1, N + 1> M = Eigen::Matrix<T, N + 1, N + 1>::Zero();
  if constexpr (N == 1) {
    M(0, 0) = -q[1] * Ts;  // A = -p
    M(0, 1) = q[0] * Ts;   // B = K
    C(0, 0) = T(1.0);
  } else if constexpr (N == 2) {
    // Controllable canonical form: A = [0 1; -a0 -a1], B = [0; 1], C = [b0 b1].
    M(0, 1) = T(Ts);
    M(1, 0) = -q[3] * Ts;
    M(1, 1) = -q[2] * Ts;
    M(1, 2) = T(Ts);
    C(0, 0) = q[1];
    C(0, 1) = q[0];
  } else {
    // q = {b2, b1, b0, a2, a1, a0}: A = [0 1 0; 0 0 1; -a0 -a1 -a2], B = [0; 0; 1], C = [b0 b1 b2].
    M(0, 1) = T(Ts);
    M(1, 2) = T(Ts);
    M(2, 0) = -q[5] * Ts;
    M(2, 1) = -q[4] * Ts;
    M(2, 2) = -q[3] * Ts;
    M(2, 3) = T(Ts);
    C(0, 0) = q[2];
    C(0, 1) = q[1];
    C(0, 2) = q[0];
  }
  const Eigen::Matrix<T, N + 1, N + 1> E = expm<T, N + 1>(M);
  Ad = E.template topLeftCorner<N, N>();
  Bd = E.template topRightCorner<N, 1>();
}

/// Ends a solve at the end of the iteration in which SIGINT/SIGTERM arrived (the caller then
/// reports the interrupt).
class StopOnInterrupt final : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return interrupt_signal() != 0 ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

/// Output-error residuals r[k] = C x[k] - y[k] of the ZOH model, with the Jacobian by forward-mode
/// automatic differentiation (ceres::Jet) streamed through the state recursion, and handed to
/// Ceres compressed: the rows (J_k, r_k) are folded as they come into a running Householder QR
/// (blocks of 1024 rows stacked under the current R), so with J = Q1 R the cost function returns
/// the 2N + 1 residuals [Q1^T r; |P r|] with Jacobian [R; 0] (P = I - Q1 Q1^T, P J = 0). They
/// have exactly the cost, gradient J^T r and normal matrix J^T J of the n raw residuals, so the
/// same Levenberg-Marquardt steps, at O(1) memory: a dense n x 2N Jacobian in Ceres (320 MB at
/// 1e7 samples, copied, zeroed and factorised on every evaluation) was most of the time and
/// memory of a fit on a long log.
template <int N>
class OeCost final : public ceres::CostFunction {
 public:
  static constexpr int kParams = 2 * N;
  static constexpr int kCompressed = kParams + 1;
  OeCost(const double* u, const double* y, std::size_t n, double Ts, int delay)
      : u_(u), y_(y), n_(n), Ts_(Ts), delay_(delay), compressed_(n > static_cast<std::size_t>(kCompressed)) {
    set_num_residuals(compressed_ ? kCompressed : static_cast<int>(n));
    mutable_parameter_block_sizes()->push_back(kParams);
  }

  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    const bool want_jac = jac && jac[0];
    if (!compressed_) {
      if (want_jac)
        simulate_with_gradient(params[0], [&](std::size_t k, double out, const double* grad) {
          r[k] = out - y_[k];
          for (int i = 0; i < kParams; ++i) jac[0][k * kParams + static_cast<std::size_t>(i)] = grad[i];
        });
      else
        simulate(params[0], [&](std::size_t k, double out) { r[k] = out - y_[k]; });
      return true;
    }
    if (!want_jac) {  // cost only: any residuals with the same sum of squares
      double ss = 0;
      simulate(params[0], [&](std::size_t k, double out) {
        const double e = out - y_[k];
        ss += e * e;
      });
      r[0] = std::sqrt(ss);
      for (int i = 1; i < kCompressed; ++i) r[i] = 0.0;
      return true;
    }
    constexpr int kBlock = 1024;
    using Block = Eigen::Matrix<double, Eigen::Dynamic, kParams>;
    Block M = Block::Zero(kParams + kBlock, kParams);  // rows 0..kParams-1: the current R
    Eigen::VectorXd z = Eigen::VectorXd::Zero(kParams + kBlock);
    double rest = 0;  // |P r|^2 so far
    int rows = 0;
    auto fold = [&] {
      const auto m = static_cast<Eigen::Index>(kParams + rows);
      Eigen::Ref<Block> top = M.topRows(m);
      Eigen::HouseholderQR<Eigen::Ref<Block>> qr(top);  // in place
      auto zm = z.head(m);
      zm.applyOnTheLeft(qr.householderQ().adjoint());
      rest += zm.tail(m - kParams).squaredNorm();
      M.topRows(kParams) = M.topRows(kParams).template triangularView<Eigen::Upper>().toDenseMatrix();
      rows = 0;
    };
    simulate_with_gradient(params[0], [&](std::size_t k, double out, const double* grad) {
      const auto row = static_cast<Eigen::Index>(kParams + rows);
      for (int i = 0; i < kParams; ++i) M(row, i) = grad[i];
      z(row) = out - y_[k];
      if (++rows == kBlock) fold();
    });
    if (rows > 0) fold();
    for (int i = 0; i < kParams; ++i) r[i] = z(i);
    r[kParams] = std::sqrt(rest);
    for (int a = 0; a < kParams; ++a)
      for (int b = 0; b < kParams; ++b) jac[0][a * kParams + b] = M(a, b);
    for (int b = 0; b < kParams; ++b) jac[0][kParams * kParams + b] = 0.0;
    return true;
  }

 private:
  /// Runs the model over the log, calling out(k, C x[k], d(C x[k])/dq) for each sample. The
  /// discretisation's derivatives come from Jets (once per call); the state recursion carries the
  /// sensitivities S = dx/dq by hand on doubles,
  ///   S[k+1] = Ad S[k] + (dAd/dq) x[k] + (dBd/dq) u[k],   d(C x)/dq = C S + (dC/dq) x,
  /// the same derivatives as Jets through the recursion, in plain loops (Jets of Eigen
  /// expressions per sample were most of the compile time, and 40x slower under AddressSanitizer).
  template <class Out>
  void simulate_with_gradient(const double* q, Out&& out) const {
    using Jet = ceres::Jet<double, kParams>;
    Jet p[kParams];
    for (int i = 0; i < kParams; ++i) {
      p[i] = Jet(q[i]);
      p[i].v[i] = 1.0;
    }
    Eigen::Matrix<Jet, N, N> AdJ;
    Eigen::Matrix<Jet, N, 1> BdJ;
    Eigen::Matrix<Jet, 1, N> CJ;
    discretise<Jet, N>(p, Ts_, AdJ, BdJ, CJ);
    double Ad[N][N], dAd[kParams][N][N], Bd[N], dBd[kParams][N], C[N], dC[kParams][N];
    for (int i = 0; i < N; ++i) {
      Bd[i] = BdJ(i).a;
      C[i] = CJ(i).a;
      for (int j = 0; j < N; ++j) Ad[i][j] = AdJ(i, j).a;
      for (int m = 0; m < kParams; ++m) {
        dBd[m][i] = BdJ(i).v[m];
        dC[m][i] = CJ(i).v[m];
        for (int j = 0; j < N; ++j) dAd[m][i][j] = AdJ(i, j).v[m];
      }
    }
    double x[N] = {}, S[N][kParams] = {}, xn[N], Sn[N][kParams], grad[kParams];
    const long d = delay_;
    for (std::size_t k = 0; k < n_; ++k) {
      double y = 0;
      for (int i = 0; i < N; ++i) y += C[i] * x[i];
      for (int m = 0; m < kParams; ++m) {
        double g = 0;
        for (int i = 0; i < N; ++i) g += C[i] * S[i][m] + dC[m][i] * x[i];
        grad[m] = g;
      }
      out(k, y, static_cast<const double*>(grad));
      const long j = static_cast<long>(k) - d;
      const double uk = j >= 0 ? u_[j] : 0.0;
      for (int i = 0; i < N; ++i) {
        double v = Bd[i] * uk;
        for (int l = 0; l < N; ++l) v += Ad[i][l] * x[l];
        xn[i] = v;
        for (int m = 0; m < kParams; ++m) {
          double s = dBd[m][i] * uk;
          for (int l = 0; l < N; ++l) s += Ad[i][l] * S[l][m] + dAd[m][i][l] * x[l];
          Sn[i][m] = s;
        }
      }
      for (int i = 0; i < N; ++i) {
        x[i] = xn[i];
        for (int m = 0; m < kParams; ++m) S[i][m] = Sn[i][m];
      }
    }
  }

  /// Runs the model over the log, calling out(k, C x[k]) for each sample.
  template <class Out>
  void simulate(const double* q, Out&& out) const {
    Eigen::Matrix<double, N, N> Ad;
    Eigen::Matrix<double, N, 1> Bd;
    Eigen::Matrix<double, 1, N> C;
    discretise<double, N>(q, Ts_, Ad, Bd, C);
    Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
    const long d = delay_;
    for (std::size_t k = 0; k < n_; ++k) {
      out(k, (C * x)(0, 0));
      const long j = static_cast<long>(k) - d;
      const double uk = j >= 0 ? u_[j] : 0.0;
      x = (Ad * x + Bd * uk).eval();
    }
  }

  const double* u_;
  const double* y_;
  std::size_t n_;
  double Ts_;
  int delay_;
  bool compressed_;
};

std::vector<double> params_of(const ContinuousTf& tf) {
  if (tf.order() == 1 && tf.num.size() == 1) return {tf.num[0], tf.den[1]};
  if (tf.order() == 2 && tf.num.size() == 2) return {tf.num[0], tf.num[1], tf.den[1], tf.den[2]};
  if (tf.order() == 3 && tf.num.size() == 3) return {tf.num[0], tf.num[1], tf.num[2], tf.den[1], tf.den[2], tf.den[3]};
  throw UsageError("only K/(s+p), (b1 s + b0)/(s^2 + a1 s + a0) and (b2 s^2 + b1 s + b0)/(s^3 + a2 s^2 + a1 s + a0) "
                   "models are supported");
}

ContinuousTf tf_of(const std::vector<double>& q) {
  if (q.size() == 2) return first_order(q[0], q[1]);
  if (q.size() == 4) return second_order(q[0], q[1], q[2], q[3]);
  return third_order(q[0], q[1], q[2], q[3], q[4], q[5]);
}

/// Roots of a real polynomial (descending coefficients, leading != 0): eigenvalues of the
/// companion matrix, each polished by two Newton steps on the polynomial.
std::vector<std::complex<double>> poly_roots(const std::vector<double>& c) {
  const int n = static_cast<int>(c.size()) - 1;
  if (n < 1) return {};
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) M(0, j) = -c[static_cast<std::size_t>(j + 1)] / c[0];
  for (int i = 1; i < n; ++i) M(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  std::vector<std::complex<double>> r;
  for (int i = 0; i < n; ++i) {
    std::complex<double> z = es.eigenvalues()(i);
    for (int it = 0; it < 2; ++it) {
      std::complex<double> p = 0, dp = 0;
      for (double a : c) {
        dp = dp * z + p;
        p = p * z + a;
      }
      if (std::abs(dp) > 0 && std::isfinite(std::abs(p / dp))) z -= p / dp;
    }
    r.push_back(z);
  }
  return r;
}

/// Order-3 output-error fit in the stable parameterisation r = {b2, b1, b0, c, a, b} with
///   s^3 + a2 s^2 + a1 s + a0 = (s + c)(s^2 + a s + b),  c, a, b > 0,
/// i.e. a2 = c + a, a1 = a c + b, a0 = b c. Every stable cubic has a real root (-c) and a stable
/// quadratic factor, so the bounds c, a, b > 0 describe exactly the stable models (the
/// coefficient bounds a_i > 0 alone do not: Routh-Hurwitz also needs a2 a1 > a0). The cost is
/// OeCost<3> in coefficients, its Jacobian mapped by dq/dr.
class FactoredThirdOrderCost final : public ceres::CostFunction {
 public:
  explicit FactoredThirdOrderCost(ceres::CostFunction* inner) : inner_(inner) {
    set_num_residuals(inner->num_residuals());
    mutable_parameter_block_sizes()->push_back(6);
  }
  bool Evaluate(double const* const* params, double* r, double** jac) const override {
    const double* x = params[0];
    const double c = x[3], a = x[4], b = x[5];
    const double q[6] = {x[0], x[1], x[2], c + a, a * c + b, b * c};
    const double* qp[] = {q};
    if (!(jac && jac[0])) return inner_->Evaluate(qp, r, nullptr);
    const auto m = static_cast<std::size_t>(num_residuals());
    std::vector<double> jq(m * 6);
    double* jqp[] = {jq.data()};
    if (!inner_->Evaluate(qp, r, jqp)) return false;
    // dq/dr: identity on b2, b1, b0; d(a2, a1, a0)/d(c, a, b) = [1 1 0; a c 1; b 0 c].
    const double D[3][3] = {{1, 1, 0}, {a, c, 1}, {b, 0, c}};
    for (std::size_t i = 0; i < m; ++i) {
      double* out = jac[0] + i * 6;
      const double* in = jq.data() + i * 6;
      for (int k = 0; k < 3; ++k) out[k] = in[k];
      for (int k = 0; k < 3; ++k) out[3 + k] = in[3] * D[0][k] + in[4] * D[1][k] + in[5] * D[2][k];
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
};

/// r = {b2, b1, b0, c, a, b} of a third-order model (c: the real root with the largest
/// magnitude, the quadratic factor by deflation). False if the model is not stable.
bool factor_third_order(const ContinuousTf& tf, std::vector<double>& x) {
  const std::vector<std::complex<double>> p = poly_roots(tf.den);
  int real = -1;
  for (int i = 0; i < 3; ++i)
    if (std::abs(p[static_cast<std::size_t>(i)].imag()) <= 1e-9 * std::abs(p[static_cast<std::size_t>(i)]) &&
        (real < 0 || std::abs(p[static_cast<std::size_t>(i)]) > std::abs(p[static_cast<std::size_t>(real)])))
      real = i;
  if (real < 0) return false;
  const double c = -p[static_cast<std::size_t>(real)].real();
  const double lead = tf.den[0];
  const double a2 = tf.den[1] / lead, a1 = tf.den[2] / lead;
  // (s^3 + a2 s^2 + a1 s + a0) / (s + c) = s^2 + (a2 - c) s + (a1 - c (a2 - c))
  const double a = a2 - c, b = a1 - c * a;
  x = {tf.num[0] / lead, tf.num[1] / lead, tf.num[2] / lead, c, a, b};
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

template <int N>
void discretise_tf(const ContinuousTf& tf, double Ts, Eigen::Matrix<double, N, N>& Ad,
                   Eigen::Matrix<double, N, 1>& Bd, Eigen::Matrix<double, 1, N>& C) {
  const std::vector<double> q = params_of(tf);
  discretise<double, N>(q.data(), Ts, Ad, Bd, C);
}

template <int N>
std::vector<double> simulate_n(const ContinuousTf& tf, const std::vector<double>& u, double Ts,
                               int delay) {
  Eigen::Matrix<double, N, N> Ad;
  Eigen::Matrix<double, N, 1> Bd;
  Eigen::Matrix<double, 1, N> C;
  discretise_tf<N>(tf, Ts, Ad, Bd, C);
  std::vector<double> y(u.size());
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
  for (std::size_t k = 0; k < u.size(); ++k) {
    y[k] = (C * x)(0, 0);
    const long j = static_cast<long>(k) - delay;
    x = (Ad * x + Bd * (j >= 0 ? u[static_cast<std::size_t>(j)] : 0.0)).eval();
  }
  return y;
}

template <int N>
std::vector<std::complex<double>> response_n(const ContinuousTf& tf,
                                             const std::vector<double>& omega, double Ts,
                                             int delay) {
  Eigen::Matrix<double, N, N> Ad;
  Eigen::Matrix<double, N, 1> Bd;
  Eigen::Matrix<double, 1, N> C;
  discretise_tf<N>(tf, Ts, Ad, Bd, C);
  using Mc = Eigen::Matrix<std::complex<double>, N, N>;
  std::vector<std::complex<double>> out;
  out.reserve(omega.size());
  for (double w : omega) {
    const std::complex<double> z = std::polar(1.0, w * Ts);
    const Mc Mz = z * Mc::Identity() - Ad.template cast<std::complex<double>>();
    const Eigen::Matrix<std::complex<double>, N, 1> v =
        Mz.partialPivLu().solve(Bd.template cast<std::complex<double>>());
    const std::complex<double> h = (C.template cast<std::complex<double>>() * v)(0, 0);
    out.push_back(h * std::polar(1.0, -w * Ts * delay));
  }
  return out;
}

bool finite_all(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

}  // namespace

ContinuousTf first_order(double K, double p) { return {{K}, {1.0, p}}; }
ContinuousTf second_order(double b1, double b0, double a1, double a0) {
  return {{b1, b0}, {1.0, a1, a0}};
}
ContinuousTf third_order(double b2, double b1, double b0, double a2, double a1, double a0) {
  return {{b2, b1, b0}, {1.0, a2, a1, a0}};
}

std::complex<double> ContinuousTf::operator()(std::complex<double> s) const {
  std::complex<double> n = 0, d = 0;
  for (double c : num) n = n * s + c;
  for (double c : den) d = d * s + c;
  return n / d;
}

double ContinuousTf::dc_gain() const {
  if (den.empty() || num.empty() || den.back() == 0) return std::numeric_limits<double>::quiet_NaN();
  return num.back() / den.back();
}

std::vector<std::complex<double>> ContinuousTf::poles() const {
  if (order() == 1) return {std::complex<double>(-den[1] / den[0], 0.0)};
  if (order() == 2) {
    const double a1 = den[1] / den[0], a0 = den[2] / den[0];
    const double disc = a1 * a1 - 4 * a0;
    if (disc < 0) {
      const double im = std::sqrt(-disc) / 2;
      return {{-a1 / 2, im}, {-a1 / 2, -im}};
    }
    // Stable evaluation of real roots.
    const double q = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));
    std::complex<double> r1 = q, r2 = q != 0 ? a0 / q : 0.0;
    if (r1.real() < r2.real()) std::swap(r1, r2);
    return {r1, r2};
  }
  if (order() == 3) {
    std::vector<std::complex<double>> r = poly_roots(den);
    for (auto& z : r)  // a real root is real (no rounding-level imaginary part)
      if (std::abs(z.imag()) <= 1e-12 * std::abs(z)) z = z.real();
    std::sort(r.begin(), r.end(), [](std::complex<double> x, std::complex<double> y) {
      return x.imag() != y.imag() ? x.imag() > y.imag() : x.real() > y.real();
    });
    return r;
  }
  throw UsageError("poles: only models of order 1 to 3 are supported");
}

double ContinuousTf::bandwidth_3db() const {
  const double inf = std::numeric_limits<double>::infinity();
  const double g0 = dc_gain();
  if (!std::isfinite(g0) || g0 == 0) return inf;
  if (order() == 1) {
    // |K/(jw+p)|^2 = (K/p)^2 / 2  <=>  w = p  (K/p is the DC gain).
    return den[1] > 0 ? den[1] : inf;
  }
  if (order() == 2) {
    // u = w^2: b0^2 + b1^2 u = (g0^2/2) ((a0 - u)^2 + a1^2 u), one positive root (product < 0).
    const double b1 = num[0], b0 = num[1], a1 = den[1], a0 = den[2];
    const double A = 0.5 * g0 * g0;
    const double B = A * (a1 * a1 - 2 * a0) - b1 * b1;
    const double Cc = A * a0 * a0 - b0 * b0;  // = -b0^2/2
    const double disc = B * B - 4 * A * Cc;
    if (disc < 0) return inf;
    const double u = (-B + std::sqrt(disc)) / (2 * A);
    return u > 0 ? std::sqrt(u) : inf;
  }
  if (order() == 3) {
    // With u = w^2, |N(jw)|^2 and |D(jw)|^2 are polynomials in u (N(s) N(-s) at s^2 = -u); the
    // band edge is the smallest positive root of P(u) = (g0^2/2) |D|^2 - |N|^2, P(0) = -b0^2/2 < 0.
    auto mag2 = [](const std::vector<double>& c) {  // coefficients of |c(jw)|^2 in u, ascending
      const std::size_t n = c.size() - 1;
      std::vector<double> asc(c.rbegin(), c.rend());  // asc[i]: coefficient of s^i
      std::vector<double> out(n + 1, 0.0);
      for (std::size_t i = 0; i <= n; ++i)
        for (std::size_t j = 0; j <= n; ++j) {
          if ((i + j) % 2) continue;
          // s^i (-s)^j = (-1)^j s^(i+j) = (-1)^j (-u)^((i+j)/2)
          const std::size_t k = (i + j) / 2;
          const double sign = ((j + k) % 2) ? -1.0 : 1.0;
          out[k] += sign * asc[i] * asc[j];
        }
      return out;
    };
    const std::vector<double> d2 = mag2(den), n2 = mag2(num);
    std::vector<double> P(d2.size(), 0.0);  // ascending in u
    for (std::size_t k = 0; k < d2.size(); ++k) P[k] = 0.5 * g0 * g0 * d2[k] - (k < n2.size() ? n2[k] : 0.0);
    const std::vector<double> Pd(P.rbegin(), P.rend());
    double best = inf;
    for (std::complex<double> z : poly_roots(Pd))
      if (std::abs(z.imag()) <= 1e-8 * std::abs(z) && z.real() > 0) best = std::min(best, z.real());
    return std::isfinite(best) ? std::sqrt(best) : inf;
  }
  throw UsageError("bandwidth: only models of order 1 to 3 are supported");
}

std::vector<double> ContinuousTf::simulate_zoh(const std::vector<double>& u, double Ts,
                                               int delay) const {
  if (order() == 3) return simulate_n<3>(*this, u, Ts, delay);
  return order() == 1 ? simulate_n<1>(*this, u, Ts, delay) : simulate_n<2>(*this, u, Ts, delay);
}

std::vector<std::complex<double>> ContinuousTf::response_zoh(const std::vector<double>& omega,
                                                             double Ts, int delay) const {
  if (order() == 3) return response_n<3>(*this, omega, Ts, delay);
  return order() == 1 ? response_n<1>(*this, omega, Ts, delay)
                      : response_n<2>(*this, omega, Ts, delay);
}

void OeFitOptions::validate() const {
  if (max_iterations < 1) throw UsageError("output-error fit: max_iterations must be >= 1");
  if (!(function_tolerance > 0) || !(parameter_tolerance > 0) || !(gradient_tolerance > 0))
    throw UsageError("output-error fit: tolerances must be positive");
}

bool arx_initial_guess(const std::vector<double>& u, const std::vector<double>& y, double Ts,
                       int delay, int order, ContinuousTf& guess) {
  if (order < 1 || order > 3) return false;
  const long n = static_cast<long>(std::min(u.size(), y.size()));
  const long first = delay + order;
  if (n - first < 4L * order) return false;
  const int cols = 2 * order;
  detail::StreamingLeastSquares lsq(cols);  // O(1) memory on a long log
  double a[6];
  for (long k = first; k < n; ++k) {
    for (int i = 1; i <= order; ++i) {
      a[i - 1] = y[static_cast<std::size_t>(k - i)];
      a[order + i - 1] = u[static_cast<std::size_t>(k - delay - i)];
    }
    lsq.add(a, y[static_cast<std::size_t>(k)]);
  }
  Eigen::Index rank = 0;
  const Eigen::VectorXd c = lsq.solve(rank);
  if (rank < cols || !c.allFinite()) return false;  // then the generic starts are used
  if (order == 1) {
    const double alpha = c(0), beta = c(1);
    if (!(alpha > 0 && alpha < 1)) return false;
    const double p = -std::log(alpha) / Ts;
    guess = first_order(beta * p / (1 - alpha), p);
    return true;
  }
  if (order == 3) {
    // Poles: roots of z^3 - c1 z^2 - c2 z - c3, each mapped by s = ln(z) / T; a real z must be in
    // (0, 1) (a negative one has no real continuous counterpart), a complex pair inside the circle.
    const std::vector<std::complex<double>> zs = poly_roots({1.0, -c(0), -c(1), -c(2)});
    std::vector<std::complex<double>> ss;
    for (std::complex<double> z : zs) {
      if (!(std::abs(z) < 1) || std::abs(z) == 0) return false;
      if (std::abs(z.imag()) <= 1e-12 * std::abs(z)) {
        if (!(z.real() > 0)) return false;
        z = z.real();
      }
      ss.push_back(std::log(z) / Ts);
    }
    // den = (s - s1)(s - s2)(s - s3), real up to rounding
    std::complex<double> e1 = 0, e2 = 0, e3 = 1;
    for (auto v : ss) e1 += v;
    e2 = ss[0] * ss[1] + ss[0] * ss[2] + ss[1] * ss[2];
    e3 = ss[0] * ss[1] * ss[2];
    const double a2 = -e1.real(), a1 = e2.real(), a0 = -e3.real();
    const double den = 1 - c(0) - c(1) - c(2);
    const double g = std::abs(den) > 1e-12 ? (c(3) + c(4) + c(5)) / den : 1.0;
    if (!std::isfinite(g) || !(a2 > 0) || !(a1 > 0) || !(a0 > 0) || !(a2 * a1 > a0)) return false;
    guess = third_order(0.0, 0.0, g * a0, a2, a1, a0);
    return true;
  }
  // y[k] = c1 y[k-1] + c2 y[k-2] + ...: poles are roots of z^2 - c1 z - c2.
  const double c1 = c(0), c2 = c(1);
  const double den = 1 - c1 - c2;
  const double g = std::abs(den) > 1e-12 ? (c(2) + c(3)) / den : 1.0;
  const double disc = c1 * c1 + 4 * c2;
  double a1, a0;
  if (disc < 0) {
    const double r = std::sqrt(-c2);
    if (!(r > 0 && r < 1)) return false;
    const double theta = std::acos(std::clamp(c1 / (2 * r), -1.0, 1.0));
    const double sigma = std::log(r) / Ts, wd = theta / Ts;
    a1 = -2 * sigma;
    a0 = sigma * sigma + wd * wd;
  } else {
    const double z1 = 0.5 * (c1 + std::sqrt(disc)), z2 = 0.5 * (c1 - std::sqrt(disc));
    if (!(z1 > 0 && z1 < 1 && z2 > 0 && z2 < 1)) return false;
    const double s1 = std::log(z1) / Ts, s2 = std::log(z2) / Ts;
    a1 = -(s1 + s2);
    a0 = s1 * s2;
  }
  if (!std::isfinite(g) || !(a1 > 0) || !(a0 > 0)) return false;
  guess = second_order(0.0, g * a0, a1, a0);
  return true;
}

OeFitResult fit_output_error_from(const std::vector<double>& u, const std::vector<double>& y,
                                  double Ts, int delay, const ContinuousTf& start,
                                  const OeFitOptions& opt) {
  opt.validate();
  if (u.size() != y.size() || u.empty())
    throw InputError({}, "output-error fit: input and output must have the same, non-zero length");
  if (u.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw UsageError(fmt::format("output-error fit: {} samples are more than Ceres can take ({}); "
                                 "fit a part of the log", u.size(), std::numeric_limits<int>::max()));
  std::vector<double> q = params_of(start);
  const int order = start.order();
  if (order == 3 && !factor_third_order(start, q))
    throw UsageError("output-error fit: the third-order starting model has no real pole");
  // Start inside the feasible (stable) region.
  for (std::size_t i = static_cast<std::size_t>(order); i < q.size(); ++i) q[i] = std::max(q[i], 10 * kMinRate);
  ceres::Problem problem;
  if (order == 3) {
    problem.AddResidualBlock(
        new FactoredThirdOrderCost(new OeCost<3>(u.data(), y.data(), u.size(), Ts, delay)), nullptr, q.data());
    for (int i = 3; i < 6; ++i) problem.SetParameterLowerBound(q.data(), i, kMinRate);
  } else if (order == 1) {
    problem.AddResidualBlock(new OeCost<1>(u.data(), y.data(), u.size(), Ts, delay), nullptr, q.data());
    problem.SetParameterLowerBound(q.data(), 1, kMinRate);
  } else {
    problem.AddResidualBlock(new OeCost<2>(u.data(), y.data(), u.size(), Ts, delay), nullptr, q.data());
    problem.SetParameterLowerBound(q.data(), 2, kMinRate);
    problem.SetParameterLowerBound(q.data(), 3, kMinRate);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = opt.function_tolerance;
  so.parameter_tolerance = opt.parameter_tolerance;
  so.gradient_tolerance = opt.gradient_tolerance;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  StopOnInterrupt stop;
  so.callbacks.push_back(&stop);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  check_interrupted();  // an interrupt ended the solve: exit 128 + signal, not a wrong result
  OeFitResult r;
  if (order == 3)
    r.tf = third_order(q[0], q[1], q[2], q[3] + q[4], q[4] * q[3] + q[5], q[5] * q[3]);
  else
    r.tf = tf_of(q);
  r.sse = 2 * summary.final_cost;
  r.iterations = static_cast<int>(summary.iterations.size());
  r.converged = summary.termination_type == ceres::CONVERGENCE;
  r.message = summary.message;
  if (!std::isfinite(r.sse) || !finite_all(q)) r.sse = std::numeric_limits<double>::infinity();
  return r;
}

OeFitResult fit_output_error(const std::vector<double>& u, const std::vector<double>& y, double Ts,
                             int delay, int order, const OeFitOptions& opt) {
  if (order < 1 || order > 3) throw UsageError("output-error fit: order must be 1, 2 or 3");
  std::vector<ContinuousTf> starts;
  ContinuousTf g;
  double gain = 1.0;
  if (arx_initial_guess(u, y, Ts, delay, order, g)) {
    starts.push_back(g);
    gain = g.dc_gain();
  }
  if (starts.empty() || opt.multi_start) {
    const double nyq = std::numbers::pi / Ts;
    for (double f : {0.05, 0.2, 0.5}) {
      const double wn = f * nyq;
      if (order == 3)  // (s + wn)(s^2 + 1.6 wn s + wn^2)
        starts.push_back(third_order(0.0, 0.0, gain * wn * wn * wn, 2.6 * wn, 2.6 * wn * wn, wn * wn * wn));
      else
        starts.push_back(order == 1 ? first_order(gain * wn, wn)
                                    : second_order(0.0, gain * wn * wn, 1.6 * wn, wn * wn));
    }
  }
  OeFitResult best;
  best.sse = std::numeric_limits<double>::infinity();
  const std::size_t m = opt.start_selection_samples;
  if (starts.size() > 1 && m > 0 && u.size() > 2 * m) {
    // Choose the basin on the first m samples, refine its optimum on all of them.
    const std::vector<double> us(u.begin(), u.begin() + static_cast<long>(m));
    const std::vector<double> ys(y.begin(), y.begin() + static_cast<long>(m));
    if (!std::all_of(us.begin(), us.end(), [&](double v) { return v == us.front(); })) {
      OeFitResult pick;
      pick.sse = std::numeric_limits<double>::infinity();
      for (const ContinuousTf& s : starts) {
        OeFitResult r = fit_output_error_from(us, ys, Ts, delay, s, opt);
        if (r.sse < pick.sse) pick = r;
      }
      if (std::isfinite(pick.sse)) starts = {pick.tf};
    }
  }
  for (const ContinuousTf& s : starts) {
    OeFitResult r = fit_output_error_from(u, y, Ts, delay, s, opt);
    if (r.sse < best.sse) best = r;
  }
  if (!std::isfinite(best.sse))
    throw ComputationError(fmt::format(
        "output-error fit of the order-{} model failed from every starting point", order));
  return best;
}

}  // namespace teletune::ident

namespace teletune::ident {

std::vector<double> oe_covariance(const std::vector<double>& u, const std::vector<double>& y, double Ts,
                                  int delay, const ContinuousTf& model) {
  const std::vector<double> q = params_of(model);
  const int k = static_cast<int>(q.size());
  if (u.size() != y.size() || u.size() <= static_cast<std::size_t>(k) + 1) return {};
  std::unique_ptr<ceres::CostFunction> cost;
  if (k == 2)
    cost = std::make_unique<OeCost<1>>(u.data(), y.data(), u.size(), Ts, delay);
  else if (k == 4)
    cost = std::make_unique<OeCost<2>>(u.data(), y.data(), u.size(), Ts, delay);
  else
    cost = std::make_unique<OeCost<3>>(u.data(), y.data(), u.size(), Ts, delay);
  const int m = cost->num_residuals();
  std::vector<double> r(static_cast<std::size_t>(m)), jac(static_cast<std::size_t>(m * k));
  const double* params[] = {q.data()};
  double* jacs[] = {jac.data()};
  if (!cost->Evaluate(params, r.data(), jacs)) return {};
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jac.data(), m, k);
  double sse = 0;
  for (double v : r) sse += v * v;  // the compressed residuals keep the sum of squares
  // Columns scaled to unit norm before the inversion (S^-1 (J S)^T (J S) S^-1 = J^T J): the
  // coefficients of an order-3 model span many decades (a0 ~ |p|^3), which J^T J's raw
  // condition number would otherwise add to the problem's own.
  Eigen::VectorXd scale = J.colwise().norm().transpose();
  for (int i = 0; i < k; ++i)
    if (!(scale(i) > 0) || !std::isfinite(scale(i))) return {};
  const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd JtJ = Js.transpose() * Js;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return {};
  const Eigen::MatrixXd Cs =
      ldlt.solve(Eigen::MatrixXd::Identity(k, k)) * (sse / static_cast<double>(u.size() - static_cast<std::size_t>(k)));
  const Eigen::MatrixXd C = scale.cwiseInverse().asDiagonal() * Cs * scale.cwiseInverse().asDiagonal();
  std::vector<double> out(static_cast<std::size_t>(k * k));
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) out[static_cast<std::size_t>(i * k + j)] = C(i, j);
  return out;
}

double delta_method_std(const ContinuousTf& model, const std::vector<double>& C,
                        const std::function<double(const ContinuousTf&)>& f) {
  const std::vector<double> q = params_of(model);
  const std::size_t k = q.size();
  if (C.size() != k * k) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> g(k);
  for (std::size_t i = 0; i < k; ++i) {
    const double h = 1e-6 * std::max(std::abs(q[i]), 1e-3);
    std::vector<double> a = q, b = q;
    a[i] += h;
    b[i] -= h;
    g[i] = (f(tf_of(a)) - f(tf_of(b))) / (2 * h);
  }
  double v = 0;
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = 0; j < k; ++j) v += g[i] * C[i * k + j] * g[j];
  return std::sqrt(std::max(0.0, v));
}

}  // namespace teletune::ident
