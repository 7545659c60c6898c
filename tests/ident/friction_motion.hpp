#pragma once
// Shared setup of the dynamic-friction tests (test_presliding.cpp, test_friction_joint.cpp,
// test_friction_memory.cpp): a position-controlled spline motion with reversals, seeded noise, the
// planted static model of the refits, a noisy LuGre forward simulation, and the RMS of a difference.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "teletune/ident/friction_fit.hpp"
#include "teletune/ident/lugre.hpp"
#include "teletune/ident/synth_friction.hpp"

namespace teletune::ident::test {

// A position-controlled spline motion (synth_friction kSpline): exact q, qd and t, with reversals;
// tau_f left empty for the test to fill.
inline FrictionData spline_motion(double duration, double dt, std::uint64_t seed) {
  SynthFrictionOptions o;
  o.experiment = SynthExperiment::kSpline;
  o.duration = duration;
  o.dt = dt;
  o.seed = seed;
  const auto L = synth_friction_log(SynthJoint{}, o);
  FrictionData d;
  d.q = L.q;
  d.qd = L.qd;
  d.t = L.t;
  return d;
}

// Gaussian noise of standard deviation sd added in place (std::mt19937_64 seeded by `seed`).
inline void add_noise(std::vector<double>& x, double sd, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, sd);
  for (double& v : x) v += n(rng);
}

// Table B.1 with a Stribeck speed of 2 rad/s (alpha = 0.5 s/rad), so that the spline motion (speeds
// up to a few rad/s) determines the Stribeck part on both sides: every static parameter is then
// free in the dynamic refits.
inline control::FrictionModel planted_static() {
  auto m = table_b1_model();
  m.positive.alpha = m.negative.alpha = 0.5;
  return m;
}

// LuGre physics (forward simulation of J qdd = tau - tau_f, B.3, with sigma0 = 200, sigma1 = 1) over
// 12 s at 2 ms with torque noise 0.01 N m, then noise 0.01 rad/s on the logged velocity (what makes
// sgn(qd) useless at rest): the log for the "does not degenerate" tests. data.tau_f = tau - J qdd
// (noisy); log.tau_f is the true friction.
struct NoisyLugreLog {
  LugreParams truth{200.0, 1.0};
  double dt = 0.002;
  SynthFrictionLog log;
  FrictionData data;
};
inline NoisyLugreLog noisy_lugre_log() {
  NoisyLugreLog r;
  SynthJoint j;
  SynthFrictionOptions o;
  o.duration = 12;
  o.dt = r.dt;
  o.noise_tau = 0.01;
  r.log = synth_lugre_log(j, r.truth, o);
  r.data.q = r.log.q, r.data.qd = r.log.qd, r.data.t = r.log.t;
  add_noise(r.data.qd, 0.01, 21);
  for (std::size_t i = 0; i < r.log.q.size(); ++i) r.data.tau_f.push_back(r.log.tau[i] - j.inertia * r.log.qdd[i]);
  return r;
}

// RMS of a - b (same sizes).
inline double rms_of(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / static_cast<double>(a.size()));
}

}  // namespace teletune::ident::test
