#include "teletune/ident/friction_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "teletune/control/levant.hpp"
#include "teletune/control/linear_diff.hpp"
#include "teletune/core/error.hpp"

namespace teletune::ident {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSideParams = 5;  // kappa, tau_c, tau_s, alpha, eta

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Robust scale: 1.4826 x median absolute deviation from zero.
double mad_sigma(const std::vector<double>& r) {
  std::vector<double> a(r.size());
  std::transform(r.begin(), r.end(), a.begin(), [](double x) { return std::abs(x); });
  return 1.4826 * median_of(std::move(a));
}

// sqrt-rho robustification: rt = sign(r) sqrt(rho(r^2)) so that 1/2 sum rt^2 is the robust cost,
// and w = d rt / d r (Gauss-Newton on rt minimises the robust cost).
inline void robustify(RobustLoss loss, double c, double r, double& rt, double& w) noexcept {
  const double a = std::abs(r);
  switch (loss) {
    case RobustLoss::kNone:
      break;
    case RobustLoss::kHuber:
      if (a > c) {
        const double s = std::sqrt(2.0 * c * a - c * c);
        rt = std::copysign(s, r);
        w = c / s;
        return;
      }
      break;
    case RobustLoss::kCauchy:
      if (a > 1e-9 * c) {
        const double u = r / c;
        const double s = c * std::sqrt(std::log1p(u * u));
        rt = std::copysign(s, r);
        w = a / ((1.0 + u * u) * s);
        return;
      }
      break;
  }
  rt = r;
  w = 1.0;
}

// psi(r) = rho'(r^2) r and psi'(r) of the M-estimator, for the covariance scale.
inline void psi(RobustLoss loss, double c, double r, double& p, double& dp) noexcept {
  switch (loss) {
    case RobustLoss::kNone:
      p = r;
      dp = 1.0;
      return;
    case RobustLoss::kHuber:
      if (std::abs(r) <= c) {
        p = r;
        dp = 1.0;
      } else {
        p = std::copysign(c, r);
        dp = 0.0;
      }
      return;
    case RobustLoss::kCauchy: {
      const double u2 = r * r / (c * c);
      p = r / (1.0 + u2);
      dp = (1.0 - u2) / ((1.0 + u2) * (1.0 + u2));
      return;
    }
  }
  p = r;
  dp = 1.0;
}

// Samples of one side, in the original (signed) coordinates.
struct SideSamples {
  std::vector<double> q, qd, y, qdd;  // qdd NaN when not logged
  std::vector<std::size_t> run;  // index of the motion run (cycle) each sample belongs to
};

// (B.4) of one side and its derivatives with respect to kappa, tau_c, tau_s, alpha, eta, q_o.
inline double side_model(const double* p, double q_o, double q, double qd, double* d) noexcept {
  const double kappa = p[0], tc = p[1], ts = p[2], alpha = p[3], eta = p[4];
  const double a = std::abs(qd);
  const double E = std::exp(-alpha * a);
  if (d) {
    d[0] = qd;
    d[1] = 1.0 - E;
    d[2] = E;
    d[3] = -(ts - tc) * a * E;
    d[4] = q + q_o;
    d[5] = eta;
  }
  return tc + (ts - tc) * E + kappa * qd + eta * (q + q_o);
}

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

// Least squares y ~ X b (columns of X given); returns b (NaN if singular).
Eigen::VectorXd lstsq(const Eigen::MatrixXd& X, const Eigen::VectorXd& y) {
  if (X.rows() < X.cols()) return Eigen::VectorXd::Constant(X.cols(), kNaN);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  if (qr.rank() < X.cols()) return Eigen::VectorXd::Constant(X.cols(), kNaN);
  return qr.solve(y);
}

void split_sides(const FrictionData& d, double min_speed, std::size_t run_offset, SideSamples& pos,
                 SideSamples& neg, std::size_t& stuck) {
  // Exact sizes first: no reallocation (and no copy of 1e6-sample vectors) while filling.
  std::size_t np = 0, nn = 0;
  for (double v : d.qd) np += v >= min_speed, nn += v <= -min_speed;
  for (auto [S, n] : {std::pair<SideSamples*, std::size_t>{&pos, np}, {&neg, nn}}) {
    S->q.reserve(S->q.size() + n);
    S->qd.reserve(S->qd.size() + n);
    S->y.reserve(S->y.size() + n);
    S->qdd.reserve(S->qdd.size() + n);
    S->run.reserve(S->run.size() + n);
  }
  std::size_t run = run_offset;
  int prev = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double v = d.qd[i];
    int s = v >= min_speed ? 1 : (v <= -min_speed ? -1 : 0);
    if (s != prev) ++run;
    prev = s;
    if (s == 0) {
      ++stuck;
      continue;
    }
    SideSamples& S = s > 0 ? pos : neg;
    S.q.push_back(d.q[i]);
    S.qd.push_back(v);
    S.y.push_back(d.tau_f[i]);
    S.qdd.push_back(d.qdd.size() == d.size() ? d.qdd[i] : kNaN);
    S.run.push_back(run);
  }
}

