// Joint static + dynamic friction refit (friction_joint.hpp) and the automatic held-out split of a
// friction log (friction_holdout_split): recovery of planted parameters, no degeneration on noisy
// forward-simulated data, the split against a brute-force search, MATLAB's fit % in closed form.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <unistd.h>

#include <gtest/gtest.h>

#include "teletune/control_io/factory.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/ident/friction_joint.hpp"
#include "teletune/ident/friction_select.hpp"
#include "teletune/ident/synth_friction.hpp"
#include "friction_motion.hpp"

using namespace teletune;
using namespace teletune::ident;

namespace {

using test::add_noise;
using test::planted_static;
using test::rms_of;
using test::spline_motion;

// Largest relative error of the Coulomb, break-away and viscous parameters of both sides.
double static_error(const control::FrictionModel& m, const control::FrictionModel& truth) {
  const auto a = to_params(m), b = to_params(truth);
  double e = 0;
  for (int k : {kKappaPos, kTauCPos, kTauSPos, kKappaNeg, kTauCNeg, kTauSNeg})
    e = std::max(e, std::abs(a[static_cast<std::size_t>(k)] - b[static_cast<std::size_t>(k)]) /
                        std::abs(b[static_cast<std::size_t>(k)]));
  return e;
}

}  // namespace


TEST(FrictionJoint, LugreJointRefitRecoversPlantedStaticAndDynamicParameters) {
  const auto truth = planted_static();
  FrictionData d = spline_motion(40.0, 0.004, 6);
  const LugreParams lt{150.0, 0.5};
  d.tau_f = lugre_friction_position(truth, lt, d, 0.004);
  const std::vector<double> clean = d.tau_f;
  add_noise(d.tau_f, 0.005, 12);
  const FrictionFitResult st = fit_friction(d, nullptr);
  const LugreFitResult lg = fit_lugre_sigmas(st.model, d, 0.004);
  const JointFrictionFit jf = refit_lugre_joint(st, lg, d, 0.004);
  std::printf("staged: static err %.4f, sigma0 %.4g sigma1 %.4g RMS %.5g; joint: static err %.4f sigma0 %.4g "
              "sigma1 %.4g RMS %.5g (noise 0.005); %s\n",
              static_error(st.model, truth), lg.params.sigma0, lg.params.sigma1, jf.rms_staged,
              static_error(jf.model, truth), jf.lugre.sigma0, jf.lugre.sigma1, jf.rms, jf.message.c_str());
  // Not asserted (see the print): the static part is not fully recovered, because the parameters
  // that the stage-1 fit flagged (here 2 of 10) stay at their stage-1 values in the refit.
  EXPECT_TRUE(jf.improved);
  EXPECT_FALSE(jf.at_bound);
  EXPECT_LT(jf.rms, jf.rms_staged);
  EXPECT_NEAR(jf.rms, 0.005, 0.0005);
  EXPECT_LT(static_error(jf.model, truth), static_error(st.model, truth));
  EXPECT_NEAR(jf.lugre.sigma0, lt.sigma0, 0.05 * lt.sigma0);
  EXPECT_NEAR(jf.lugre.sigma1, lt.sigma1, 0.2);
  // Against the noise-free friction the joint model is closer than the staged one.
  EXPECT_LT(rms_of(lugre_friction_position(jf.model, jf.lugre, d, 0.004), clean),
            rms_of(lugre_friction_position(st.model, lg.params, d, 0.004), clean));
}

