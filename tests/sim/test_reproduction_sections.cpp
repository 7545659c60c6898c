// The reproduction report's sections added for issue 14, checked against independent computations:
// - arm-7dof / data/scenarios/arm7_smc.json: the controller's model has the inertia exact and
//   n = C qd + g scaled by 0.8 (from the file), checked on B and n at seeded random states and on
//   the first commanded torque of a run (B v + 0.8 n + F qd, v by hand from (5.7)); the built-in
//   (the file compiled in) gives the same run as the file from disk, bit for bit;
// - differentiators: the thesis's plain explicit Euler runs beside the tool's discretisation, equal
//   to it for order 1 (no Taylor terms), different for order 2;
// - transparency: the H it reports is tune's (make_profiles on tune's L with the CLI's defaults),
//   its force fidelity within the tolerance, the figure's lib/network Kt agrees with lib/tuning's
//   closed form, and (4.26) holds.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "teletune/core/json.hpp"
#include "teletune/sim/arm_scenario.hpp"
#include "teletune/sim/experiments.hpp"
#include "teletune/sim/kdl_arm.hpp"
#include "teletune/tuning/profiles.hpp"
#include "teletune/tuning/tuner.hpp"

namespace ts = teletune::sim;

namespace {

const std::string kScenario = std::string(TELETUNE_SOURCE_DIR) + "/data/scenarios/arm7_smc.json";

ts::ArmScenario arm7_scenario() { return ts::arm_scenario_from_json(teletune::parse_json_file(kScenario), kScenario); }

const ts::Run& run(const ts::ExperimentResult& e, const std::string& name) {
  for (const auto& r : e.runs)
    if (r.name == name) return r;
  throw std::runtime_error("no run " + name);
}

}  // namespace

// Thesis 5.5: n_hat = 0.8 n, B exact, STA + ISMC with Bbar = I, Cbar = 10 I, gbar = 25 I.
TEST(ReproductionArm7, ScenarioUnderestimatesOnlyCAndG) {
  const ts::ArmScenario s = arm7_scenario();
  EXPECT_EQ(s.nonlinear_scale, 0.8);
  EXPECT_EQ(s.inertial_scale, 1.0);
  EXPECT_EQ(s.options.model_nonlinear_scale, 0.8);
  EXPECT_EQ(s.options.controller, ts::ArmControllerKind::kJointSmc);
  EXPECT_EQ(s.options.smc_law, ts::ArmSlidingLaw::kSuperTwisting);
  EXPECT_TRUE(s.options.smc_integral_sliding);
  EXPECT_EQ(s.options.smc_Bbar, 1.0);
  EXPECT_EQ(s.options.smc_Cbar, 10.0);
  EXPECT_EQ(s.options.smc_gbar, 25.0);
  // The controller's model as simulate_arm builds it, against the real arm, at random states.
  const ts::KdlArm plant(s.plant), model_arm(s.model);
  const ts::KdlRobotModel<7, 3> kdl(model_arm);
  const ts::NonlinearScaledModel<7, 3> ctrl(kdl, s.options.model_nonlinear_scale);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::Matrix<double, 7, 1> q, qd, n_c, g_c;
    for (int i = 0; i < 7; ++i) {
      q(i) = u(rng);
      qd(i) = u(rng);
    }
    Eigen::Matrix<double, 7, 7> B_c, C_c;
    Eigen::MatrixXd B(7, 7), C(7, 7);
    Eigen::VectorXd n(7), g(7);
    ctrl.inertia(q, B_c);
    ctrl.nonlinear_terms(q, qd, n_c);
    ctrl.gravity(q, g_c);
    ctrl.coriolis(q, qd, C_c);
    plant.inertia(q, B);
    plant.nonlinear_terms(q, qd, n);
    plant.gravity(q, g);
    plant.coriolis_matrix(q, qd, C);
    const double sB = B.cwiseAbs().maxCoeff(), sn = n.cwiseAbs().maxCoeff();
    EXPECT_LE((B_c - B).cwiseAbs().maxCoeff(), 1e-12 * sB) << "inertia must be exact";
    EXPECT_LE((n_c - 0.8 * n).cwiseAbs().maxCoeff(), 1e-12 * sn) << "n = C qd + g scaled by 0.8";
    EXPECT_LE((g_c - 0.8 * g).cwiseAbs().maxCoeff(), 1e-12 * g.cwiseAbs().maxCoeff());
    EXPECT_LE((C_c - 0.8 * C).cwiseAbs().maxCoeff(), 1e-9 * (1 + C.cwiseAbs().maxCoeff()));
    EXPECT_GT((n_c - n).cwiseAbs().maxCoeff(), 0.1 * sn);  // the error is really there
  }
}

// The first torque of a run started off the reference: tau(0) = B v + 0.8 n + F qd with
// v = qdd_ref - (Cbar q~d + gbar q~) / Bbar (5.7) and the STA term zero (Sigma(t0) = 0, nu = 0).
TEST(ReproductionArm7, FirstTorqueIsExactInertiaAndScaledNonlinearTerms) {
  ts::ArmScenario s = arm7_scenario();
  ts::ArmSimOptions o = s.options;
  o.duration = o.T;
  Eigen::VectorXd q0 = s.center, qd0(7);
  for (int i = 0; i < 7; ++i) {
    q0(i) += 0.05 * (i + 1);
    qd0(i) = 0.1 * (i % 3) - 0.1;
  }
  o.q0 = q0;
  o.qd0 = qd0;
  const ts::KdlArm plant(s.plant), model(s.model);
  const ts::ArmSimResult r = ts::simulate_arm(plant, model, ts::sine_reference(s.center, s.amplitude, s.frequency), o);
  const double w = 2.0 * std::numbers::pi * s.frequency;
  Eigen::VectorXd v(7), tau(7), n(7), f(7);
  for (int i = 0; i < 7; ++i) {
    const double qt = q0(i) - s.center(i), qtd = qd0(i) - w * s.amplitude(i);  // q_ref(0) = center, qdd_ref(0) = 0
    v(i) = -(o.smc_Cbar * qtd + o.smc_gbar * qt) / o.smc_Bbar;
  }
  Eigen::MatrixXd B(7, 7);
  plant.inertia(q0, B);
  plant.nonlinear_terms(q0, qd0, n);
  plant.friction_torque(qd0, f);
  tau = B * v + 0.8 * n + f;
  for (int i = 0; i < 7; ++i)
    EXPECT_NEAR(r.trace[std::string("tau") + std::to_string(i + 1)][0], tau(i), 1e-9 * (1 + std::fabs(tau(i)))) << i;
}

