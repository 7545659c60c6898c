// Frictional memory (friction_joint.hpp: memory_friction, refit_memory_joint): the lagged velocity
// against its closed form, the limits T_L -> 0 (the static model) and jittered time stamps (the
// exact step), recovery of a planted lag and static part from a noisy log, no harm on a log without
// memory, and model selection ranking it first where it is the truth.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "teletune/control/friction_ff.hpp"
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

// A purely viscous, symmetric model without smoothing: its friction is kappa times the velocity
// it is given, so memory_friction returns kappa v_L.
control::FrictionModel viscous(double kappa) {
  control::FrictionModel m;
  m.positive.kappa = m.negative.kappa = kappa;
  m.qd_threshold = 0;
  return m;
}

}  // namespace

TEST(FrictionMemory, LaggedVelocityOfAStepIsTheFirstOrderResponse) {
  // qd steps from 0 to 1 at sample 1: v_L[k] = 1 - exp(-k h / T) exactly (velocity held at its end
  // value over each step), with and without time stamps.
  const double h = 0.002, T = 0.05;
  FrictionData d;
  for (int k = 0; k < 200; ++k) {
    d.q.push_back(0.0);
    d.qd.push_back(k == 0 ? 0.0 : 1.0);
  }
  const std::vector<double> v = memory_friction(viscous(1.0), T, d, h);
  for (int k = 0; k < 200; ++k) EXPECT_NEAR(v[static_cast<std::size_t>(k)], 1 - std::exp(-k * h / T), 1e-12) << k;
  for (int k = 0; k < 200; ++k) d.t.push_back(k * h);
  const std::vector<double> vt = memory_friction(viscous(1.0), T, d, 1.0 /* not used: t is given */);
  for (int k = 0; k < 200; ++k) EXPECT_NEAR(vt[static_cast<std::size_t>(k)], v[static_cast<std::size_t>(k)], 1e-12);
}

TEST(FrictionMemory, JitteredStampsUseTheirOwnStepAndTinyLagIsTheStaticModel) {
  FrictionData d = spline_motion(10.0, 0.004, 3);
  // Jitter the stamps (+-1 ms): each step then uses exp(-h_k / T), checked against a brute-force
  // recursion written here; and T_L = 1e-9 s reproduces the static model to rounding.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.001, 0.001);
  for (std::size_t k = 1; k + 1 < d.t.size(); ++k) d.t[k] += u(rng);
  const double T = 0.03;
  const auto m = planted_static();
  const std::vector<double> f = memory_friction(m, T, d, 0.004);
  double v = d.qd[0];
  for (std::size_t k = 0; k < d.size(); ++k) {
    if (k > 0) {
      const double a = std::exp(-(d.t[k] - d.t[k - 1]) / T);
      v = a * v + (1 - a) * d.qd[k];
    }
    ASSERT_NEAR(f[k], control::friction_torque(m, d.q[k], v), 1e-12) << k;
  }
  const std::vector<double> f0 = memory_friction(m, 1e-9, d, 0.004);
  for (std::size_t k = 0; k < d.size(); ++k) ASSERT_NEAR(f0[k], control::friction_torque(m, d.q[k], d.qd[k]), 1e-12);
  // Bad input is refused, not turned into NaN.
  EXPECT_THROW(memory_friction(m, 0.0, d, 0.004), std::invalid_argument);
  FrictionData bad = d;
  bad.t.clear();
  EXPECT_THROW(memory_friction(m, T, bad, 0.0), std::invalid_argument);
}

