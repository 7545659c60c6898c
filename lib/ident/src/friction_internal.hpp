#pragma once
// Private to lib/ident: the pieces fit_friction's stages share (friction_fit.cpp orchestrates;
// friction_guess.cpp is step 1, friction_solve.cpp step 2, friction_analysis.cpp the
// identifiability/covariance verdicts, friction_validate.cpp the validation on a second log).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "teletune/ident/friction_fit.hpp"

namespace ceres {
class Problem;
}

namespace teletune::ident::detail {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSideParams = 5;  // kappa, tau_c, tau_s, alpha, eta

inline double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Robust scale: 1.4826 x median absolute deviation from zero.
inline double mad_sigma(const std::vector<double>& r) {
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
  std::vector<std::size_t> run_start;  // first sample of each motion run (cycle), increasing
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

// Least squares y ~ X b (columns of X given); returns b (NaN if singular).
Eigen::VectorXd lstsq(const Eigen::MatrixXd& X, const Eigen::VectorXd& y);

// Moving samples of `d` into the two sides (|qd| >= min_speed); counts the others in `stuck`.
void split_sides(const FrictionData& d, double min_speed, std::size_t run_offset, SideSamples& pos,
                 SideSamples& neg, std::size_t& stuck);

// Step 1 on split samples (friction_guess.cpp).
control::FrictionModel guess_from_sides(const SideSamples side[2], const SideSamples eside[2],
                                        bool elastic, const FrictionFitOptions& opt);

// (6.13) lines on the split samples (fit_simple_friction on the sides concatenated, no copy).
control::FrictionModel simple_from_sides(const SideSamples side[2], double qd_threshold_simple);

double& side_param(control::FrictionModel& m, int p);

using Params = std::array<double, kNumFrictionParams>;
using StatusArray = std::array<Identifiability, kNumFrictionParams>;

// What the stages of fit_friction share: the samples of each side (elastic log merged), the
// parameters, their bounds and their identifiability so far.
struct FitState {
  SideSamples side[2];
  bool has[2] = {false, false};
  Params p{}, lo{}, hi{};
  StatusArray status{};
  std::array<std::string, kNumFrictionParams> reason{};
  double loss_scale = 0;
  // model - measured on the samples of the sides with data, at parameters pp.
  std::vector<double> residuals_at(const Params& pp) const;
};

// Step 2 (friction_solve.cpp): the chunked residual blocks of every side with data, parameters
// `pp` (bounded by st.lo/hi, constant where `st` says so).
void add_friction_residuals(ceres::Problem& prob, const FitState& s, Params& pp, RobustLoss loss,
                            const StatusArray& st);
// Runs the refinement (or records that it was skipped) into s.p and res.
void solve_friction(FitState& s, const FrictionFitOptions& opt, FrictionFitResult& res);

// After the solve and the post-fit Stribeck coverage check (friction_analysis.cpp): residual
// statistics, rank, inertia confounding, standard deviations and the verdicts, into res.
void analyse_friction_fit(FitState& s, const FrictionFitOptions& opt, FrictionFitResult& res);

}  // namespace teletune::ident::detail
