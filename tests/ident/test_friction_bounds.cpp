// The one-pass bounded Levenberg-Marquardt (FrictionSolver::kFused) on problems with a parameter on
// its bound: a planted log whose Stribeck torque lies below the physical bound tau_s+ >= 0, and the
// real TIAGo log of data/real (tau_s+ ends on 0 there too), where it used to crawl to its iteration
// limit and hand over to Ceres. Each result is checked three ways: against Ceres (from the same
// start and from the fused end point), by the cost recomputed here sample by sample, and by a
// first-order (KKT) test by central differences of that cost: no free parameter can lower the cost
// by more than 1e-9 relative along its own axis, and the parameter on its bound is pushed out.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "teletune/core/csv.hpp"
#include "teletune/ident/friction_fit.hpp"

using namespace teletune;
using namespace teletune::ident;

namespace {

constexpr double kTwoPi = 6.283185307179586;

// 1/2 sum rho(r^2) with Huber's rho (scale c) over the moving samples, side by the sign of qd: the
// cost fit_friction minimises, written out here.
double huber_cost(const FrictionData& d, const control::FrictionModel& m, double c, double min_speed) {
  double cost = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (std::abs(d.qd[i]) < min_speed) continue;
    const double r = stribeck_spring_torque(m, d.q[i], d.qd[i]) - d.tau_f[i];
    const double a = std::abs(r);
    cost += 0.5 * (a <= c ? r * r : 2.0 * c * a - c * c);
  }
  return cost;
}

// The box of fit_friction: tau_c and tau_s of the negative side are <= 0, everything else that has
// a bound is >= 0. Direction into the box from a bound at 0.
double into_box(int k) { return (k == 6 || k == 7) ? -1.0 : 1.0; }

// Central-difference first-order test at the solution: for a free parameter, the decrease that a
// Newton step along its axis would give, g^2 / (2 h''), below 1e-9 of the cost; for a parameter
// on a bound, the cost rises when it moves into the box.
void expect_kkt(const FrictionData& d, const FrictionFitResult& r, double min_speed) {
  const double c0 = huber_cost(d, r.model, r.loss_scale, min_speed);
  EXPECT_NEAR(c0 / r.final_cost, 1.0, 1e-12);
  const auto p0 = to_params(r.model);
  auto cost_at = [&](int k, double v) {
    auto p = p0;
    p[static_cast<std::size_t>(k)] = v;
    return huber_cost(d, from_params(p, r.model.qd_threshold), r.loss_scale, min_speed);
  };
  for (int k = 0; k < 2 * 5; ++k) {
    const auto st = r.params[static_cast<std::size_t>(k)].status;
    if (st == Identifiability::kFixed || st == Identifiability::kNoData || st == Identifiability::kRankDeficient)
      continue;
    const double v = p0[static_cast<std::size_t>(k)];
    const double h = 1e-5 * std::max(std::abs(v), 1e-2);
    if (st == Identifiability::kAtBound) {
      EXPECT_EQ(v, 0.0) << param_name(k);
      EXPECT_GT(cost_at(k, v + into_box(k) * h), c0) << param_name(k) << " is not pushed onto its bound";
      continue;
    }
    const double cp = cost_at(k, v + h), cm = cost_at(k, v - h);
    const double g = (cp - cm) / (2 * h), curv = (cp - 2 * c0 + cm) / (h * h);
    ASSERT_GT(curv, 0) << param_name(k);
    EXPECT_LE(g * g / (2 * curv), 1e-9 * c0) << param_name(k) << ": g = " << g;
  }
}