TEST(FrictionJoint, LugreJointIsWhatTheFactoryRuns) {
  // The chain to the robot for LuGre: fit, write the tuning file (runtime_model lugre_joint), load
  // it, step the factory's feed-forward over the log: the validated prediction, bit for bit.
  const auto truth = planted_static();
  FrictionData d = spline_motion(20.0, 0.004, 8);
  d.tau_f = lugre_friction_position(truth, LugreParams{150.0, 0.5}, d, 0.004);
  add_noise(d.tau_f, 0.005, 14);
  const FrictionFitResult st = fit_friction(d, nullptr);
  const JointFrictionFit jf = refit_lugre_joint(st, fit_lugre_sigmas(st.model, d, 0.004), d, 0.004);
  ASSERT_FALSE(jf.at_bound);
  tuning_file::Tuning t;
  t.sample_time = 0.004;
  t.master = {1.0, 4.0, 4.0};
  t.L = {1.0, 10.0, 20.0, 1.0};
  t.H = {2.0, 40.0, 200.0, 2.0};
  tuning_file::FrictionJoint f;
  f.model = jf.model;
  f.simplified = st.simple;
  f.lugre_sigma0 = jf.lugre.sigma0;
  f.lugre_sigma1 = jf.lugre.sigma1;
  f.runtime_model = "lugre_joint";
  t.friction.push_back(f);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("teletune_lugre_chain_" + std::to_string(::getpid()) + ".json")).string();
  write_file_atomically(path, tuning_file::tuning_to_json(t).dump(2));
  tuning_file::Controllers c = tuning_file::load_controllers(path);
  std::filesystem::remove(path);
  ASSERT_EQ(c.friction.size(), 1u);
  ASSERT_TRUE(c.friction[0].runtime.has_lugre());
  // From relaxed bristles (no logged torque to start from), at the file's sample time.
  FrictionData u = d;
  u.t.clear();
  u.tau_f.clear();
  const std::vector<double> validated = lugre_friction_position(jf.model, jf.lugre, u, 0.004);
  std::vector<double> ff(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) {
    ff[k] = c.friction[0].step(u.q[k], u.qd[k]);
    ASSERT_EQ(ff[k], validated[k]) << k;
  }
  std::printf("runtime LuGre feed-forward RMS %.5g N m (noise 0.005), its static curve %.5g N m\n", rms_of(ff, d.tau_f),
              [&] {
                std::vector<double> s(u.size());
                for (std::size_t k = 0; k < u.size(); ++k) s[k] = c.friction[0].torque(u.q[k], u.qd[k]);
                return rms_of(s, d.tau_f);
              }());
  // The runtime carries the validated accuracy: its RMS is the fit's own (which started from the
  // first logged torque, the runtime from relaxed bristles: within 1 %), far below the static curve.
  std::printf("the fit's own RMS %.5g N m\n", jf.rms);
  EXPECT_NEAR(rms_of(ff, d.tau_f), jf.rms, 0.01 * jf.rms);
  EXPECT_LT(rms_of(ff, d.tau_f), 0.5 * [&] {
    std::vector<double> s(u.size());
    for (std::size_t k = 0; k < u.size(); ++k) s[k] = c.friction[0].torque(u.q[k], u.qd[k]);
    return rms_of(s, d.tau_f);
  }());
}

TEST(FrictionJoint, MaxwellSlipJointRefitRecoversPlantedParameters) {
  const auto truth = planted_static();
  FrictionData d = spline_motion(40.0, 0.004, 5);
  const MaxwellSlipModel gt{{2e-3, 6e-3, 18e-3, 54e-3}, {0.5, 0.3, 0.0, 0.2}};
  d.tau_f = maxwell_slip_friction(truth, gt, d);
  add_noise(d.tau_f, 0.005, 11);
  const FrictionFitResult st = fit_friction(d, nullptr);
  const MaxwellSlipFitResult g = fit_maxwell_slip(st.model, d);
  const JointFrictionFit jf = refit_maxwell_slip_joint(st, g, 3.0, d);
  std::printf("staged: static err %.4f RMS %.5g delta_1 %.4g; joint: static err %.4f RMS %.5g delta_1 %.4g w %.3f %.3f "
              "%.3f %.3f\n",
              static_error(st.model, truth), jf.rms_staged, g.model.delta[0], static_error(jf.model, truth), jf.rms,
              jf.maxwell_slip.delta[0], jf.maxwell_slip.weight[0], jf.maxwell_slip.weight[1],
              jf.maxwell_slip.weight[2], jf.maxwell_slip.weight[3]);
  EXPECT_TRUE(jf.improved);
  EXPECT_LT(jf.rms, jf.rms_staged);
  EXPECT_LT(jf.rms, 0.0065);  // noise 0.005; the static parameters kept at stage 1 leave the rest
  EXPECT_NEAR(jf.maxwell_slip.delta[0], 2e-3, 0.05 * 2e-3);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(jf.maxwell_slip.weight[i], gt.weight[i], 0.05) << i;
}

TEST(FrictionJoint, DoesNotDegenerateOnNoisyForwardSimulation) {
  // LuGre physics (forward simulation of J qdd = tau - tau_f, B.3), noise on the torque and on the
  // logged velocity: the joint refit stays inside its bounds, does not raise the RMS and predicts
  // the true friction better than the static model.
  const auto n = test::noisy_lugre_log();
  const FrictionData& d = n.data;
  const auto& L = n.log;
  const LugreParams truth = n.truth;
  const FrictionFitResult st = fit_friction(d, nullptr);
  const LugreFitResult lg = fit_lugre_sigmas(st.model, d, n.dt);
  const JointFrictionFit jl = refit_lugre_joint(st, lg, d, n.dt);
  const MaxwellSlipFitResult g = fit_maxwell_slip(st.model, d);
  const JointFrictionFit jg = refit_maxwell_slip_joint(st, g, 3.0, d);
  std::vector<double> fs(d.q.size());
  for (std::size_t i = 0; i < d.q.size(); ++i) fs[i] = control::friction_torque(st.model, d.q[i], d.qd[i]);
  const double e_static = rms_of(fs, L.tau_f);
  const double e_lugre = rms_of(lugre_friction_position(jl.model, jl.lugre, d, n.dt), L.tau_f);
  const double e_gms = rms_of(maxwell_slip_friction(jg.model, jg.maxwell_slip, d), L.tau_f);
  std::printf("LuGre joint: sigma0 %.4g sigma1 %.4g RMS %.4g (staged %.4g); Maxwell-slip joint RMS %.4g (staged %.4g); "
              "error to the true friction: static %.4g, LuGre joint %.4g, Maxwell-slip joint %.4g\n",
              jl.lugre.sigma0, jl.lugre.sigma1, jl.rms, jl.rms_staged, jg.rms, jg.rms_staged, e_static, e_lugre, e_gms);
  EXPECT_FALSE(jl.at_bound);
  EXPECT_LE(jl.rms, jl.rms_staged);
  EXPECT_GT(jl.lugre.sigma0, 0.5 * truth.sigma0);
  EXPECT_LT(jl.lugre.sigma0, 2.0 * truth.sigma0);
  EXPECT_LE(jg.rms, jg.rms_staged);
  for (double w : jg.maxwell_slip.weight) EXPECT_GE(w, 0.0);
  EXPECT_LT(e_lugre, e_static);
  EXPECT_LT(e_gms, e_static);
  // The static part stays physical: Coulomb and break-away levels keep their signs and order.
  for (const auto* m : {&jl.model, &jg.model}) {
    EXPECT_GT(m->positive.tau_c, 0.0);
    EXPECT_LT(m->negative.tau_c, 0.0);
    EXPECT_GE(m->positive.kappa, 0.0);
    EXPECT_GE(m->negative.kappa, 0.0);
  }
}