// The built-in runs the file compiled in: the same run as the file read from disk.
TEST(ReproductionArm7, BuiltinIsTheScenarioFile) {
  ts::ExperimentOptions o;
  o.duration_scale = 0.25;
  const ts::ExperimentResult e = ts::run_builtin("arm-7dof", o);
  const ts::ExperimentResult f = ts::run_arm_scenario(arm7_scenario(), 0.25);
  const ts::Run& sta = run(e, "sta_ismc");
  EXPECT_EQ(sta.metrics.at("max_error").get<double>(), f.runs.at(0).metrics.at("max_error").get<double>());
  EXPECT_EQ(sta.metrics.at("rms_error").get<double>(), f.runs.at(0).metrics.at("rms_error").get<double>());
  EXPECT_EQ(sta.metrics.at("nonlinear_scale").get<double>(), 0.8);
  EXPECT_EQ(sta.metrics.at("inertial_scale").get<double>(), 1.0);
  EXPECT_LE(sta.metrics.at("model_check").at("max_abs_B_error").get<double>(), 1e-12);
  EXPECT_EQ(e.claims.size(), 3u);
  // without SMC the model error shows; STA + ISMC rejects it
  EXPECT_GT(run(e, "no_smc").metrics.at("max_error").get<double>(), 5.0 * sta.metrics.at("max_error").get<double>());
}

// App. A: the thesis's plain explicit Euler runs beside the tool's discretisation.
TEST(ReproductionDifferentiators, PlainEulerRunsBesideTheTool) {
  ts::ExperimentOptions o;
  o.duration_scale = 0.5;
  const ts::ExperimentResult e = ts::run_builtin("differentiators", o);
  for (const char* rn : {"no_noise", "noise"}) {
    const auto& m = run(e, rn).metrics;
    ASSERT_TRUE(m.contains("rms_levant_1_plain_euler")) << rn;
    ASSERT_TRUE(m.contains("rms_levant_2_plain_euler")) << rn;
    // order 1: no Taylor terms, so the two discretisations are the same computation
    EXPECT_EQ(m.at("max_abs_plain_euler_minus_tool_levant_1").get<double>(), 0.0) << rn;
    EXPECT_EQ(m.at("rms_levant_1_plain_euler").get<double>(), m.at("rms_levant_1").get<double>()) << rn;
    // order 2: the Taylor term h^2/2 z_2 on z_0 makes them differ
    EXPECT_GT(m.at("max_abs_plain_euler_minus_tool_levant_2").get<double>(), 1e-6) << rn;
    EXPECT_NE(m.at("rms_levant_2_plain_euler").get<double>(), m.at("rms_levant_2").get<double>()) << rn;
  }
  EXPECT_NE(e.deviations.find("plain explicit Euler"), std::string::npos);
}

// 4.3: the H of the section is tune's, and its numbers come from lib/network and lib/tuning.
TEST(ReproductionTransparency, ProfileHIsTunesAndMeetsFidelity) {
  const ts::ExperimentResult e = ts::run_builtin("transparency");
  const auto& m = run(e, "analysis").metrics;
  teletune::tuning::TuneOptions to;
  to.gate_delay = 0.004;  // tune --sample-time default
  const auto tr = teletune::tuning::tune(to);
  const teletune::tuning::ProfileOptions po;
  const auto pr = teletune::tuning::make_profiles(tr.params, po);
  EXPECT_EQ(m.at("scale").get<double>(), pr.scale);
  EXPECT_GT(pr.scale, 1.0);
  EXPECT_LE(m.at("H").at("kt_deviation_db").get<double>(), po.tolerance_db * (1 + 1e-9));
  EXPECT_GT(m.at("L").at("kt_deviation_db").get<double>(), po.tolerance_db);
  // the figure's Kt (lib/network's (4.31)) against lib/tuning's closed-form deviation over the band
  const ts::Trace& t = run(e, "analysis").trace;
  double worst = 0;
  for (std::size_t i = 0; i < t.rows(); ++i) {
    const double w = std::pow(10.0, t["logw"][i]);
    if (w >= po.wlo && w <= po.whi) worst = std::max(worst, std::fabs(t["kt_H_db"][i]));
  }
  EXPECT_LE(worst, m.at("H").at("kt_deviation_db").get<double>() + 1e-9);
  EXPECT_GE(worst, m.at("H").at("kt_deviation_db").get<double>() - 0.05);
  for (std::size_t i = 0; i < t.rows(); i += 50) {
    const double w = std::pow(10.0, t["logw"][i]);
    EXPECT_NEAR(std::pow(10.0, t["kt_H_db"][i] / 20.0), teletune::tuning::kt_over_kf(pr.H, 1.0, po, w), 1e-9) << w;
  }
  EXPECT_LT(m.at("ideal_eta_max_error").get<double>(), 1e-12);
  EXPECT_LT(m.at("ideal_eta_min").get<double>(), -1.0);
}