// Step 1 for one side in mirrored coordinates v = sigma qd > 0, y' = sigma tau_f.
// Returns the side in signed (thesis) form.
control::FrictionSide guess_side(const SideSamples& S, const SideSamples* E, double sigma,
                                 double q_o, const FrictionFitOptions& opt) {
  control::FrictionSide out;
  const std::size_t n = S.qd.size();
  if (n < opt.min_samples) return out;
  std::vector<double> v(n), y(n), Q(n);
  double vmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = sigma * S.qd[i];
    y[i] = sigma * S.y[i];
    Q[i] = S.q[i] + q_o;
    vmax = std::max(vmax, v[i]);
  }
  // (B.5)-(B.6): line on the high-speed data, where exp(-alpha |qd|) ~ 0.
  std::vector<std::size_t> hi;
  for (std::size_t i = 0; i < n; ++i)
    if (v[i] >= opt.high_speed_fraction * vmax) hi.push_back(i);
  const auto nh = static_cast<Eigen::Index>(hi.size());
  double c = 0, k = 0, e = 0;
  const bool have_elastic = E && E->qd.size() >= opt.min_samples;
  // Position spread of the high-speed data: eta is estimable from it if not negligible.
  double qlo = kInf, qhi = -kInf;
  for (auto i : hi) qlo = std::min(qlo, Q[i]), qhi = std::max(qhi, Q[i]);
  const bool eta_from_residual = !have_elastic && (qhi - qlo) > 1e-6;
  for (int iter = 0; iter < (have_elastic ? 4 : 1); ++iter) {
    Eigen::MatrixXd X(nh, 2);
    Eigen::VectorXd Y(nh);
    for (Eigen::Index r = 0; r < nh; ++r) {
      const std::size_t i = hi[static_cast<std::size_t>(r)];
      X(r, 0) = 1.0;
      X(r, 1) = v[i];
      Y(r) = y[i] - e * Q[i];
    }
    Eigen::VectorXd b = lstsq(X, Y);
    if (!b.allFinite()) break;
    c = b(0);
    k = b(1);
    if (have_elastic) {
      // B.3: constant-speed sweep, tau_f - kappa qd is a straight line in q of slope eta.
      const auto ne = static_cast<Eigen::Index>(E->qd.size());
      Eigen::MatrixXd XE(ne, 2);
      Eigen::VectorXd YE(ne);
      for (Eigen::Index r = 0; r < ne; ++r) {
        const auto i = static_cast<std::size_t>(r);
        XE(r, 0) = 1.0;
        XE(r, 1) = E->q[i] + q_o;
        YE(r) = sigma * E->y[i] - k * sigma * E->qd[i];
      }
      Eigen::VectorXd be = lstsq(XE, YE);
      if (be.allFinite()) e = be(1);
    }
  }
  if (eta_from_residual) {
    // Position dependence of the residual of the line: solved jointly with the line (the fixed
    // point of alternating the two least-squares fits).
    Eigen::MatrixXd X(nh, 3);
    Eigen::VectorXd Y(nh);
    for (Eigen::Index r = 0; r < nh; ++r) {
      const std::size_t i = hi[static_cast<std::size_t>(r)];
      X(r, 0) = 1.0;
      X(r, 1) = v[i];
      X(r, 2) = Q[i];
      Y(r) = y[i];
    }
    Eigen::VectorXd b = lstsq(X, Y);
    if (b.allFinite()) c = b(0), k = b(1), e = b(2);
  }
  // Stiction: per-cycle peaks of the excess over the line near zero speed (Fig. B.8).
  const double window = opt.stiction_window > 0 ? opt.stiction_window : 0.2 * vmax;
  std::vector<double> excess(n);
  for (std::size_t i = 0; i < n; ++i) excess[i] = y[i] - c - k * v[i] - e * Q[i];
  std::vector<double> peaks;
  std::size_t cur_run = static_cast<std::size_t>(-1);
  double peak = -kInf;
  for (std::size_t i = 0; i < n; ++i) {
    if (S.run[i] != cur_run) {
      if (std::isfinite(peak)) peaks.push_back(peak);
      peak = -kInf;
      cur_run = S.run[i];
    }
    if (v[i] < window) peak = std::max(peak, excess[i]);
  }
  if (std::isfinite(peak)) peaks.push_back(peak);
  double delta = 0;
  if (!peaks.empty()) delta = median_of(peaks);
  // alpha: inverse of the speed where the excess falls to delta/e (inverse Stribeck velocity),
  // from binned medians of the excess over the window.
  double alpha = 1.0 / std::max(window, 1e-12);
  if (delta > 0) {
    constexpr int kBins = 40;
    std::vector<std::vector<double>> bins(kBins);
    for (std::size_t i = 0; i < n; ++i)
      if (v[i] < window) {
        const int b = std::min(kBins - 1, static_cast<int>(v[i] / window * kBins));
        bins[static_cast<std::size_t>(b)].push_back(excess[i]);
      }
    double prev_v = 0, prev_x = delta;
    for (int b = 0; b < kBins; ++b) {
      auto& bin = bins[static_cast<std::size_t>(b)];
      if (bin.empty()) continue;
      const double vb = (b + 0.5) * window / kBins;
      const double xb = median_of(bin);
      if (xb < delta / std::exp(1.0)) {
        const double target = delta / std::exp(1.0);
        const double t = prev_x > xb ? (prev_x - target) / (prev_x - xb) : 1.0;
        const double vs = prev_v + std::clamp(t, 0.0, 1.0) * (vb - prev_v);
        if (vs > 0) alpha = 1.0 / vs;
        break;
      }
      prev_v = vb;
      prev_x = xb;
    }
  }
  out.kappa = std::max(0.0, k);
  out.tau_c = sigma * std::max(0.0, c);
  out.tau_s = sigma * std::max(0.0, c + std::max(0.0, delta));
  out.alpha = alpha;
  out.eta = sigma * e;
  return out;
}