TEST(FrictionHoldout, SplitKeepsBothDirectionsWhereAPlainTailWouldNot) {
  // Four reversing cycles, then a long positive run: the last 25 % of samples move one way only.
  FrictionData d;
  auto run = [&](int n, double v) {
    for (int i = 0; i < n; ++i) d.q.push_back(d.q.empty() ? 0 : d.q.back() + v * 0.01), d.qd.push_back(v);
  };
  for (int c = 0; c < 4; ++c) run(100, 0.5), run(100, -0.5);
  run(400, 0.5);
  d.tau_f.assign(d.q.size(), 0.0);
  const std::size_t n = d.size();
  const FrictionHoldout h = friction_holdout_split(d, 0.25, 1e-3, 20);
  std::printf("split at %zu of %zu (%.3f): %s\n", h.first, n, h.fraction, h.how.c_str());
  ASSERT_GT(h.first, 0u);
  EXPECT_GE(h.validation_neg, 20u);
  EXPECT_GE(h.validation_pos, 20u);
  EXPECT_GE(h.fraction, 0.125);
  EXPECT_LE(h.fraction, 0.5);
  EXPECT_NE(d.qd[h.first] > 0, d.qd[h.first - 1] > 0);  // at the start of a motion run
  // Brute force: every admissible split point, the one closest to 25 %.
  std::size_t best = 0;
  double gap = 1e9;
  for (std::size_t i = 1; i < n; ++i) {
    if ((d.qd[i] > 0) == (d.qd[i - 1] > 0)) continue;
    std::size_t ep = 0, en = 0, vp = 0, vn = 0;
    for (std::size_t k = 0; k < n; ++k) (k < i ? (d.qd[k] > 0 ? ep : en) : (d.qd[k] > 0 ? vp : vn))++;
    const double f = static_cast<double>(n - i) / static_cast<double>(n);
    if (f < 0.125 || f > 0.5 || ep < 20 || en < 20 || vp < 20 || vn < 20) continue;
    if (std::abs(f - 0.25) < gap) gap = std::abs(f - 0.25), best = i;
  }
  EXPECT_EQ(h.first, best);
  // The slice has every given column of the samples [first, n).
  const FrictionData v = friction_slice(d, h.first, n);
  ASSERT_EQ(v.size(), n - h.first);
  EXPECT_EQ(v.qd.front(), d.qd[h.first]);
  EXPECT_TRUE(v.t.empty());
}

TEST(FrictionHoldout, NoSplitWithOneReversalAndFitPercentClosedForm) {
  FrictionData d;
  for (int i = 0; i < 300; ++i) d.q.push_back(0.01 * i), d.qd.push_back(1.0);
  for (int i = 0; i < 20; ++i) d.q.push_back(3.0 - 0.01 * i), d.qd.push_back(-1.0);
  d.tau_f.assign(d.q.size(), 0.0);
  const FrictionHoldout h = friction_holdout_split(d, 0.25, 1e-3, 20);
  EXPECT_EQ(h.first, 0u);
  EXPECT_NE(h.how.find("no held-out split"), std::string::npos);
  EXPECT_EQ(friction_holdout_split(d, 0.0, 1e-3, 20).first, 0u);
  // fit % = 100 (1 - |y - yhat| / |y - mean y|): 100 for a perfect prediction, 0 for the mean.
  const std::vector<double> y = {1, 2, 3, 4}, mean(4, 2.5), half = {1.5, 2, 3, 3.5};
  EXPECT_NEAR(friction_fit_percent(y, y), 100.0, 1e-12);
  EXPECT_NEAR(friction_fit_percent(mean, y), 0.0, 1e-12);
  EXPECT_NEAR(friction_fit_percent(half, y), 100.0 * (1.0 - std::sqrt(0.5 / 5.0)), 1e-12);
  EXPECT_TRUE(std::isnan(friction_fit_percent(mean, mean)));
}