TEST(FrictionMemory, RefitRecoversAPlantedLagAndTheStaticPart) {
  const auto truth = planted_static();
  FrictionData d = spline_motion(40.0, 0.004, 6);
  const double T_true = 0.04;
  d.tau_f = memory_friction(truth, T_true, d, 0.004);
  const std::vector<double> clean = d.tau_f;
  add_noise(d.tau_f, 0.005, 12);
  const FrictionFitResult st = fit_friction(d, nullptr);
  const JointFrictionFit jf = refit_memory_joint(st, d, 0.004, FrictionFitOptions{});
  std::printf("planted T_L %.4g s -> %.5g s; RMS %.5g (noise 0.005); %s\n", T_true, jf.memory_time, jf.rms,
              jf.message.c_str());
  EXPECT_TRUE(jf.converged) << jf.message;
  EXPECT_FALSE(jf.at_bound);
  EXPECT_NEAR(jf.memory_time, T_true, 0.02 * T_true);
  EXPECT_NEAR(jf.rms, 0.005, 0.0005);  // down to the noise
  EXPECT_EQ(jf.parameters, jf.free_static + 1);
  // The static part is closer to the truth than the static fit's (which absorbed the lag), and the
  // prediction is within 2/5 of the noise of the noise-free friction. (The levels themselves trade
  // a little with T_L: kappa- and tau_c- are 4-6 % off at this noise.)
  auto static_error = [&](const control::FrictionModel& m) {
    const auto a = to_params(m), b = to_params(truth);
    double e = 0;
    for (int k : {kKappaPos, kTauCPos, kTauSPos, kKappaNeg, kTauCNeg, kTauSNeg})
      e = std::max(e, std::abs(a[static_cast<std::size_t>(k)] - b[static_cast<std::size_t>(k)]) /
                          std::abs(b[static_cast<std::size_t>(k)]));
    return e;
  };
  std::printf("largest relative error of kappa, tau_c, tau_s: static fit %.4f, memory refit %.4f\n",
              static_error(st.model), static_error(jf.model));
  EXPECT_LT(static_error(jf.model), static_error(st.model));
  EXPECT_LT(rms_of(memory_friction(jf.model, jf.memory_time, d, 0.004), clean), 0.002);
  // Selection on a second log of the same joint (another seed): frictional_memory first.
  FrictionData v = spline_motion(20.0, 0.004, 9);
  v.tau_f = memory_friction(truth, T_true, v, 0.004);
  add_noise(v.tau_f, 0.005, 13);
  DynamicFrictionFits dyn;
  dyn.dt = 0.004;
  dyn.memory_joint = &jf;
  const FrictionModelSelection sel = select_friction_model(st, v, dyn);
  ASSERT_EQ(sel.best, "frictional_memory");
  EXPECT_EQ(sel.models.front().parameters, static_cast<std::size_t>(jf.parameters));
  EXPECT_NEAR(sel.models.front().rms, 0.005, 0.0007);
  EXPECT_EQ(sel.best_aic, "frictional_memory");
}

TEST(FrictionMemory, NoHarmWithoutMemory) {
  // A static log: the refit never ends above the static model, and a lag, if kept, is short
  // (below two samples) and changes the prediction by less than the noise.
  const auto truth = planted_static();
  FrictionData d = spline_motion(40.0, 0.004, 6);
  for (std::size_t k = 0; k < d.size(); ++k) d.tau_f.push_back(control::friction_torque(truth, d.q[k], d.qd[k]));
  add_noise(d.tau_f, 0.005, 12);
  const FrictionFitResult st = fit_friction(d, nullptr);
  const JointFrictionFit jf = refit_memory_joint(st, d, 0.004, FrictionFitOptions{});
  std::vector<double> fs(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) fs[k] = control::friction_torque(st.model, d.q[k], d.qd[k]);
  std::printf("static log: T_L %.4g s, RMS %.6g (static %.6g); %s\n", jf.memory_time, jf.rms, rms_of(fs, d.tau_f),
              jf.message.c_str());
  EXPECT_LE(jf.rms, rms_of(fs, d.tau_f) * (1 + 1e-9));
  EXPECT_LT(jf.memory_time, 2 * 0.004);
}