double& side_param(control::FrictionModel& m, int p) {
  control::FrictionSide& s = p < kSideParams ? m.positive : m.negative;
  switch (p % kSideParams) {
    case 0: return s.kappa;
    case 1: return s.tau_c;
    case 2: return s.tau_s;
    case 3: return s.alpha;
    default: return s.eta;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::vector<double> friction_from_log(const std::vector<double>& tau, const std::vector<double>& qdd,
                                      double inertia, const std::vector<double>& gravity,
                                      const std::vector<double>& model_torque) {
  const std::size_t n = tau.size();
  if (qdd.size() != n || (!gravity.empty() && gravity.size() != n) ||
      (!model_torque.empty() && model_torque.size() != n))
    throw std::invalid_argument("friction_from_log: column sizes differ");
  std::vector<double> f(n);
  for (std::size_t i = 0; i < n; ++i) {
    f[i] = tau[i] - inertia * qdd[i];
    if (!gravity.empty()) f[i] -= gravity[i];
    if (!model_torque.empty()) f[i] -= model_torque[i];
  }
  return f;
}

const char* to_string(DiffMethod m) { return m == DiffMethod::kLevant ? "levant" : "linear"; }
DiffMethod diff_method_from_string(const std::string& s) {
  if (s == "levant") return DiffMethod::kLevant;
  if (s == "linear") return DiffMethod::kLinear;
  throw std::invalid_argument(fmt::format("differentiator '{}': expected levant or linear", s));
}

namespace {
// Zero-phase linear derivative: dirty derivative forward, first-order low-pass backward.
std::vector<double> zero_phase_derivative(const std::vector<double>& f, double dt, double wp) {
  control::DirtyDerivative dd({wp, dt});
  std::vector<double> y(f.size());
  if (f.empty()) return y;
  dd.reset(f.front());
  for (std::size_t i = 0; i < f.size(); ++i) {
    dd.step(f[i]);
    y[i] = dd.derivative();
  }
  // Start the forward filter on the initial slope to shorten the transient: redo with the
  // first difference as initial state is not exposed; the backward pass smooths it anyway.
  const double wt = wp * dt;
  const double b = wt / (2.0 + wt), a = (2.0 - wt) / (2.0 + wt);  // Tustin of wp/(s+wp)
  std::vector<double> out(f.size());
  double yprev = y.back(), xprev = y.back();
  for (std::size_t k = f.size(); k-- > 0;) {
    const double o = a * yprev + b * (y[k] + xprev);
    out[k] = o;
    yprev = o;
    xprev = y[k];
  }
  return out;
}
}  // namespace

Derivatives differentiate_position(const std::vector<double>& q, const DifferentiationOptions& opt) {
  if (!(opt.dt > 0) || !std::isfinite(opt.dt))
    throw std::invalid_argument("differentiation: dt must be finite and > 0");
  Derivatives d;
  const double wp = opt.bandwidth > 0 ? opt.bandwidth : 0.1 * M_PI / opt.dt;
  std::vector<double> qd_lin = zero_phase_derivative(q, opt.dt, wp);
  std::vector<double> qdd_lin = zero_phase_derivative(qd_lin, opt.dt, wp);
  if (opt.method == DiffMethod::kLinear) {
    d.qd = std::move(qd_lin);
    d.qdd = std::move(qdd_lin);
    return d;
  }
  double L = opt.lipschitz;
  if (!(L > 0)) {
    std::vector<double> j = zero_phase_derivative(qdd_lin, opt.dt, wp);
    // Skip the filter transients at both ends; a high percentile rather than the maximum, so the
    // jerk spikes of stick-slip transitions do not set the gain (which would amplify chattering).
    const std::size_t skip = std::min<std::size_t>(j.size() / 10, static_cast<std::size_t>(5.0 / (wp * opt.dt)) + 1);
    std::vector<double> a;
    for (std::size_t i = skip; i + skip < j.size(); ++i) a.push_back(std::abs(j[i]));
    double m = 0;
    if (!a.empty()) {
      const auto at = a.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(a.size() - 1));
      std::nth_element(a.begin(), at, a.end());
      m = *at;
    }
    L = std::max(2.0 * m, 1e-6);
  }
  control::LevantConfig cfg;
  cfg.order = 2;
  cfg.lipschitz = L;
  cfg.dt = opt.dt;
  cfg.substeps = std::max(1, opt.substeps);
  auto z = control::differentiate_levant(q, cfg);
  d.qd = std::move(z[1]);
  d.qdd = std::move(z[2]);
  d.lipschitz_used = L;
  return d;
}

double stribeck_spring_torque(const control::FrictionModel& m, double q, double qd) noexcept {
  const control::FrictionSide& s = qd >= 0 ? m.positive : m.negative;
  const double p[kSideParams] = {s.kappa, s.tau_c, s.tau_s, s.alpha, s.eta};
  return side_model(p, m.q_o, q, qd, nullptr);
}

double friction_branch_gradient(const control::FrictionSide& s, double q_o, double q, double qd,
                                std::array<double, 6>& grad) noexcept {
  const double p[kSideParams] = {s.kappa, s.tau_c, s.tau_s, s.alpha, s.eta};
  return side_model(p, q_o, q, qd, grad.data());
}

const char* param_name(int p) {
  static const char* const names[kNumFrictionParams] = {
      "kappa+", "tau_c+", "tau_s+", "alpha+", "eta+", "kappa-", "tau_c-", "tau_s-", "alpha-", "eta-", "q_o"};
  return p >= 0 && p < kNumFrictionParams ? names[p] : "?";
}

std::array<double, kNumFrictionParams> to_params(const control::FrictionModel& m) {
  std::array<double, kNumFrictionParams> p{};
  control::FrictionModel c = m;
  for (int i = 0; i < 2 * kSideParams; ++i) p[static_cast<std::size_t>(i)] = side_param(c, i);
  p[kQo] = m.q_o;
  return p;
}

control::FrictionModel from_params(const std::array<double, kNumFrictionParams>& p,
                                   double qd_threshold) {
  control::FrictionModel m;
  for (int i = 0; i < 2 * kSideParams; ++i) side_param(m, i) = p[static_cast<std::size_t>(i)];
  m.q_o = p[kQo];
  m.qd_threshold = qd_threshold;
  return m;
}

const char* to_string(Identifiability s) {
  switch (s) {
    case Identifiability::kIdentified: return "identified";
    case Identifiability::kFixed: return "fixed";
    case Identifiability::kNoData: return "no_data";
    case Identifiability::kRankDeficient: return "rank_deficient";
    case Identifiability::kSpansZero: return "spans_zero";
    case Identifiability::kAtBound: return "at_bound";
  }
  return "?";
}

const char* to_string(RobustLoss l) {
  switch (l) {
    case RobustLoss::kNone: return "none";
    case RobustLoss::kHuber: return "huber";
    case RobustLoss::kCauchy: return "cauchy";
  }
  return "?";
}
RobustLoss robust_loss_from_string(const std::string& s) {
  if (s == "none") return RobustLoss::kNone;
  if (s == "huber") return RobustLoss::kHuber;
  if (s == "cauchy") return RobustLoss::kCauchy;
  throw std::invalid_argument(fmt::format("loss '{}': expected none, huber or cauchy", s));
}

const char* to_string(CovarianceMethod m) {
  switch (m) {
    case CovarianceMethod::kAuto: return "auto";
    case CovarianceMethod::kCeres: return "ceres";
    case CovarianceMethod::kNormalEquations: return "normal_equations";
  }
  return "?";
}

const char* to_string(FitStatus s) {
  switch (s) {
    case FitStatus::kConverged: return "converged";
    case FitStatus::kNoConvergence: return "no_convergence";
    case FitStatus::kInitialGuessOnly: return "initial_guess_only";
  }
  return "?";
}

std::string FrictionFitOptions::validate() const {
  auto bad = [](double x) { return !std::isfinite(x); };
  if (bad(q_o)) return "q_o must be finite [rad]";
  if (!(min_speed > 0) || bad(min_speed)) return fmt::format("min_speed must be > 0 [rad/s], got {}", min_speed);
  if (!(loss_scale >= 0) || bad(loss_scale)) return fmt::format("loss_scale must be >= 0 [N m] (0 = automatic), got {}", loss_scale);
  if (!(high_speed_fraction > 0 && high_speed_fraction < 1))
    return fmt::format("high_speed_fraction must be in (0, 1), got {}", high_speed_fraction);
  if (!(stiction_window >= 0) || bad(stiction_window)) return "stiction_window must be >= 0 [rad/s]";
  if (max_iterations < 1) return fmt::format("max_iterations must be >= 1, got {}", max_iterations);
  if (!(z_interval > 0) || bad(z_interval)) return "z_interval must be > 0";
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return "rank_tolerance must be in (0, 1)";
  if (min_samples < 6) return "min_samples must be >= 6";
  if (!(qd_threshold >= 0) || bad(qd_threshold)) return fmt::format("qd_threshold must be >= 0 [rad/s], got {}", qd_threshold);
  if (!(qd_threshold_simple >= 0) || bad(qd_threshold_simple))
    return fmt::format("qd_threshold_simple must be >= 0 [rad/s], got {}", qd_threshold_simple);
  return {};
}

double qdd_q_correlation(const std::vector<double>& q, const std::vector<double>& qdd) {
  const std::size_t n = std::min(q.size(), qdd.size());
  if (n < 3) return 0;
  double mq = 0, ma = 0;
  for (std::size_t i = 0; i < n; ++i) mq += q[i], ma += qdd[i];
  mq /= static_cast<double>(n);
  ma /= static_cast<double>(n);
  double sqq = 0, saa = 0, sqa = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = q[i] - mq, b = qdd[i] - ma;
    sqq += a * a, saa += b * b, sqa += a * b;
  }
  if (!(sqq > 0 && saa > 0)) return 0;
  return sqa / std::sqrt(sqq * saa);
}

