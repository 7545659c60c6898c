#include "experiments_common.hpp"

#include "teletune/control/super_twisting.hpp"
#include "teletune/control/task_smc.hpp"
#include "teletune/sim/arm2dof.hpp"

#include <Eigen/LU>

namespace teletune::sim::detail {

// ------------------------------------------------------------------------------------ 7 2-DOF arm
namespace {

enum class YProfile { kNone, kZero, kTrapezoid };

// The runs' parameters (also printed in the setup).
constexpr double kQ0[2] = {-0.5, 1.0};   // initial joint angles [rad]
constexpr double kGoal[2] = {2.0, -2.0};  // x* [m]
constexpr double kMbar = 1.0, kDbar = 4.0, kKbar = 4.0;  // task impedance (5.37), times I
constexpr double kK1 = 5.0, kK2 = 40.0;   // STA per joint
constexpr double kChi1 = 10.0, kChi2 = 10.0, kW0 = 1.0;
constexpr double kTrapT0 = 1.0, kTrapTa = 1.0, kTrapAmp = -1.0;  // y profile: start, ramp time, amplitude

// Trapezoidal-velocity profile of y: from 0 to `amp` between t0 and t0 + 4 ta (accelerate ta,
// cruise 2 ta, decelerate ta).
void trapezoid(double t, double t0, double ta, double amp, double& y, double& yd, double& ydd) {
  const double vmax = amp / (3.0 * ta), a = vmax / ta;
  const double s = t - t0;
  if (s <= 0) {
    y = yd = ydd = 0;
  } else if (s < ta) {
    y = 0.5 * a * s * s;
    yd = a * s;
    ydd = a;
  } else if (s < 3 * ta) {
    y = 0.5 * a * ta * ta + vmax * (s - ta);
    yd = vmax;
    ydd = 0;
  } else if (s < 4 * ta) {
    const double r = 4 * ta - s;
    y = amp - 0.5 * a * r * r;
    yd = a * r;
    ydd = -a;
  } else {
    y = amp;
    yd = ydd = 0;
  }
}

struct ArmRun {
  bool redundant = false, smc = true, null_space = false;
  YProfile y = YProfile::kNone;
  double duration = 10.0, T = 0.004;
  int substeps = 10;
};

Run arm_run(const std::string& name, const ArmRun& a) {
  const TwoLinkParams real = table51_nominal(), est = table51_estimated();
  Eigen::Vector2d q(kQ0[0], kQ0[1]), qd = Eigen::Vector2d::Zero();
  const Eigen::Vector2d goal(kGoal[0], kGoal[1]);
  Eigen::Vector2d x0;
  two_link_fk(real, q, x0);
  TwoLinkArm<2> model2(est);
  TwoLinkArm<1> model1(est);
  tc::TaskSmcConfig<2, 2> c2;
  c2.Mbar.setConstant(kMbar);
  c2.Dbar.setConstant(kDbar);
  c2.Kbar.setConstant(kKbar);
  c2.K.setZero();  // the super-twisting law below acts on sigma
  c2.T = a.T;
  c2.mode = tc::EquivalentControl::kInverse;
  tc::TaskSmcConfig<2, 1> c1;
  c1.Mbar.setConstant(kMbar);
  c1.Dbar.setConstant(kDbar);
  c1.Kbar.setConstant(kKbar);
  c1.K.setZero();
  c1.T = a.T;
  c1.mode = tc::EquivalentControl::kQp;
  c1.qp.rows = 1;
  c1.null_space_surface = a.null_space;
  c1.w0 = kW0;
  tc::TaskSmc<2, 2> smc2(c2, model2);
  tc::TaskSmc<2, 1> smc1(c1, model1);
  tc::SuperTwisting sta[2] = {tc::SuperTwisting({kK1, kK2}, a.T, "sta1"), tc::SuperTwisting({kK1, kK2}, a.T, "sta2")};
  const double chi1 = kChi1, chi2 = kChi2;

  Run run;
  run.name = name;
  Trace& tr = run.trace;
  for (const char* c : {"t", "q1", "q2", "x", "y", "x_ideal", "y_ideal", "y_ref", "sigma1", "sigma2", "v1", "v2",
                        "veq1", "veq2", "tau1", "tau2"})
    tr.add(c);
  const long N = static_cast<long>(std::floor(a.duration / a.T + 1e-9));
  const double h = a.T / a.substeps;
  bool diverged = false;
  for (long k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * a.T;
    Eigen::Vector2d x, v, sigma, veq;
    two_link_fk(real, q, x);
    double yp = 0, ydp = 0, yddp = 0;
    if (a.y == YProfile::kTrapezoid) trapezoid(t, kTrapT0, kTrapTa, kTrapAmp, yp, ydp, yddp);
    if (!a.redundant) {
      tc::TaskSmcInput<2, 2> in;
      in.q = q;
      in.qd = qd;
      in.x_d = goal;
      smc2.step(in, v);
      sigma = smc2.sigma();
      veq = smc2.v_eq();
    } else {
      Eigen::Matrix2d J;
      Eigen::Vector2d Jdqd;
      two_link_jacobian(est, q, J);
      two_link_jdot_qd(est, q, qd, Jdqd);
      const double bound = tc::gronwall_row_bound(x(1), J.row(1).dot(qd), Jdqd(1), yp, ydp, yddp, chi1, chi2);  // (5.42)
      const Eigen::RowVector2d row = J.row(1);
      smc1.qp().set_row(0, row, bound, bound);
      tc::TaskSmcInput<2, 1> in;
      in.q = q;
      in.qd = qd;
      in.x_d(0) = goal(0);
      smc1.step(in, v);
      sigma = smc1.sigma();
      veq = smc1.v_eq();
    }
    if (a.smc)
      for (int i = 0; i < 2; ++i) v(i) += sta[i].step(sigma(i));
    Eigen::Vector2d tau;
    const Eigen::Vector2d no_ext = Eigen::Vector2d::Zero();
    tc::inverse_dynamics(model2, q, qd, v, no_ext, tau);  // estimated model, no friction
    // ideal: each task coordinate of (5.37) from rest, critically damped (wn = 2)
    const double f = (1.0 + 2.0 * t) * std::exp(-2.0 * t);
    tr["t"].push_back(t);
    tr["q1"].push_back(q(0));
    tr["q2"].push_back(q(1));
    tr["x"].push_back(x(0));
    tr["y"].push_back(x(1));
    tr["x_ideal"].push_back(goal(0) + (x0(0) - goal(0)) * f);
    tr["y_ideal"].push_back(a.redundant ? yp : goal(1) + (x0(1) - goal(1)) * f);
    tr["y_ref"].push_back(yp);
    tr["sigma1"].push_back(sigma(0));
    tr["sigma2"].push_back(sigma(1));
    tr["v1"].push_back(v(0));
    tr["v2"].push_back(v(1));
    tr["veq1"].push_back(veq(0));
    tr["veq2"].push_back(veq(1));
    tr["tau1"].push_back(tau(0));
    tr["tau2"].push_back(tau(1));
    if (!std::isfinite(q.sum() + qd.sum() + tau.sum()) || qd.norm() > 100.0) {
      diverged = true;
      run.verdict = Verdict::kUnstable;
      run.verdict_reason = "joint velocity beyond 100 rad/s (or NaN) at t = " + g4(t) + " s";
      break;
    }
    for (int i = 0; i < a.substeps; ++i) two_link_rk4(real, q, qd, tau, h);
  }
  if (!diverged) run.verdict_reason = "bounded (|qd| <= 100 rad/s)";
  const std::size_t n = tr.rows();
  const double tend = a.duration;
  run.metrics["final_x"] = n ? tr["x"].back() : 0.0;
  run.metrics["final_y"] = n ? tr["y"].back() : 0.0;
  run.metrics["final_q1"] = n ? tr["q1"].back() : 0.0;
  run.metrics["final_q2"] = n ? tr["q2"].back() : 0.0;
  run.metrics["rms_x_to_ideal"] = rms_window(tr, diff(tr["x"], tr["x_ideal"]), 0.0, tend);
  run.metrics["rms_y_to_ideal"] = rms_window(tr, diff(tr["y"], tr["y_ideal"]), 0.0, tend);
  run.metrics["max_abs_y_violation"] = a.redundant ? max_abs_window(tr, diff(tr["y"], tr["y_ref"]), 0.0, tend) : 0.0;
  run.metrics["rms_y_violation"] = a.redundant ? rms_window(tr, diff(tr["y"], tr["y_ref"]), 0.0, tend) : 0.0;
  run.metrics["max_abs_tau"] = std::max(max_abs_window(tr, tr["tau1"], 0, tend), max_abs_window(tr, tr["tau2"], 0, tend));
  return run;
}

// Static balance of the no-SMC run (see experiments.hpp).
Eigen::Vector2d static_residual(const Eigen::Vector2d& q, bool typo) {
  const TwoLinkParams real = table51_nominal(), est = table51_estimated();
  const Eigen::Vector2d goal(kGoal[0], kGoal[1]);
  const double Mbar = kMbar, Kbar = kKbar;
  TwoLinkArm<2> model(est), plant(real);
  Eigen::Matrix2d B, J;
  model.inertia(q, B);
  if (typo) B(1, 0) = est.m2 * (est.I2 * est.I2 + est.a1 * est.l2 * std::cos(q(1))) + est.I2;  // printed (5.31)
  two_link_jacobian(est, q, J);
  Eigen::Vector2d x, g_est, g_real;
  two_link_fk(est, q, x);
  model.gravity(q, g_est);
  plant.gravity(q, g_real);
  const Eigen::Vector2d v = J.partialPivLu().solve(Kbar / Mbar * (goal - x));
  return B * v + g_est - g_real;
}

}  // namespace

ArmEquilibrium solve_arm_equilibrium(bool typo, double q1_0, double q2_0) {
  ArmEquilibrium r;
  Eigen::Vector2d q(q1_0, q2_0);
  Eigen::Vector2d f = static_residual(q, typo);
  for (r.iterations = 0; r.iterations < 100 && f.norm() > 1e-12; ++r.iterations) {
    Eigen::Matrix2d Jf;
    for (int j = 0; j < 2; ++j) {
      const double h = 1e-6 * std::max(1.0, std::fabs(q(j)));
      Eigen::Vector2d qp = q, qm = q;
      qp(j) += h;
      qm(j) -= h;
      Jf.col(j) = (static_residual(qp, typo) - static_residual(qm, typo)) / (2 * h);
    }
    const Eigen::Vector2d step = Jf.partialPivLu().solve(-f);
    double a = 1.0;  // backtracking: the residual must fall
    Eigen::Vector2d qn = q + step, fn = static_residual(qn, typo);
    while (!(fn.norm() < f.norm()) && a > 1e-6) {
      a *= 0.5;
      qn = q + a * step;
      fn = static_residual(qn, typo);
    }
    q = qn;
    f = fn;
  }
  r.q1 = q(0);
  r.q2 = q(1);
  Eigen::Vector2d x;
  two_link_fk(table51_nominal(), q, x);
  r.x = x(0);
  r.y = x(1);
  r.residual = f.norm();
  r.converged = std::isfinite(r.residual) && r.residual < 1e-9;
  return r;
}

ExperimentResult arm_2dof(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "arm-2dof";
  e.title = "2-DOF planar arm: operational-space impedance with and without SMC, redundancy";
  e.reference = "thesis 5.4, Fig. 5.5-5.7, Table 5.1";
  ArmRun base;
  base.duration = 10.0 * o.duration_scale;
  base.substeps = o.substeps;
  ArmRun a = base;
  a.smc = false;
  e.runs.push_back(arm_run("no_smc", a));
  a.smc = true;
  e.runs.push_back(arm_run("sta_ismc", a));
  for (YProfile y : {YProfile::kZero, YProfile::kTrapezoid})
    for (bool ns : {false, true}) {
      ArmRun r = base;
      r.redundant = true;
      r.y = y;
      r.null_space = ns;
      e.runs.push_back(arm_run(std::string(y == YProfile::kZero ? "y_zero" : "y_trapezoid") + (ns ? "_sigma0" : "_no_sigma0"), r));
    }
  {
    const TwoLinkParams re = table51_nominal(), es = table51_estimated();
    e.setup = fmt::format(
        "Arm (5.31)-(5.33) with Table 5.1: real m = {}, {} kg, I = {}, {} kg m^2, C_fric = diag({}, {}); the controller "
        "knows m = {}, {}, I = {}, {} and {}. Coriolis matrix: Siciliano et al. (7.83) (same C qd as the printed "
        "(5.31), which is not the skew-symmetric form). q0 = [{}, {}] rad, T = {} ms, RK4 at {} ms, {} s. Task "
        "impedance Mbar = {} I, Dbar = {} I, Kbar = {} I (5.37) to x* = [{}, {}]; inverse dynamics with the estimated "
        "model. SMC: STA k1 = {}, k2 = {} per joint on sigma_op = J' (S - S(t0)) (5.35). Redundant runs: task x only "
        "(x* = {}) with the QP equivalent control (5.39) and the equality (5.42) on y (chi1 = {}, chi2 = {}), y = 0 or a "
        "trapezoidal profile 0 -> {} m over {}-{} s; STA on, with or without the null-space term w0 P sigma_0 "
        "(5.27)-(5.30), w0 = {}.",
        num(re.m1), num(re.m2), num(re.I1), num(re.I2), num(re.friction), num(re.friction), num(es.m1), num(es.m2),
        num(es.I1), num(es.I2), es.friction == 0 ? std::string("no friction") : "friction " + num(es.friction), num(kQ0[0]),
        num(kQ0[1]), num(base.T * 1e3), num(base.T / base.substeps * 1e3), num(base.duration), num(kMbar), num(kDbar),
        num(kKbar), num(kGoal[0]), num(kGoal[1]), num(kK1), num(kK2), num(kGoal[0]), num(kChi1), num(kChi2), num(kTrapAmp),
        num(kTrapT0), num(kTrapT0 + 4 * kTrapTa), num(kW0));
  }
  const auto& m0 = e.runs[0].metrics;
  const auto& m1 = e.runs[1].metrics;
  // Newton from where the run ends: the static balance has more than one root (another one at
  // about [2.03, -1.77] is reached from q0), the run's is the one it approaches.
  const double q1e = m0["final_q1"].get<double>(), q2e = m0["final_q2"].get<double>();
  const ArmEquilibrium eq = solve_arm_equilibrium(false, q1e, q2e);
  const ArmEquilibrium eqt = solve_arm_equilibrium(true, q1e, q2e);
  e.runs[0].metrics["equilibrium_x"] = eq.x;
  e.runs[0].metrics["equilibrium_y"] = eq.y;
  e.runs[0].metrics["equilibrium_residual"] = eq.residual;
  e.runs[0].metrics["equilibrium_typo_x"] = eqt.x;
  e.runs[0].metrics["equilibrium_typo_y"] = eqt.y;
  e.table.push_back({"final pose without SMC [m], run after " + num(base.duration) + " s (still drifting)", "[1.608, -0.977]",
                     "[" + g4(m0["final_x"].get<double>()) + ", " + g4(m0["final_y"].get<double>()) + "]", ""});
  e.table.push_back({"exact equilibrium without SMC [m], stated model (static balance, Newton)", "[1.608, -0.977]",
                     fmt::format("[{:.3f}, {:.3f}]", eq.x, eq.y),
                     fmt::format("residual {} N m, {} iterations from the run's end state", g4(eq.residual), eq.iterations)});
  e.table.push_back({"exact equilibrium without SMC [m], printed (5.31) B21 = m2 (I2^2 + a1 l2 c2) + I2 in the controller's model",
                     "[1.608, -0.977]", fmt::format("[{:.4f}, {:.4f}]", eqt.x, eqt.y),
                     fmt::format("residual {} N m", g4(eqt.residual))});
  e.table.push_back({"final pose with STA + ISMC [m]", "goal [2, -2] tracked (Fig. 5.5)",
                     "[" + g4(m1["final_x"].get<double>()) + ", " + g4(m1["final_y"].get<double>()) + "]", ""});
  e.table.push_back({"RMS (x, y) to the ideal impedance [m], no SMC / STA",
                     "drift / accurate",
                     g4(m0["rms_x_to_ideal"].get<double>()) + ", " + g4(m0["rms_y_to_ideal"].get<double>()) + " / " +
                         g4(m1["rms_x_to_ideal"].get<double>()) + ", " + g4(m1["rms_y_to_ideal"].get<double>()),
                     ""});
  double viol[4];
  for (std::size_t i = 0; i < 4; ++i) {
    viol[i] = e.runs[2 + i].metrics["rms_y_violation"].get<double>();
    e.table.push_back({"RMS / max |y - y_p| [m], " + e.runs[2 + i].name,
                       i % 2 == 0 ? (i < 2 ? "drift (Fig. 5.7a)" : "significant violation (Fig. 5.7b)")
                                  : "much smaller with sigma_0",
                       g4(viol[i]) + " / " + g4(e.runs[2 + i].metrics["max_abs_y_violation"].get<double>()), ""});
  }
  const double err_no = std::hypot(m0["final_x"].get<double>() - 2.0, m0["final_y"].get<double>() + 2.0);
  const double err_sta = std::hypot(m1["final_x"].get<double>() - 2.0, m1["final_y"].get<double>() + 2.0);
  const double typo_dev = std::max(std::fabs(eqt.x - 1.608), std::fabs(eqt.y + 0.977));
  const bool typo_matches = typo_dev < 5e-4;
  const bool stated_matches = std::fabs(eq.x - 1.608) < 5e-4 && std::fabs(eq.y + 0.977) < 5e-4;
  e.claims.push_back({"the final pose without SMC is [1.608, -0.977] (5.4.1)", stated_matches,
                      fmt::format("stated model: [{:.3f}, {:.3f}]; with the printed B21 typo in the controller's model: "
                                  "[{:.4f}, {:.4f}] ({}: largest deviation {} m)",
                                  eq.x, eq.y, eqt.x, eqt.y,
                                  typo_matches ? "the thesis's to 3 decimals" : typo_dev < 2e-3 ? "the thesis's to within 2e-3 m"
                                                                                              : "not the thesis's",
                                  g4(typo_dev))});
  e.claims.push_back({"without SMC the final pose has a large static error; STA + ISMC reaches the goal",
                      err_no > 0.1 && err_sta < 0.1 * err_no,
                      "|x - x*| no SMC " + g4(err_no) + " m, STA " + g4(err_sta) + " m"});
  e.claims.push_back({"the null-space surface sigma_0 reduces the y-constraint violation (both profiles)",
                      viol[1] < viol[0] && viol[3] < viol[2],
                      "y = 0: " + g4(viol[0]) + " -> " + g4(viol[1]) + "; trapezoid: " + g4(viol[2]) + " -> " + g4(viol[3])});
  e.plots = {PlotSpec{"end effector x", "t [s]", "m", {{0, "x", "no SMC"}, {1, "x", "STA + ISMC"}, {1, "x_ideal", "ideal", "t", true}}, {}},
             PlotSpec{"end effector y", "t [s]", "m", {{0, "y", "no SMC"}, {1, "y", "STA + ISMC"}, {1, "y_ideal", "ideal", "t", true}}, {}},
             PlotSpec{"redundancy: y against its constraint", "t [s]", "m",
                      {{2, "y", "y=0, no sigma0"}, {3, "y", "y=0, sigma0"}, {4, "y", "TVP, no sigma0"}, {5, "y", "TVP, sigma0"},
                       {4, "y_ref", "TVP", "t", true}}, {}}};
  e.deviations = fmt::format(
      "Read the thesis's final pose without SMC as the static equilibrium of its model: solving the static balance of the "
      "stated model (B symmetric, l2^2 in B21) gives [{:.3f}, {:.3f}], not [1.608, -0.977]; with the printed (5.31) "
      "B21 (I2^2 where l2^2 is meant) in the controller's model it gives [{:.4f}, {:.4f}] ({} m from the thesis's), "
      "so the thesis's run most likely had the typo in its controller model (the printed pose is at most a snapshot of "
      "a run that was still settling, as ours is). Our {} s run has not settled (it ends at [{}, {}]). We use the estimated B, C, g in the inverse "
      "dynamics, friction unknown to the controller; the Coriolis choice does not matter for the motion (same C qd). "
      "Redundancy: sigma_0 cuts the RMS y violation by {}x (y = 0) and {}x (trapezoid); in our runs the violation "
      "without sigma_0 is dominated by the initial transient, so the trapezoidal profile {} a larger violation than "
      "y = 0 as Fig. 5.7b does",
      eq.x, eq.y, eqt.x, eqt.y, g4(typo_dev), num(base.duration), g4(m0["final_x"].get<double>()), g4(m0["final_y"].get<double>()),
      g4(viol[0] / viol[1]), g4(viol[2] / viol[3]), viol[2] > viol[0] ? "shows" : "does not show");
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail

namespace teletune::sim {

ArmEquilibrium arm2dof_static_equilibrium(bool printed_b21_typo, double q1_0, double q2_0) {
  return detail::solve_arm_equilibrium(printed_b21_typo, q1_0, q2_0);
}

std::vector<double> arm2dof_no_smc_pose(double duration) {
  detail::ArmRun a;
  a.smc = false;
  a.duration = duration;
  const Run r = detail::arm_run("no_smc", a);
  return {r.metrics["final_x"].get<double>(), r.metrics["final_y"].get<double>(), r.metrics["final_q1"].get<double>(),
          r.metrics["final_q2"].get<double>()};
}

}  // namespace teletune::sim
