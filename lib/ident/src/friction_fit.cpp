// fit_friction (thesis appendix B, 6.3.2) by stage: samples and coverage (here), step 1 the initial
// guess (friction_guess.cpp), step 2 the refinement (friction_solve.cpp), the identifiability and
// covariance verdicts (friction_analysis.cpp), step 3 the simplified model; the shared parts of
// the model and the options. Differentiation: friction_diff.cpp; validation: friction_validate.cpp.
#include "teletune/ident/friction_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "friction_internal.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/memory.hpp"

namespace teletune::ident {
namespace detail {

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
    reserve_huge(S->q, S->q.size() + n);
    reserve_huge(S->qd, S->qd.size() + n);
    reserve_huge(S->y, S->y.size() + n);
    reserve_huge(S->qdd, S->qdd.size() + n);
  }
  (void)run_offset;
  int prev = 0;
  const bool have_qdd = d.qdd.size() == d.size();
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double v = d.qd[i];
    int s = v >= min_speed ? 1 : (v <= -min_speed ? -1 : 0);
    const bool new_run = s != prev;
    prev = s;
    if (s == 0) {
      ++stuck;
      continue;
    }
    SideSamples& S = s > 0 ? pos : neg;
    if (new_run) S.run_start.push_back(S.qd.size());
    S.q.push_back(d.q[i]);
    S.qd.push_back(v);
    S.y.push_back(d.tau_f[i]);
    S.qdd.push_back(have_qdd ? d.qdd[i] : kNaN);
  }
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

std::vector<double> FitState::residuals_at(const Params& pp) const {
  std::vector<double> r;
  reserve_huge(r, side[0].qd.size() + side[1].qd.size());
  for (int s = 0; s < 2; ++s) {
    if (!has[s]) continue;
    const double* sp = &pp[static_cast<std::size_t>(s * kSideParams)];
    for (std::size_t i = 0; i < side[s].qd.size(); ++i)
      r.push_back(side_model(sp, pp[kQo], side[s].q[i], side[s].qd[i], nullptr) - side[s].y[i]);
  }
  return r;
}

}  // namespace detail

using namespace detail;

// ---------------------------------------------------------------------------------------------