control::FrictionModel fit_simple_friction(const FrictionData& data, double th) {
  control::FrictionModel m;
  m.qd_threshold = th;
  for (double sigma : {1.0, -1.0}) {
    double n = 0, sv = 0, svv = 0, sy = 0, svy = 0;
    for (std::size_t i = 0; i < data.size(); ++i) {
      const double v = sigma * data.qd[i];
      if (!(v > th) || v <= 0) continue;
      const double y = sigma * data.tau_f[i];
      n += 1, sv += v, svv += v * v, sy += y, svy += v * y;
    }
    double c = 0, k = 0;
    const double det = n * svv - sv * sv;
    if (n >= 2 && det > 0) {
      k = (n * svy - sv * sy) / det;
      c = (sy - k * sv) / n;
    }
    control::FrictionSide& side = sigma > 0 ? m.positive : m.negative;
    side.kappa = k;
    side.tau_c = sigma * c;
    side.tau_s = side.tau_c;
  }
  return m;
}

namespace {
control::FrictionModel guess_from_sides(const SideSamples side[2], const SideSamples eside[2],
                                        bool elastic, const FrictionFitOptions& opt) {
  control::FrictionModel m;
  m.q_o = opt.q_o;
  m.qd_threshold = opt.qd_threshold;
  m.positive = guess_side(side[0], elastic ? &eside[0] : nullptr, 1.0, opt.q_o, opt);
  m.negative = guess_side(side[1], elastic ? &eside[1] : nullptr, -1.0, opt.q_o, opt);
  return m;
}
}  // namespace

