#include "teletune/control/smpc.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teletune::control {

namespace {
void require(bool ok, const char* field, const char* what, double got) {
  if (!ok) throw std::invalid_argument(std::string("SmpcConfig.") + field + " must be " + what + ", got " + std::to_string(got));
}
}  // namespace

Smpc::Smpc(const SmpcConfig& c) : cfg_(c), qp_(1, c.rows < 0 ? 0 : c.rows) {
  require(c.mbar > 0.0 && std::isfinite(c.mbar), "mbar", "finite and > 0", c.mbar);
  require(c.bbar >= 0.0 && std::isfinite(c.bbar), "bbar", "finite and >= 0", c.bbar);
  require(c.kbar >= 0.0 && std::isfinite(c.kbar), "kbar", "finite and >= 0", c.kbar);
  require(c.K >= 0.0 && std::isfinite(c.K), "K", "finite and >= 0", c.K);
  require(c.phi > 0.0 && std::isfinite(c.phi), "phi", "finite and > 0", c.phi);
  require(c.T > 0.0 && std::isfinite(c.T), "T", "finite and > 0", c.T);
  require(c.Q > 0.0 && std::isfinite(c.Q), "Q", "finite and > 0", c.Q);
  require(!std::isnan(c.v_low) && !std::isnan(c.v_high) && c.v_low <= c.v_high, "v_low", "<= v_high", c.v_low);
  require(c.rows >= 0, "rows", ">= 0", c.rows);
  qp_.H()(0, 0) = 2.0 * c.Q;
  set_box(c.v_low, c.v_high);
}

bool Smpc::set_row(int i, double a, double A_low, double A_high) noexcept {
  if (i < 0 || i >= cfg_.rows || !std::isfinite(a) || std::isnan(A_low) || std::isnan(A_high) || A_low > A_high)
    return false;
  qp_.A()(i, 0) = a;
  qp_.lbA()(i) = A_low;
  qp_.ubA()(i) = A_high;
  return true;
}

bool Smpc::set_box(double v_low, double v_high) noexcept {
  if (std::isnan(v_low) || std::isnan(v_high) || v_low > v_high) return false;
  cfg_.v_low = v_low;
  cfg_.v_high = v_high;
  return true;
}

bool Smpc::set_target(const ImpedanceTarget& t) noexcept {
  if (!(t.mbar > 0.0) || !std::isfinite(t.mbar) || !(t.bbar >= 0.0) || !std::isfinite(t.bbar) ||
      !(t.kbar >= 0.0) || !std::isfinite(t.kbar))
    return false;
  if (started_) {  // sigma of the last sample with the new target; Sigma = sigma - lambda kept
    const double sigma_new = last_in_.de + t.bbar / t.mbar * last_in_.e + t.kbar / t.mbar * last_int_e_ -
                             last_int_f_ / t.mbar;
    lambda_ += sigma_new - last_sigma_;
    last_sigma_ = sigma_new;
  }
  cfg_.mbar = t.mbar;
  cfg_.bbar = t.bbar;
  cfg_.kbar = t.kbar;
  return true;
}

void Smpc::reset() noexcept {
  started_ = false;
  int_e_ = int_f_ = lambda_ = 0.0;
  last_in_ = SmpcInput{};
  last_int_e_ = last_int_f_ = last_sigma_ = 0.0;
  qp_.clear_warm_start();
}

StepStatus Smpc::step(const SmpcInput& in, SmpcOutput& out) noexcept {
  if (!all_finite(in.e, in.de, in.a_ref, in.f)) {
    out = SmpcOutput{};
    return StepStatus::kNonFiniteInput;
  }
  const double mb = cfg_.mbar;
  // (3.27)/(3.35) with the integrals up to the previous sample
  const double sigma = in.de + cfg_.bbar / mb * in.e + cfg_.kbar / mb * int_e_ - int_f_ / mb;
  const double lambda = started_ ? lambda_ : sigma;  // ISMC: Sigma(t0) = 0 (3.63)
  const double Sigma = sigma - lambda;
  const double v_smc = -cfg_.K * switching(cfg_.switching, Sigma, cfg_.phi);
  // (3.33)/(3.39)
  const double v_imp = in.a_ref + (in.f - cfg_.bbar * in.de - cfg_.kbar * in.e) / mb;
  const double shift = cfg_.box_includes_smc ? v_smc : 0.0;
  const double lo = cfg_.v_low - shift, hi = cfg_.v_high - shift;
  // (3.69): min Q (v - v_imp)^2 -> H = 2Q, g = -2Q v_imp
  qp_.g()(0) = -2.0 * cfg_.Q * v_imp;
  qp_.lb()(0) = lo;
  qp_.ub()(0) = hi;
  const QpResult r = qp_.solve();
  double v_eq = 0.0;
  StepStatus status = StepStatus::kOk;
  if (r.status == QpStatus::kOptimal) {
    v_eq = qp_.x()(0);
    if (r.active_count > 0) status = StepStatus::kSaturated;
  } else {  // infeasible rows: keep the actuator box, drop the rows
    v_eq = std::clamp(v_imp, lo, hi);
    status = StepStatus::kSaturated;
  }
  if (!all_finite(v_eq + v_smc, v_imp, sigma)) {  // overflow from finite input: safe output, state kept
    out = SmpcOutput{};
    return StepStatus::kNonFiniteInput;
  }
  out.v = v_eq + v_smc;
  out.v_eq = v_eq;
  out.v_imp = v_imp;
  out.v_smc = v_smc;
  out.sigma = sigma;
  out.Sigma = Sigma;
  out.qp = r.status;
  // state update
  last_in_ = in;
  last_int_e_ = int_e_;
  last_int_f_ = int_f_;
  last_sigma_ = sigma;
  started_ = true;
  lambda_ = lambda;
  int_e_ += cfg_.T * in.e;
  int_f_ += cfg_.T * in.f;
  if (cfg_.adaptive_reaching) lambda_ += cfg_.T * (v_eq - v_imp);  // (3.70)
  return status;
}

}  // namespace teletune::control
