#pragma once
// Shared setup of the dynamic-friction tests (test_presliding.cpp, test_friction_joint.cpp,
// test_friction_memory.cpp): a position-controlled spline motion with reversals, seeded noise, the
// planted static model of the refits, and the RMS of a difference.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "teletune/ident/friction_fit.hpp"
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

// RMS of a - b (same sizes).
inline double rms_of(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / static_cast<double>(a.size()));
}

}  // namespace teletune::ident::test