control::FrictionModel initial_friction_guess(const FrictionData& data, const FrictionData* elastic,
                                              const FrictionFitOptions& opt) {
  SideSamples side[2], eside[2];
  std::size_t stuck = 0;
  split_sides(data, opt.min_speed, 0, side[0], side[1], stuck);
  if (elastic) split_sides(*elastic, opt.min_speed, 1u << 30, eside[0], eside[1], stuck);
  return guess_from_sides(side, eside, elastic != nullptr, opt);
}

FrictionFitResult fit_friction(const FrictionData& data, const FrictionData* elastic,
                               const FrictionFitOptions& opt) {
  if (const std::string why = opt.validate(); !why.empty())
    throw std::invalid_argument("FrictionFitOptions: " + why);
  FrictionFitResult res;
  SideSamples side[2], eside[2];
  split_sides(data, opt.min_speed, 0, side[0], side[1], res.samples_stuck);
  std::size_t estuck = 0;
  if (elastic) split_sides(*elastic, opt.min_speed, 1u << 30, eside[0], eside[1], estuck);
  res.samples_pos = side[0].qd.size();
  res.samples_neg = side[1].qd.size();
  const bool has[2] = {res.samples_pos + eside[0].qd.size() >= opt.min_samples,
                       res.samples_neg + eside[1].qd.size() >= opt.min_samples};
  if (!has[0] && !has[1])
    throw ComputationError(fmt::format(
        "no motion in the log: {} samples with qd >= {} rad/s and {} with qd <= -{} rad/s "
        "(at least {} needed in one direction)",
        res.samples_pos, opt.min_speed, res.samples_neg, opt.min_speed, opt.min_samples));

  // Step 1.
  res.initial = opt.start ? *opt.start : guess_from_sides(side, eside, elastic != nullptr, opt);
  res.initial.q_o = opt.q_o;
  res.initial.qd_threshold = opt.qd_threshold;
  std::array<double, kNumFrictionParams> p = to_params(res.initial);
  std::array<Identifiability, kNumFrictionParams> status{};
  std::array<std::string, kNumFrictionParams> reason{};
  status[kQo] = opt.free_q_o ? Identifiability::kIdentified : Identifiability::kFixed;
  if (!opt.free_q_o) reason[kQo] = "fixed by --q-o (eta q_o is absorbed into tau_c, B.3)";

  // Merge the elastic log's samples into each side (they are friction samples of the same joint).
  for (int s = 0; s < 2; ++s) {
    auto& S = side[s];
    const auto& E = eside[s];
    S.q.insert(S.q.end(), E.q.begin(), E.q.end());
    S.qd.insert(S.qd.end(), E.qd.begin(), E.qd.end());
    S.y.insert(S.y.end(), E.y.begin(), E.y.end());
    S.qdd.insert(S.qdd.end(), E.qdd.begin(), E.qdd.end());
  }

  // Data coverage per side.
  for (int s = 0; s < 2; ++s) {
    const int b = s * kSideParams;
    const char* dir = s == 0 ? "positive" : "negative";
    if (!has[s]) {
      for (int k = 0; k < kSideParams; ++k) {
        status[static_cast<std::size_t>(b + k)] = Identifiability::kNoData;
        reason[static_cast<std::size_t>(b + k)] = fmt::format(
            "no motion in the {} direction ({} samples with |qd| >= {} rad/s, {} needed)", dir,
            side[s].qd.size(), opt.min_speed, opt.min_samples);
        p[static_cast<std::size_t>(b + k)] = 0.0;
      }
      continue;
    }
    // Stribeck part: needs samples where exp(-alpha |qd|) is not negligible.
    const double alpha = p[static_cast<std::size_t>(b + 3)];
    double vmin = kInf;
    std::size_t nlow = 0;
    for (double v : side[s].qd) {
      vmin = std::min(vmin, std::abs(v));
      if (alpha * std::abs(v) < 1.0) ++nlow;
    }
    if (nlow < opt.min_samples || !(alpha > 0)) {
      for (int k : {2, 3}) {
        status[static_cast<std::size_t>(b + k)] = Identifiability::kNoData;
        reason[static_cast<std::size_t>(b + k)] = fmt::format(
            "no data at low speed in the {} direction: {} samples with |qd| < 1/alpha = {:.4g} "
            "rad/s (slowest {:.4g} rad/s), so the Stribeck part (tau_s, alpha) is not "
            "identifiable; tau_s = tau_c is used",
            dir, nlow, alpha > 0 ? 1.0 / alpha : kInf, vmin);
      }
      p[static_cast<std::size_t>(b + 2)] = p[static_cast<std::size_t>(b + 1)];
    }
  }

  // Robust-loss scale from the initial residual.
  auto residuals_at = [&](const std::array<double, kNumFrictionParams>& pp) {
    std::vector<double> r;
    r.reserve(side[0].qd.size() + side[1].qd.size());
    for (int s = 0; s < 2; ++s) {
      if (!has[s]) continue;
      const double* sp = &pp[static_cast<std::size_t>(s * kSideParams)];
      for (std::size_t i = 0; i < side[s].qd.size(); ++i)
        r.push_back(side_model(sp, pp[kQo], side[s].q[i], side[s].qd[i], nullptr) - side[s].y[i]);
    }
    return r;
  };
  {
    double scale = opt.loss_scale;
    if (!(scale > 0)) {
      const double sig = mad_sigma(residuals_at(p));
      // Floor: the initial guess may be exact (noise-free data); keep the loss quadratic there.
      double ymax = 0;
      for (int s = 0; s < 2; ++s)
        for (double y : side[s].y) ymax = std::max(ymax, std::abs(y));
      scale = std::max(1.345 * sig, 1e-9 * std::max(ymax, 1e-12));
    }
    res.loss_scale = scale;
  }

  // Parameter blocks and bounds.
  std::array<double, kNumFrictionParams> lo{}, hi{};
  for (int s = 0; s < 2; ++s) {
    const int b = s * kSideParams;
    const double sg = s == 0 ? 1.0 : -1.0;
    lo[static_cast<std::size_t>(b + 0)] = 0.0, hi[static_cast<std::size_t>(b + 0)] = kInf;
    for (int k : {1, 2}) {
      lo[static_cast<std::size_t>(b + k)] = sg > 0 ? 0.0 : -kInf;
      hi[static_cast<std::size_t>(b + k)] = sg > 0 ? kInf : 0.0;
    }
    lo[static_cast<std::size_t>(b + 3)] = 0.0;
    hi[static_cast<std::size_t>(b + 3)] = 10.0 / opt.min_speed;
    lo[static_cast<std::size_t>(b + 4)] = -kInf, hi[static_cast<std::size_t>(b + 4)] = kInf;
  }
  lo[kQo] = -kInf, hi[kQo] = kInf;
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = std::clamp(p[k], lo[k], hi[k]);

  constexpr int kChunk = 4096;
  auto build = [&](ceres::Problem& prob, std::array<double, kNumFrictionParams>& pp, RobustLoss loss,
                   const std::array<Identifiability, kNumFrictionParams>& st) {
    for (int s = 0; s < 2; ++s) {
      if (!has[s]) continue;
      const auto& S = side[s];
      const int n = static_cast<int>(S.qd.size());
      for (int i0 = 0; i0 < n; i0 += kChunk) {
        const int m = std::min(kChunk, n - i0);
        auto* cost = new FrictionChunkCost(S.q.data() + i0, S.qd.data() + i0, S.y.data() + i0, m, loss,
                                           res.loss_scale);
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
      if (std::isfinite(lo[k])) prob.SetParameterLowerBound(&pp[k], 0, lo[k]);
      if (std::isfinite(hi[k])) prob.SetParameterUpperBound(&pp[k], 0, hi[k]);
    }
  };

  // Step 2: joint refinement.
  if (opt.refine) {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem prob(po);
    // q_o free is rank-deficient: keep it constant in the solve (the diagnosis below reports it).
    auto st_solve = status;
    if (opt.free_q_o) st_solve[kQo] = Identifiability::kFixed;
    build(prob, p, opt.loss, st_solve);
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
  } else {
    res.status = FitStatus::kInitialGuessOnly;
    res.message = "refinement skipped (initial guess only)";
  }

  // Post-fit coverage check of the Stribeck part with the fitted alpha.
  for (int s = 0; s < 2; ++s) {
    const int b = s * kSideParams;
    const auto ia = static_cast<std::size_t>(b + 3), is = static_cast<std::size_t>(b + 2);
    if (!has[s] || status[ia] != Identifiability::kIdentified) continue;
    const double alpha = p[ia];
    std::size_t nlow = 0;
    double vmin = kInf;
    for (double v : side[s].qd) {
      vmin = std::min(vmin, std::abs(v));
      if (alpha * std::abs(v) < 1.0) ++nlow;
    }
    if (nlow >= opt.min_samples) continue;
    for (std::size_t k : {is, ia}) {
      status[k] = Identifiability::kNoData;
      reason[k] = fmt::format(
          "no data at low speed in the {} direction: {} samples with |qd| < 1/alpha = {:.4g} rad/s "
          "(slowest {:.4g} rad/s), so the Stribeck part (tau_s, alpha) is not identifiable; "
          "tau_s = tau_c is used",
          s == 0 ? "positive" : "negative", nlow, alpha > 0 ? 1.0 / alpha : kInf, vmin);
    }
    p[is] = p[static_cast<std::size_t>(b + 1)];
  }

  // Residual statistics and the M-estimator scale: s^2 = sum psi^2 / (N - p) / mean(psi')^2.
  const std::vector<double> r = residuals_at(p);
  int n_free = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    if (status[k] == Identifiability::kIdentified) ++n_free;
  {
    double ss = 0, sp2 = 0, sdp = 0;
    for (double x : r) {
      double ps = 0, dps = 0;
      psi(opt.loss, res.loss_scale, x, ps, dps);
      ss += x * x, sp2 += ps * ps, sdp += dps;
    }
    const double N = static_cast<double>(r.size());
    res.rms_residual = N > 0 ? std::sqrt(ss / N) : 0;
    const double mdp = N > 0 ? sdp / N : 1.0;
    const double dof = std::max(1.0, N - n_free);
    res.residual_sigma = mdp > 0 ? std::sqrt(sp2 / dof) / mdp : std::sqrt(ss / dof);
    if (!opt.refine) {
      double c = 0;
      for (double x : r) {
        double rt = 0, w = 1;
        robustify(opt.loss, res.loss_scale, x, rt, w);
        c += 0.5 * rt * rt;
      }
      res.initial_cost = res.final_cost = c;
    }
  }

  // Identifiability: rank of the column-scaled J^T J (plain least squares at the solution).
  std::vector<int> free_idx;
  for (int k = 0; k < kNumFrictionParams; ++k)
    if (status[static_cast<std::size_t>(k)] == Identifiability::kIdentified) free_idx.push_back(k);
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
      if (!has[s]) continue;
      const double* sp = &p[static_cast<std::size_t>(s * kSideParams)];
      int col[6];
      for (int k = 0; k < kSideParams; ++k) col[k] = pos_in[static_cast<std::size_t>(s * kSideParams + k)];
      col[5] = pos_in[kQo];
      for (std::size_t i = 0; i < side[s].qd.size(); ++i) {
        side_model(sp, p[kQo], side[s].q[i], side[s].qd[i], d);
        const double a_i = side[s].qdd[i];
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
    Eigen::VectorXd D = JtJ.diagonal().cwiseSqrt();
    for (int j = 0; j < m; ++j) {
      const int k = free_idx[static_cast<std::size_t>(j)];
      if (!(D(j) > 0)) {
        status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        reason[static_cast<std::size_t>(k)] = "the model does not depend on it on this log (zero Jacobian column)";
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
        status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        reason[static_cast<std::size_t>(k)] = fmt::format(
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
  const std::size_t n_samples = side[0].qd.size() + side[1].qd.size();
  const bool use_ceres = opt.covariance == CovarianceMethod::kCeres ||
                         (opt.covariance == CovarianceMethod::kAuto && n_samples <= opt.covariance_max_samples);
  std::vector<int> idx;
  for (int k = 0; k < kNumFrictionParams; ++k)
    if (status[static_cast<std::size_t>(k)] == Identifiability::kIdentified) idx.push_back(k);
  if (!idx.empty() && use_ceres) {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem prob(po);
    std::array<double, kNumFrictionParams> pc = p;
    build(prob, pc, RobustLoss::kNone, status);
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
        status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        reason[static_cast<std::size_t>(k)] = "covariance is rank-deficient (ceres::Covariance failed)";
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
        status[static_cast<std::size_t>(k)] = Identifiability::kRankDeficient;
        reason[static_cast<std::size_t>(k)] = "covariance is rank-deficient (normal matrix singular)";
      }
    }
    res.covariance_method = CovarianceMethod::kNormalEquations;
  }

  // Verdicts: at a bound, interval spanning zero.
  for (int k = 0; k < kNumFrictionParams; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    if (status[ku] != Identifiability::kIdentified) continue;
    const double v = p[ku];
    const bool at_lo = std::isfinite(lo[ku]) && std::abs(v - lo[ku]) <= 1e-12 * (1 + std::abs(lo[ku]));
    const bool at_hi = std::isfinite(hi[ku]) && std::abs(v - hi[ku]) <= 1e-12 * (1 + std::abs(hi[ku]));
    if (opt.refine && (at_lo || at_hi)) {
      status[ku] = Identifiability::kAtBound;
      reason[ku] = fmt::format("ended on its physical bound {} (the data push it beyond)", at_lo ? lo[ku] : hi[ku]);
    } else if (std::isfinite(sd[ku]) && std::abs(v) <= opt.z_interval * sd[ku]) {
      status[ku] = Identifiability::kSpansZero;
      reason[ku] = fmt::format("interval {:.4g} +- {:g} x {:.3g} contains zero", v, opt.z_interval, sd[ku]);
    }
  }

  for (int k = 0; k < kNumFrictionParams; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    ParameterReport& pr = res.params[ku];
    pr.value = status[ku] == Identifiability::kNoData ? kNaN : p[ku];
    pr.std = sd[ku];
    pr.status = status[ku];
    pr.reason = reason[ku];
  }
  res.model = from_params(p, opt.qd_threshold);
  if (!opt.free_q_o) res.model.q_o = opt.q_o;

  // Step 3: simplified model (6.13) on the same samples.
  {
    FrictionData all;
    for (int s = 0; s < 2; ++s) {
      all.q.insert(all.q.end(), side[s].q.begin(), side[s].q.end());
      all.qd.insert(all.qd.end(), side[s].qd.begin(), side[s].qd.end());
      all.tau_f.insert(all.tau_f.end(), side[s].y.begin(), side[s].y.end());
    }
    res.simple = fit_simple_friction(all, opt.qd_threshold_simple);
  }
  if (res.status == FitStatus::kNoConvergence)
    res.warnings.push_back("the refinement hit the iteration limit: check the fit (--max-iterations)");
  return res;
}

FrictionValidation validate_friction(const control::FrictionModel& model,
                                     const control::FrictionModel& simple, const FrictionData& data,
                                     std::vector<double> edges) {
  FrictionValidation v;
  if (edges.empty()) {
    const double th = model.qd_threshold > 0 ? model.qd_threshold : 1e-3;
    edges = {-kInf, -1.0, -0.1, -0.01, -th, th, 0.01, 0.1, 1.0, kInf};
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  }
  if (!std::is_sorted(edges.begin(), edges.end()) || edges.size() < 2)
    throw std::invalid_argument("validate_friction: bin edges must be increasing");
  v.bins.resize(edges.size() - 1);
  for (std::size_t b = 0; b + 1 < edges.size(); ++b) v.bins[b].lo = edges[b], v.bins[b].hi = edges[b + 1];
  std::vector<double> sq(v.bins.size(), 0), sum(v.bins.size(), 0);
  double ss = 0, ssm = 0, sss = 0;
  std::size_t nm = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const double e = data.tau_f[i] - control::friction_torque(model, data.q[i], data.qd[i]);
    const double es = data.tau_f[i] - control::friction_torque_simplified(simple, data.qd[i]);
    ss += e * e;
    sss += es * es;
    v.max_abs = std::max(v.max_abs, std::abs(e));
    v.max_abs_simple = std::max(v.max_abs_simple, std::abs(es));
    if (std::abs(data.qd[i]) >= model.qd_threshold) ssm += e * e, ++nm;
    auto it = std::upper_bound(edges.begin(), edges.end(), data.qd[i]);
    if (it == edges.begin() || it == edges.end()) continue;
    const auto b = static_cast<std::size_t>(it - edges.begin() - 1);
    SpeedBin& bin = v.bins[b];
    ++bin.count;
    sq[b] += e * e;
    sum[b] += e;
    bin.max_abs = std::max(bin.max_abs, std::abs(e));
  }
  v.samples = data.size();
  const double N = static_cast<double>(std::max<std::size_t>(1, data.size()));
  v.rms = std::sqrt(ss / N);
  v.rms_simple = std::sqrt(sss / N);
  v.rms_moving = nm ? std::sqrt(ssm / static_cast<double>(nm)) : 0.0;
  for (std::size_t b = 0; b < v.bins.size(); ++b)
    if (v.bins[b].count) {
      const double c = static_cast<double>(v.bins[b].count);
      v.bins[b].rms = std::sqrt(sq[b] / c);
      v.bins[b].mean = sum[b] / c;
    }
  return v;
}

}  // namespace teletune::ident
