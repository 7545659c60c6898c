// Opt-in position term (a rigid-body-model error) fitted jointly with the friction models:
// friction_position.hpp.
#include "teletune/ident/friction_position.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <tuple>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "bounded_solve.hpp"
#include "teletune/control/friction_ff.hpp"
#include "teletune/core/error.hpp"

namespace teletune::ident {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

const char* const kPositionTermNote =
    "the position term models a RIGID-BODY-MODEL ERROR (gravity, payload or inertia mismatch left in "
    "tau - J qdd - g), NOT friction: fix the rigid-body model; the friction parameters fitted with it "
    "hold only for this arm configuration";

std::size_t PositionModelSpec::size() const {
  if (!enabled()) return 0;
  return static_cast<std::size_t>(kind == PositionModelKind::kLegendre ? order - 1 : 2 * order);
}

std::string PositionModelSpec::name() const {
  switch (kind) {
    case PositionModelKind::kGravity: return "gravity";
    case PositionModelKind::kFourier: return fmt::format("fourier{}", order);
    case PositionModelKind::kLegendre: return fmt::format("poly{}", order);
    case PositionModelKind::kNone: break;
  }
  return "off";
}

std::string PositionModelSpec::basis() const {
  switch (kind) {
    case PositionModelKind::kGravity: return "a1 sin q + b1 cos q";
    case PositionModelKind::kFourier: return "sum_k a_k sin(k q) + b_k cos(k q)";
    case PositionModelKind::kLegendre:
      return "sum_{k=2..N} c_k P_k(x), Legendre P_k, x = (2 q - q_hi - q_lo) / (q_hi - q_lo) clamped to [-1, 1]";
    case PositionModelKind::kNone: break;
  }
  return "";
}

PositionModelSpec parse_position_model(const std::string& s) {
  PositionModelSpec p;
  if (s.empty() || s == "off" || s == "none") return p;
  if (s == "gravity") {
    p.kind = PositionModelKind::kGravity, p.order = 1;
    return p;
  }
  for (const auto& [pre, kind, lo] : {std::tuple{std::string("fourier:"), PositionModelKind::kFourier, '1'},
                                      std::tuple{std::string("poly:"), PositionModelKind::kLegendre, '2'}}) {
    if (s.rfind(pre, 0) != 0) continue;
    const std::string n = s.substr(pre.size());
    if (n.size() == 1 && n[0] >= lo && n[0] <= '8') {
      p.kind = kind, p.order = n[0] - '0';
      return p;
    }
  }
  throw std::invalid_argument(fmt::format(
      "position model '{}': expected off, gravity (a sin q + b cos q), fourier:N with N = 1..8 or poly:N "
      "(Legendre polynomials of degree 2..N over the log's range of q) with N = 2..8",
      s));
}

PositionModelSpec with_q_range(PositionModelSpec spec, const std::vector<double>& q) {
  if (spec.kind != PositionModelKind::kLegendre || spec.q_lo < spec.q_hi) return spec;
  if (q.empty()) throw std::invalid_argument("position term poly: no samples of q to take its range from");
  double lo = kInf, hi = -kInf;
  for (double v : q) {
    if (!std::isfinite(v)) throw std::invalid_argument("position term poly: q is not finite");
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (!(lo < hi)) lo -= 1e-6, hi += 1e-6;
  spec.q_lo = lo, spec.q_hi = hi;
  return spec;
}

void position_basis(const PositionModelSpec& spec, double q, double* row) {
  if (spec.kind == PositionModelKind::kLegendre) {
    if (!(spec.q_lo < spec.q_hi)) throw std::invalid_argument("position_basis: poly:N without its range of q");
    const double x = std::clamp((2 * q - spec.q_hi - spec.q_lo) / (spec.q_hi - spec.q_lo), -1.0, 1.0);
    // Bonnet's recursion: (k + 1) P_{k+1} = (2 k + 1) x P_k - k P_{k-1}.
    double pm = 1, pk = x;
    for (int k = 1; k < spec.order; ++k) {
      const double pn = ((2 * k + 1) * x * pk - k * pm) / (k + 1);
      pm = pk, pk = pn;
      row[k - 1] = pk;  // P_{k+1}
    }
    return;
  }
  for (int k = 1; k <= (spec.enabled() ? spec.order : 0); ++k) {
    row[2 * (k - 1)] = std::sin(k * q);
    row[2 * (k - 1) + 1] = std::cos(k * q);
  }
}

double PositionTerm::largest_coefficient() const {
  double c = 0;
  for (double v : coef) c = std::max(c, std::abs(v));
  return c;
}

double PositionTerm::cancellation() const {
  const double c = largest_coefficient(), p = std::max(std::abs(p_min), std::abs(p_max));
  return p > 0 ? c / p : (c > 0 ? kInf : 0);
}

double position_torque(const PositionTerm& t, double q) {
  double row[16];
  position_basis(t.spec, q, row);
  double s = 0;
  for (std::size_t k = 0; k < t.coef.size(); ++k) s += t.coef[k] * row[k];
  return s;
}

std::vector<double> position_torque(const PositionTerm& t, const std::vector<double>& q) {
  std::vector<double> p(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) p[i] = position_torque(t, q[i]);
  return p;
}

namespace {

// Least squares on the rows where `use` is true (all when empty).
PositionTerm fit_rows(const PositionModelSpec& spec, const std::vector<double>& q, const std::vector<double>& r,
                      const std::vector<char>& use) {
  if (!spec.enabled()) throw std::invalid_argument("fit_position_term: the position model is off");
  if (q.size() != r.size() || (!use.empty() && use.size() != q.size()))
    throw std::invalid_argument("fit_position_term: sizes differ");
  const auto m = static_cast<Eigen::Index>(spec.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < q.size(); ++i) n += use.empty() || use[i];
  if (n <= spec.size()) throw std::invalid_argument("fit_position_term: fewer samples than coefficients");
  Eigen::MatrixXd A(static_cast<Eigen::Index>(n), m);
  Eigen::VectorXd b(static_cast<Eigen::Index>(n));
  Eigen::Index row = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (!use.empty() && !use[i]) continue;
    Eigen::VectorXd tmp(m);
    position_basis(spec, q[i], tmp.data());
    A.row(row) = tmp.transpose();
    b(row++) = r[i];
  }
  // Column scaling: over a short range of q the columns are nearly collinear.
  const Eigen::VectorXd scale = A.colwise().norm().transpose().cwiseMax(1e-300);
  const Eigen::MatrixXd As = A * scale.cwiseInverse().asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(As);
  qr.setThreshold(1e-12);
  const Eigen::VectorXd xs = qr.solve(b);
  const Eigen::VectorXd x = xs.cwiseQuotient(scale);
  const Eigen::VectorXd e = b - A * x;
  PositionTerm t;
  t.spec = spec;
  t.coef.assign(x.data(), x.data() + m);
  const double N = static_cast<double>(n);
  t.rms_before = std::sqrt(b.squaredNorm() / N);
  t.rms_after = std::sqrt(e.squaredNorm() / N);
  t.std.assign(static_cast<std::size_t>(m), std::numeric_limits<double>::quiet_NaN());
  if (qr.rank() == m) {
    const double s2 = e.squaredNorm() / (N - static_cast<double>(m));
    const Eigen::MatrixXd cov = (As.transpose() * As).inverse() * s2;
    for (Eigen::Index k = 0; k < m; ++k) t.std[static_cast<std::size_t>(k)] = std::sqrt(cov(k, k)) / scale(k);
  }
  if (spec.kind == PositionModelKind::kLegendre)
    for (int k = 2; k <= spec.order; ++k) t.names.push_back(fmt::format("c{}", k));
  else
    for (int k = 1; k <= spec.order; ++k) t.names.push_back(fmt::format("a{}", k)), t.names.push_back(fmt::format("b{}", k));
  // Where it was fitted and what it amounts to there.
  t.q_min = t.p_min = kInf, t.q_max = t.p_max = -kInf;
  const Eigen::VectorXd p = b - e;  // the term at the samples
  row = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (!use.empty() && !use[i]) continue;
    t.q_min = std::min(t.q_min, q[i]), t.q_max = std::max(t.q_max, q[i]);
    t.p_min = std::min(t.p_min, p(row)), t.p_max = std::max(t.p_max, p(row));
    ++row;
  }
  return t;
}

std::size_t free_static(const FrictionFitResult& fit) {
  std::size_t k = 0;
  for (const auto& p : fit.params)
    if (p.status != Identifiability::kFixed && p.status != Identifiability::kNoData &&
        p.status != Identifiability::kRankDeficient)
      ++k;
  return k;
}

std::vector<double> base_prediction(const std::string& base, const FrictionFitResult& fit,
                                    const std::optional<JointFrictionFit>& joint, const FrictionData& d, double dt) {
  if (base == "lugre_joint") return lugre_friction_position(joint->model, joint->lugre, d, dt);
  if (base == "maxwell_slip_joint") return maxwell_slip_friction(joint->model, joint->maxwell_slip, d);
  if (base == "frictional_memory") return memory_friction(joint->model, joint->memory_time, d, dt);
  std::vector<double> p(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) p[i] = control::friction_torque(fit.model, d.q[i], d.qd[i]);
  return p;
}
}  // namespace