TEST(FrictionMemory, HeldOutTailIsScoredFromTheStateTheHeadLeft) {
  // select_friction_model with `history`: the dynamic models run through the head first, so the
  // tail's score is that of the whole-log prediction cut to the tail (brute force here), and
  // lower than from a cold start at the tail's first sample.
  const auto truth = planted_static();
  FrictionData d = spline_motion(30.0, 0.004, 6);
  d.tau_f = memory_friction(truth, 0.05, d, 0.004);
  add_noise(d.tau_f, 0.005, 12);
  const std::size_t cut = d.size() * 3 / 4;
  const FrictionData head = friction_slice(d, 0, cut), tail = friction_slice(d, cut, d.size());
  const FrictionFitResult st = fit_friction(head, nullptr);
  const JointFrictionFit jf = refit_memory_joint(st, head, 0.004, FrictionFitOptions{});
  std::vector<double> whole = memory_friction(jf.model, jf.memory_time, d, 0.004);
  whole.erase(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(cut));
  const FrictionModelScore brute =
      score_friction_prediction("frictional_memory", static_cast<std::size_t>(jf.parameters), whole, tail,
                                st.model.qd_threshold);
  DynamicFrictionFits dyn;
  dyn.dt = 0.004;
  dyn.memory_joint = &jf;
  const FrictionModelSelection cold = select_friction_model(st, tail, dyn);
  dyn.history = &head;
  const FrictionModelSelection warm = select_friction_model(st, tail, dyn);
  auto rms_in = [](const FrictionModelSelection& s) {
    for (const auto& m : s.models)
      if (m.name == "frictional_memory") return m.rms;
    return -1.0;
  };
  std::printf("tail RMS: warm %.6g, brute force %.6g, cold start %.6g\n", rms_in(warm), brute.rms, rms_in(cold));
  EXPECT_NEAR(rms_in(warm), brute.rms, 1e-15);
  EXPECT_LE(rms_in(warm), rms_in(cold));
  EXPECT_EQ(warm.models.size(), cold.models.size());
}

TEST(FrictionMemory, WhatIsValidatedIsWhatTheFactoryRuns) {
  // The chain a user takes to the robot: fit the memory model, write it to a tuning file, load the
  // file, build the runtime feed-forward, step it over the log. Its torques are the prediction the
  // model was validated with, bit for bit (one code path: memory_friction steps the same class).
  const auto truth = planted_static();
  FrictionData d = spline_motion(20.0, 0.004, 7);
  d.tau_f = memory_friction(truth, 0.04, d, 0.004);
  add_noise(d.tau_f, 0.005, 21);
  const FrictionFitResult st = fit_friction(d, nullptr);
  const JointFrictionFit jf = refit_memory_joint(st, d, 0.004, FrictionFitOptions{});
  ASSERT_GT(jf.memory_time, 0.02);
  tuning_file::Tuning t;
  t.sample_time = 0.004;
  t.master = {1.0, 4.0, 4.0};
  t.L = {1.0, 10.0, 20.0, 1.0};
  t.H = {2.0, 40.0, 200.0, 2.0};
  tuning_file::FrictionJoint f;
  f.model = jf.model;
  f.simplified = st.simple;
  f.memory_time = jf.memory_time;
  f.runtime_model = "frictional_memory";
  t.friction.push_back(f);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("teletune_memory_chain_" + std::to_string(::getpid()) + ".json")).string();
  write_file_atomically(path, tuning_file::tuning_to_json(t).dump(2));
  tuning_file::Controllers c = tuning_file::load_controllers(path);
  std::filesystem::remove(path);
  ASSERT_EQ(c.friction.size(), 1u);
  EXPECT_EQ(c.friction[0].runtime.memory_time(), jf.memory_time);
  // The log without time stamps: the runtime steps at the file's sample time, the log's dt.
  FrictionData u = d;
  u.t.clear();
  const std::vector<double> validated = memory_friction(jf.model, jf.memory_time, u, 0.004);
  for (std::size_t k = 0; k < u.size(); ++k) ASSERT_EQ(c.friction[0].step(u.q[k], u.qd[k]), validated[k]) << k;
  // And the runtime model carries the validated accuracy: down to the noise, far below the static
  // curve evaluated at the raw velocity (what ran before the lag was in the file).
  c.friction[0].runtime.reset();
  std::vector<double> ff(u.size()), stat(u.size());
  for (std::size_t k = 0; k < u.size(); ++k)
    ff[k] = c.friction[0].step(u.q[k], u.qd[k]), stat[k] = c.friction[0].torque(u.q[k], u.qd[k]);
  std::printf("runtime feed-forward RMS %.5g N m (noise 0.005); the static curve of the same part %.5g N m\n",
              rms_of(ff, d.tau_f), rms_of(stat, d.tau_f));
  EXPECT_LT(rms_of(ff, d.tau_f), 0.0056);
  EXPECT_GT(rms_of(stat, d.tau_f), 2 * rms_of(ff, d.tau_f));
}