// Deterministic Gaussian noise (64-bit LCG and Box-Muller: the same numbers on every platform).
struct Noise {
  std::uint64_t s;
  double uniform() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return (static_cast<double>(s >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double gauss() { return std::sqrt(-2 * std::log(uniform())) * std::cos(kTwoPi * uniform()); }
};

// Motion through both directions at speeds from ~0 to 0.35 rad/s (the Stribeck part is covered on
// each side), 20000 samples of (B.4) with parameters `p` (order of param_name) and noise.
FrictionData planted_log(const std::array<double, 10>& p, double noise) {
  control::FrictionModel m;
  m.positive = {p[0], p[1], p[2], p[3], p[4]};
  m.negative = {p[5], p[6], p[7], p[8], p[9]};
  const double dt = 0.002;
  FrictionData d;
  Noise n{7};
  double q = 0;
  for (int i = 0; i < 20000; ++i) {
    const double t = i * dt;
    const double qd = 0.3 * std::sin(kTwoPi * 0.2 * t) + 0.05 * std::sin(kTwoPi * 1.3 * t);
    q += qd * dt;
    d.q.push_back(q);
    d.qd.push_back(qd);
    d.tau_f.push_back(stribeck_spring_torque(m, q, qd) + noise * n.gauss());
  }
  return d;
}

void print(const char* what, const FrictionFitResult& r) {
  std::printf("%s: %d iterations (fallback %d), cost %.15g: %s\n", what, r.iterations, r.fallback_iterations,
              r.final_cost, r.message.c_str());
}

// Ceres' LM from the fused end point, on the same problem (same start, same loss scale).
FrictionFitResult ceres_from(const FrictionData& d, const FrictionFitResult& fused) {
  FrictionFitOptions o;
  o.solver = FrictionSolver::kCeres;
  o.start = fused.model;
  o.loss_scale = fused.loss_scale;
  return fit_friction(d, nullptr, o);
}

// The fused and Ceres solvers from the same start on d: the fused fit converges on its own (no
// fallback) in at most max_iterations, with parameter `on` held on its bound, at a cost no higher
// than Ceres' (which projects its steps onto the bounds and stops higher) and at a KKT point.
FrictionFitResult expect_fused_converges_on_bound(const FrictionData& d, int on, int max_iterations) {
  FrictionFitOptions a, b;
  a.solver = FrictionSolver::kFused;
  b.solver = FrictionSolver::kCeres;
  const FrictionFitResult ra = fit_friction(d, nullptr, a), rb = fit_friction(d, nullptr, b);
  print("fused", ra);
  print("ceres", rb);
  EXPECT_EQ(ra.status, FitStatus::kConverged) << ra.message;
  EXPECT_EQ(ra.fallback_iterations, 0) << ra.message;
  EXPECT_LE(ra.iterations, max_iterations);
  for (const auto& w : ra.warnings) EXPECT_EQ(w.find("Ceres went on"), std::string::npos) << w;
  EXPECT_EQ(ra.params[static_cast<std::size_t>(on)].status, Identifiability::kAtBound)
      << ra.params[static_cast<std::size_t>(on)].reason;
  EXPECT_LE(ra.final_cost, rb.final_cost * (1 + 1e-9));
  expect_kkt(d, ra, a.min_speed);
  return ra;
}

}  // namespace

TEST(FrictionBounds, PlantedActiveBoundFusedMatchesCeresInFewIterations) {
  // Planted beyond a bound, so that the best fit in the box has that parameter on it with its
  // gradient pushing out: tau_s+ = -0.05 < 0 (a Stribeck dip below zero), then tau_c- = +0.02 > 0.
  struct Case {
    std::array<double, 10> p;
    int on_bound;
  };
  const Case cases[] = {{{0.5, 0.30, -0.05, 20.0, 0.02, 0.6, -0.15, -0.30, 6.0, 0.03}, kTauSPos},
                        {{0.5, 0.20, 0.40, 8.0, 0.02, 0.6, 0.02, -0.30, 6.0, 0.03}, kTauCNeg}};
  for (const Case& c : cases) {
    SCOPED_TRACE(param_name(c.on_bound));
    const FrictionData d = planted_log(c.p, 0.01);
    const FrictionFitResult ra = expect_fused_converges_on_bound(d, c.on_bound, 25);
    const auto on = static_cast<std::size_t>(c.on_bound);
    EXPECT_EQ(to_params(ra.model)[on], 0.0);
    // From the fused end point Ceres finds nothing lower: the same optimum to 1e-9.
    const FrictionFitResult rc = ceres_from(d, ra);
    print("ceres from the fused end point", rc);
    EXPECT_EQ(rc.status, FitStatus::kConverged);
    EXPECT_NEAR(rc.final_cost / ra.final_cost, 1.0, 1e-9);
    EXPECT_EQ(rc.params[on].status, Identifiability::kAtBound);
  }
}

TEST(FrictionBounds, PlantedActiveBoundNoiseFreeRecoversTheFreeParameters) {
  // Without noise and with tau_s+ planted on the bound itself (0), the fit is exact: the other
  // nine parameters are recovered and the bound parameter stays on it.
  const std::array<double, 10> truth = {0.5, 0.30, 0.0, 20.0, 0.02, 0.6, -0.15, -0.30, 6.0, 0.03};
  const FrictionData d = planted_log(truth, 0.0);
  const FrictionFitResult r = fit_friction(d, nullptr, {});
  print("fused, noise-free", r);
  EXPECT_EQ(r.status, FitStatus::kConverged) << r.message;
  EXPECT_EQ(r.fallback_iterations, 0);
  EXPECT_LE(r.iterations, 30);
  const auto got = to_params(r.model);
  for (int k = 0; k < 10; ++k)
    EXPECT_NEAR(got[static_cast<std::size_t>(k)], truth[static_cast<std::size_t>(k)],
                1e-6 * std::max(std::abs(truth[static_cast<std::size_t>(k)]), 1.0))
        << param_name(k);
  EXPECT_LT(r.rms_residual, 1e-8);
}

TEST(FrictionBounds, TiagoArm1ConvergesWithoutFallback) {
  // data/real/tiago_arm1 (FIGAROH examples, Apache-2.0; data/real/README.md): as
  // `identify friction --inertia 0` reads it (tau_f = tau). tau_s+ ends on its bound 0.
  const CsvTable t = read_csv_columns(std::string(TELETUNE_SOURCE_DIR) + "/data/real/tiago_arm1/arm1_fit.csv",
                                      {"q", "qd", "tau"});
  FrictionData d;
  d.q = t.column("q");
  d.qd = t.column("qd");
  d.tau_f = t.column("tau");
  // tau_s- has no data: the fit is redone with tau_s- = tau_c- (the first solve held it at the
  // start's tau_c-), and the model handed over has no Stribeck hump on that side.
  const FrictionFitResult ra = expect_fused_converges_on_bound(d, kTauSPos, 40);
  EXPECT_EQ(ra.params[kTauSNeg].status, Identifiability::kNoData);
  EXPECT_EQ(ra.model.negative.tau_s, ra.model.negative.tau_c);
}