PositionTerm fit_position_term(const PositionModelSpec& spec, const std::vector<double>& q,
                               const std::vector<double>& residual) {
  return fit_rows(with_q_range(spec, q), q, residual, {});
}

FrictionData subtract_position_term(const FrictionData& d, const PositionTerm& t) {
  FrictionData c = d;
  for (std::size_t i = 0; i < c.tau_f.size() && i < c.q.size(); ++i) c.tau_f[i] -= position_torque(t, c.q[i]);
  return c;
}

std::vector<double> predict_with_position(const PositionFrictionFit& f, const FrictionData& d, double dt) {
  std::vector<double> p = base_prediction(f.base, f.fit, f.joint, d, dt);
  for (std::size_t i = 0; i < p.size(); ++i) p[i] += position_torque(f.term, d.q[i]);
  return p;
}

std::vector<PositionFrictionFit> fit_friction_with_position(const FrictionData& d, const PositionFitOptions& o) {
  if (!o.spec.enabled()) throw std::invalid_argument("fit_friction_with_position: the position model is off");
  if (d.q.size() != d.size() || d.qd.size() != d.size() || d.tau_f.size() != d.size())
    throw std::invalid_argument("fit_friction_with_position: sizes differ");
  const PositionModelSpec spec = with_q_range(o.spec, d.q);  // poly:N: over this log's range
  std::vector<PositionFrictionFit> out;

  // Static (B.4) and the term together: one least-squares problem (Ceres, central differences)
  // over the static parameters that the base fit left free (with its physical bounds) and the
  // coefficients, on the samples the static fit uses (moving, |qd| >= min_speed: (B.7) does not
  // predict stiction), from the base fit and the term fitted to its residual. Alternating the two
  // would crawl: over a short range of q the term is nearly collinear with the spring eta (q - q_o).
  std::vector<char> moving(d.size());
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < d.size(); ++i)
    if ((moving[i] = std::abs(d.qd[i]) >= o.friction.min_speed)) rows.push_back(i);
  if (rows.size() <= spec.size() + 2)
    throw ComputationError("fit_friction_with_position: too few moving samples for the position term");
  PositionFrictionFit s;
  s.base = "static_b4";
  const FrictionFitResult base_fit = o.static_fit ? *o.static_fit : fit_friction(d, nullptr, o.friction);
  s.fit = base_fit;
  std::vector<double> r(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.tau_f[i] - control::friction_torque(base_fit.model, d.q[i], d.qd[i]);
  s.term = fit_rows(spec, d.q, r, moving);
  s.rms_without = s.term.rms_before;
  auto joint_solve = [&](const FrictionFitResult& start, const PositionTerm& term0) {
    std::vector<int> idx;
    std::vector<double> x, lo, hi;
    const auto p0 = to_params(start.model);
    for (int k = 0; k < 2 * 5; ++k) {
      const auto st = start.params[static_cast<std::size_t>(k)].status;
      if (st == Identifiability::kFixed || st == Identifiability::kNoData || st == Identifiability::kRankDeficient) continue;
      const int j = k % 5;
      double a = -kInf, b = kInf;
      if (j == 0) a = 0;
      if (j == 1 || j == 2) (k < 5 ? a : b) = 0;
      if (j == 3) a = 0, b = 10.0 / o.friction.min_speed;
      idx.push_back(k), lo.push_back(a), hi.push_back(b);
      x.push_back(std::clamp(p0[static_cast<std::size_t>(k)], a, b));
    }
    const std::size_t ns = idx.size(), nc = spec.size();
    for (double c : term0.coef) x.push_back(c), lo.push_back(-kInf), hi.push_back(kInf);
    std::vector<double> phi(rows.size() * nc);
    for (std::size_t i = 0; i < rows.size(); ++i) position_basis(spec, d.q[rows[i]], &phi[i * nc]);
    auto model_of = [&, ns](const double* xx) {
      auto p = p0;
      for (std::size_t i = 0; i < ns; ++i) p[static_cast<std::size_t>(idx[i])] = xx[i];
      return from_params(p, start.model.qd_threshold);
    };
    struct Res {
      std::function<void(const double*, double*)> f;
      bool operator()(double const* const* xx, double* res) const {
        f(xx[0], res);
        return true;
      }
    };
    auto eval = [&, ns, nc](const double* xx, double* res) {
      const control::FrictionModel m = model_of(xx);
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const std::size_t k = rows[i];
        double v = control::friction_torque(m, d.q[k], d.qd[k]) - d.tau_f[k];
        for (std::size_t c = 0; c < nc; ++c) v += xx[ns + c] * phi[i * nc + c];
        res[i] = v;
      }
    };
    auto* cost = new ceres::DynamicNumericDiffCostFunction<Res, ceres::CENTRAL>(new Res{eval});
    cost->AddParameterBlock(static_cast<int>(x.size()));
    cost->SetNumResiduals(static_cast<int>(rows.size()));
    const ceres::Solver::Summary sum =
        detail::solve_bounded_dense(cost, x.data(), static_cast<int>(x.size()), lo.data(), hi.data(), o.max_iterations);
    FrictionFitResult f = start;
    f.model = model_of(x.data());
    for (std::size_t i = 0; i < ns; ++i) f.params[static_cast<std::size_t>(idx[i])].value = x[i];
    f.message = "static (B.4) and position term jointly (least squares): " + sum.BriefReport();
    f.rms_residual = std::sqrt(2 * sum.final_cost / static_cast<double>(rows.size()));
    f.iterations = static_cast<int>(sum.iterations.size());
    return f;
  };
  // Two starts (the static fit is not convex): the base fit with the term fitted to its residual,
  // and the full static fit (its physical initial guess, B.4) on tau_f minus that term.
  {
    FrictionFitResult best = joint_solve(base_fit, s.term);
    try {
      const FrictionFitResult alt0 = fit_friction(subtract_position_term(d, s.term), nullptr, o.friction);
      for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.tau_f[i] - control::friction_torque(alt0.model, d.q[i], d.qd[i]);
      FrictionFitResult alt = joint_solve(alt0, fit_rows(spec, d.q, r, moving));
      if (alt.rms_residual < best.rms_residual) best = std::move(alt);
    } catch (const ComputationError&) {
      // the second start is optional
    }
    s.iterations = best.iterations;
    s.fit = std::move(best);
  }
  // The coefficients (and their std) in closed form for the final static model.
  for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.tau_f[i] - control::friction_torque(s.fit.model, d.q[i], d.qd[i]);
  s.term = fit_rows(spec, d.q, r, moving);
  s.parameters = free_static(base_fit) + spec.size();
  s.rms = s.term.rms_after;
  out.push_back(std::move(s));

  // Dynamic bases: start from the joint refit without the term (given, or fitted here), fit the
  // term in closed form on its residual (all samples: these models predict stiction; never worse
  // than the base, the term 0 being a candidate), then refit the model warm-started on
  // tau_f - p(q) and the term again, while the RMS falls.
  std::optional<LugreFitResult> lugre_staged;
  if (o.lugre_staged) lugre_staged = *o.lugre_staged;
  auto refit = [&](const std::string& base, const FrictionFitResult& st, const JointFrictionFit* warm,
                   const FrictionData& c) {
    if (base == "lugre_joint") {
      if (warm) {
        // The staged fit's sigma0 bounds, around the warm start.
        if (!lugre_staged) lugre_staged = fit_lugre_sigmas(base_fit.model, d, o.dt, o.lugre_options);
        LugreFitResult l = *lugre_staged;
        l.params = warm->lugre;
        return refit_lugre_joint(st, l, c, o.dt, o.joint_options);
      }
      return refit_lugre_joint(st, fit_lugre_sigmas(st.model, c, o.dt, o.lugre_options), c, o.dt, o.joint_options);
    }
    if (base == "frictional_memory") {
      // Its own grid of T_L from st (the warm static part), so no warm lag is needed.
      (void)warm;
      return refit_memory_joint(st, c, o.dt, o.friction, o.joint_options);
    }
    MaxwellSlipFitOptions go = o.maxwell_slip_options;
    go.min_speed = o.friction.min_speed;
    if (warm) {
      MaxwellSlipFitResult g;
      g.model = warm->maxwell_slip;
      return refit_maxwell_slip_joint(st, g, go.ratio, c, o.joint_options);
    }
    return refit_maxwell_slip_joint(st, fit_maxwell_slip(st.model, c, go), go.ratio, c, o.joint_options);
  };
  auto dynamic = [&](const std::string& base, const JointFrictionFit* start) {
    PositionFrictionFit f;
    f.base = base;
    f.fit = base_fit;
    f.joint = start ? *start : refit(base, base_fit, nullptr, d);
    f.rms_without = f.joint->rms;
    std::vector<double> pred = base_prediction(base, f.fit, f.joint, d, o.dt);
    for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.tau_f[i] - pred[i];
    f.term = fit_rows(spec, d.q, r, {});
    double best = f.term.rms_after;
    // Second start (the joint refit is not convex): staged + joint fit from the static model
    // fitted with the term, on tau_f - p_static(q).
    if (o.max_iterations_dynamic > 0) {
      std::optional<JointFrictionFit> j = refit(base, out.front().fit, nullptr, subtract_position_term(d, out.front().term));
      pred = base_prediction(base, f.fit, j, d, o.dt);
      for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.tau_f[i] - pred[i];
      PositionTerm t = fit_rows(spec, d.q, r, {});
      if (t.rms_after < best) f.joint = std::move(j), f.term = std::move(t), best = f.term.rms_after;
    }
    for (int it = 0; it < std::max(0, o.max_iterations_dynamic); ++it) {
      FrictionFitResult st = base_fit;
      st.model = f.joint->model;
      std::optional<JointFrictionFit> j = refit(base, st, &*f.joint, subtract_position_term(d, f.term));
      pred = base_prediction(base, f.fit, j, d, o.dt);
      for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.tau_f[i] - pred[i];
      PositionTerm t = fit_rows(spec, d.q, r, {});
      f.iterations = it + 1;
      if (!(t.rms_after < best)) break;
      const bool small = t.rms_after > best * (1 - o.tolerance);
      f.joint = std::move(j), f.term = std::move(t), best = f.term.rms_after;
      if (small) break;
    }
    if (base == "frictional_memory") {
      // The memory model and the term together (block descent stops short where the term is
      // nearly collinear with the spring eta q), then the coefficients in closed form.
      const std::size_t nc = spec.size();
      std::vector<double> phi(d.size() * nc);
      for (std::size_t i = 0; i < d.size(); ++i) position_basis(spec, d.q[i], &phi[i * nc]);
      std::vector<double> coef = f.term.coef;
      JointFrictionFit j = refine_memory_with_term(base_fit, *f.joint, phi, nc, coef, d, o.dt, o.joint_options);
      if (j.improved) {
        pred = memory_friction(j.model, j.memory_time, d, o.dt);
        for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.tau_f[i] - pred[i];
        PositionTerm t = fit_rows(spec, d.q, r, {});
        if (t.rms_after < best) {
          j.parameters = f.joint->parameters;
          f.joint = std::move(j), f.term = std::move(t), best = f.term.rms_after;
        }
      }
    }
    f.rms = best;
    f.parameters = static_cast<std::size_t>(f.joint->parameters) + spec.size();
    return f;
  };
  if (o.lugre || o.lugre_joint) out.push_back(dynamic("lugre_joint", o.lugre_joint));
  if (o.maxwell_slip || o.maxwell_slip_joint) out.push_back(dynamic("maxwell_slip_joint", o.maxwell_slip_joint));
  if (o.memory || o.memory_joint) out.push_back(dynamic("frictional_memory", o.memory_joint));
  return out;
}

void add_position_scores(FrictionModelSelection& sel, const std::vector<PositionFrictionFit>& fits,
                         const FrictionData& d, double dt, double th) {
  for (const auto& f : fits)
    sel.models.push_back(score_friction_prediction(f.name(), f.parameters, predict_with_position(f, d, dt), d, th));
  std::stable_sort(sel.models.begin(), sel.models.end(),
                   [](const FrictionModelScore& a, const FrictionModelScore& b) { return a.rms < b.rms; });
  if (sel.models.empty()) return;
  sel.best = sel.models.front().name;
  auto by = [&](auto key) {
    return std::min_element(sel.models.begin(), sel.models.end(),
                            [&](const auto& a, const auto& b) { return key(a) < key(b); })
        ->name;
  };
  sel.best_aic = by([](const FrictionModelScore& s) { return s.aic; });
  sel.best_bic = by([](const FrictionModelScore& s) { return s.bic; });
}

}  // namespace teletune::ident