std::vector<double> friction_from_log(const std::vector<double>& tau, const std::vector<double>& qdd,
                                      double inertia, const std::vector<double>& gravity,
                                      const std::vector<double>& model_torque) {
  const std::size_t n = tau.size();
  if (qdd.size() != n || (!gravity.empty() && gravity.size() != n) ||
      (!model_torque.empty() && model_torque.size() != n))
    throw std::invalid_argument("friction_from_log: column sizes differ");
  std::vector<double> f;
  reserve_huge(f, n);
  for (std::size_t i = 0; i < n; ++i) {
    double v = tau[i] - inertia * qdd[i];
    if (!gravity.empty()) v -= gravity[i];
    if (!model_torque.empty()) v -= model_torque[i];
    f.push_back(v);
  }
  return f;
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

const char* to_string(FrictionSolver s) {
  switch (s) {
    case FrictionSolver::kFused: return "fused_lm";
    case FrictionSolver::kCeres: return "ceres";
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

namespace {

// Data coverage per side: no motion in a direction, or no low-speed data for the Stribeck part.
void check_coverage(FitState& fs, const FrictionFitOptions& opt) {
  auto& p = fs.p;
  for (int s = 0; s < 2; ++s) {
    const int b = s * kSideParams;
    const char* dir = s == 0 ? "positive" : "negative";
    if (!fs.has[s]) {
      for (int k = 0; k < kSideParams; ++k) {
        fs.status[static_cast<std::size_t>(b + k)] = Identifiability::kNoData;
        fs.reason[static_cast<std::size_t>(b + k)] = fmt::format(
            "no motion in the {} direction ({} samples with |qd| >= {} rad/s, {} needed)", dir,
            fs.side[s].qd.size(), opt.min_speed, opt.min_samples);
        p[static_cast<std::size_t>(b + k)] = 0.0;
      }
      continue;
    }
    // Stribeck part: needs samples where exp(-alpha |qd|) is not negligible.
    const double alpha = p[static_cast<std::size_t>(b + 3)];
    double vmin = kInf;
    std::size_t nlow = 0;
    for (double v : fs.side[s].qd) {
      vmin = std::min(vmin, std::abs(v));
      if (alpha * std::abs(v) < 1.0) ++nlow;
    }
    if (nlow < opt.min_samples || !(alpha > 0)) {
      for (int k : {2, 3}) {
        fs.status[static_cast<std::size_t>(b + k)] = Identifiability::kNoData;
        fs.reason[static_cast<std::size_t>(b + k)] = fmt::format(
            "no data at low speed in the {} direction: {} samples with |qd| < 1/alpha = {:.4g} "
            "rad/s (slowest {:.4g} rad/s), so the Stribeck part (tau_s, alpha) is not "
            "identifiable; tau_s = tau_c is used",
            dir, nlow, alpha > 0 ? 1.0 / alpha : kInf, vmin);
      }
      p[static_cast<std::size_t>(b + 2)] = p[static_cast<std::size_t>(b + 1)];
    }
  }
}

// After a solve: the Stribeck coverage check again with the fitted alpha (a side may have too few
// samples below 1/alpha once alpha has moved), then tau_s = tau_c on every side whose Stribeck part
// has no data, as the reasons say. Returns true when a tau_s moved: the solve held it at the value of
// the starting point (check_coverage), so the fit must be redone with the tie.
bool tie_stribeck_without_data(FitState& fs, const FrictionFitOptions& opt) {
  bool moved = false;
  for (int s = 0; s < 2; ++s) {
    if (!fs.has[s]) continue;
    const int b = s * kSideParams;
    const auto ic = static_cast<std::size_t>(b + 1), is = static_cast<std::size_t>(b + 2),
               ia = static_cast<std::size_t>(b + 3);
    if (fs.status[ia] == Identifiability::kIdentified) {
      const double alpha = fs.p[ia];
      std::size_t nlow = 0;
      double vmin = kInf;
      for (double v : fs.side[s].qd) {
        vmin = std::min(vmin, std::abs(v));
        if (alpha * std::abs(v) < 1.0) ++nlow;
      }
      if (nlow < opt.min_samples) {
        for (std::size_t k : {is, ia}) {
          fs.status[k] = Identifiability::kNoData;
          fs.reason[k] = fmt::format(
              "no data at low speed in the {} direction: {} samples with |qd| < 1/alpha = {:.4g} rad/s "
              "(slowest {:.4g} rad/s), so the Stribeck part (tau_s, alpha) is not identifiable; "
              "tau_s = tau_c is used",
              s == 0 ? "positive" : "negative", nlow, alpha > 0 ? 1.0 / alpha : kInf, vmin);
        }
      }
    }
    if (fs.status[is] == Identifiability::kNoData && fs.p[is] != fs.p[ic]) {
      fs.p[is] = fs.p[ic];
      moved = true;
    }
  }
  return moved;
}

// The solver's cost 1/2 sum rt^2 (rt: the robustified residual) at fs.p on the moving samples.
double robust_cost(const FitState& fs, RobustLoss loss) {
  double c = 0;
  for (int s = 0; s < 2; ++s) {
    if (!fs.has[s]) continue;
    const double* sp = &fs.p[static_cast<std::size_t>(s * kSideParams)];
    const SideSamples& S = fs.side[s];
    for (std::size_t i = 0; i < S.qd.size(); ++i) {
      double rt = 0, w = 1;
      robustify(loss, fs.loss_scale, side_model(sp, fs.p[kQo], S.q[i], S.qd[i], nullptr) - S.y[i], rt, w);
      c += 0.5 * rt * rt;
    }
  }
  return c;
}

// Robust-loss scale from the initial residual.
double choose_loss_scale(const FitState& fs, const FrictionFitOptions& opt) {
  double scale = opt.loss_scale;
  if (!(scale > 0)) {
    // 1.4826 x the median |initial residual| (mad_sigma of residuals_at), in one pass and one buffer.
    std::vector<double> a;
    reserve_huge(a, fs.side[0].qd.size() + fs.side[1].qd.size());
    double ymax = 0;
    for (int s = 0; s < 2; ++s) {
      if (!fs.has[s]) continue;
      const double* sp = &fs.p[static_cast<std::size_t>(s * kSideParams)];
      const SideSamples& S = fs.side[s];
      for (std::size_t i = 0; i < S.qd.size(); ++i) {
        a.push_back(std::abs(side_model(sp, fs.p[kQo], S.q[i], S.qd[i], nullptr) - S.y[i]));
        ymax = std::max(ymax, std::abs(S.y[i]));
      }
    }
    const double sig = 1.4826 * median_of(std::move(a));
    // Floor: the initial guess may be exact (noise-free data); keep the loss quadratic there.
    scale = std::max(1.345 * sig, 1e-9 * std::max(ymax, 1e-12));
  }
  return scale;
}

// Physical bounds of the parameters; the start is clamped into them.
void set_bounds(FitState& fs, const FrictionFitOptions& opt) {
  auto& lo = fs.lo;
  auto& hi = fs.hi;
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
  for (std::size_t k = 0; k < fs.p.size(); ++k) fs.p[k] = std::clamp(fs.p[k], lo[k], hi[k]);
}

}  // namespace

FrictionFitResult fit_friction(const FrictionData& data, const FrictionData* elastic,
                               const FrictionFitOptions& opt) {
  if (const std::string why = opt.validate(); !why.empty())
    throw std::invalid_argument("FrictionFitOptions: " + why);
  FrictionFitResult res;
  FitState fs;
  SideSamples eside[2];
  split_sides(data, opt.min_speed, 0, fs.side[0], fs.side[1], res.samples_stuck);
  std::size_t estuck = 0;
  if (elastic) split_sides(*elastic, opt.min_speed, 1u << 30, eside[0], eside[1], estuck);
  res.samples_pos = fs.side[0].qd.size();
  res.samples_neg = fs.side[1].qd.size();
  fs.has[0] = res.samples_pos + eside[0].qd.size() >= opt.min_samples;
  fs.has[1] = res.samples_neg + eside[1].qd.size() >= opt.min_samples;
  if (!fs.has[0] && !fs.has[1])
    throw ComputationError(fmt::format(
        "no motion in the log: {} samples with qd >= {} rad/s and {} with qd <= -{} rad/s "
        "(at least {} needed in one direction)",
        res.samples_pos, opt.min_speed, res.samples_neg, opt.min_speed, opt.min_samples));

  // Step 1.
  res.initial = opt.start ? *opt.start : guess_from_sides(fs.side, eside, elastic != nullptr, opt);
  res.initial.q_o = opt.q_o;
  res.initial.qd_threshold = opt.qd_threshold;
  fs.p = to_params(res.initial);
  fs.status[kQo] = opt.free_q_o ? Identifiability::kIdentified : Identifiability::kFixed;
  if (!opt.free_q_o) fs.reason[kQo] = "fixed by --q-o (eta q_o is absorbed into tau_c, B.3)";

  // Merge the elastic log's samples into each side (they are friction samples of the same joint).
  for (int s = 0; s < 2; ++s) {
    auto& S = fs.side[s];
    const auto& E = eside[s];
    S.q.insert(S.q.end(), E.q.begin(), E.q.end());
    S.qd.insert(S.qd.end(), E.qd.begin(), E.qd.end());
    S.y.insert(S.y.end(), E.y.begin(), E.y.end());
    S.qdd.insert(S.qdd.end(), E.qdd.begin(), E.qdd.end());
  }
  check_coverage(fs, opt);
  fs.loss_scale = res.loss_scale = choose_loss_scale(fs, opt);
  set_bounds(fs, opt);

  // Step 2 and its verdicts.
  solve_friction(fs, opt, res);
  if (tie_stribeck_without_data(fs, opt) && opt.refine) {
    // Refit with tau_s (constant, no data) at the fitted tau_c: the first solve held it at the
    // starting tau_c, an offset (tau_s - tau_c) exp(-alpha |qd|) the other parameters absorbed.
    // The refit moves tau_c by a fraction of that; the tie after it leaves a second-order
    // mismatch, so final_cost is recomputed for the model handed over.
    const double initial = res.initial_cost;
    const int iterations = res.iterations, fallback = res.fallback_iterations;
    const std::string first = res.message;
    solve_friction(fs, opt, res);
    res.initial_cost = initial;
    res.iterations += iterations;
    res.fallback_iterations += fallback;
    res.message = fmt::format("{}; refit with tau_s = tau_c where the Stribeck part has no data: {}", first,
                              res.message);
    tie_stribeck_without_data(fs, opt);
    res.final_cost = robust_cost(fs, opt.loss);
  }
  analyse_friction_fit(fs, opt, res);
  res.model = from_params(fs.p, opt.qd_threshold);
  if (!opt.free_q_o) res.model.q_o = opt.q_o;

  // Step 3: simplified model (6.13) on the same samples.
  res.simple = simple_from_sides(fs.side, opt.qd_threshold_simple);
  if (res.status == FitStatus::kNoConvergence)
    res.warnings.push_back("the refinement hit the iteration limit: check the fit (--max-iterations)");
  return res;
}

}  // namespace teletune::ident
