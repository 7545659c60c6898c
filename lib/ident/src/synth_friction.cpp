#include "teletune/ident/synth_friction.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

namespace teletune::ident {
namespace {

// Portable seeded normal deviates: mt19937_64 (specified by the standard) + Box-Muller, so a seed
// gives the same log with any standard library.
class Gauss {
 public:
  explicit Gauss(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    double u1 = 0;
    do u1 = uniform(); while (u1 <= 0.0);
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    have_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }
  double uniform() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0;
  bool have_ = false;
};

// One branch of (B.4) (side fixed, no smoothing).
double branch(const control::FrictionSide& s, double q_o, double q, double qd) {
  return s.tau_c + (s.tau_s - s.tau_c) * std::exp(-s.alpha * std::abs(qd)) + s.kappa * qd +
         s.eta * (q + q_o);
}
double b4(const control::FrictionModel& m, double q, double qd) {
  return branch(qd >= 0 ? m.positive : m.negative, m.q_o, q, qd);
}

struct Kin {
  double q, qd, qdd;
};

// Trapezoidal move of signed distance D from rest to rest with cruise speed v0, acceleration a.
Kin trapezoid(double t, double q0, double D, double v0, double a) {
  const double sg = D >= 0 ? 1.0 : -1.0, d = std::abs(D);
  double ta = v0 / a, vc = v0;
  if (a * ta * ta > d) {  // triangular
    ta = std::sqrt(d / a);
    vc = a * ta;
  }
  const double tc = (d - a * ta * ta) / vc;
  const double T = 2 * ta + tc;
  t = std::clamp(t, 0.0, T);
  Kin k{};
  if (t < ta) {
    k = {0.5 * a * t * t, a * t, a};
  } else if (t < ta + tc) {
    k = {0.5 * a * ta * ta + vc * (t - ta), vc, 0.0};
  } else if (t < T) {
    const double u = T - t;
    k = {d - 0.5 * a * u * u, a * u, -a};
  } else {
    k = {d, 0.0, 0.0};
  }
  return {q0 + sg * k.q, sg * k.qd, sg * k.qdd};
}
double trapezoid_duration(double D, double v0, double a) {
  const double d = std::abs(D);
  double ta = v0 / a, vc = v0;
  if (a * ta * ta > d) {
    ta = std::sqrt(d / a);
    vc = a * ta;
  }
  return 2 * ta + (d - a * ta * ta) / vc;
}

}  // namespace

control::FrictionModel table_b1_model() {
  control::FrictionModel m;
  m.positive = {0.0214, 0.1386, 0.1714, 4.0, 0.0183};
  m.negative = {0.0253, -0.1008, -0.1870, 4.0, 0.0147};
  m.q_o = 0.0;
  m.qd_threshold = 0.005;
  return m;
}

std::vector<SynthJoint> synthetic_arm() {
  // Table 6.1: tau_c+, tau_c-, kappa+, kappa-.
  static const double t61[7][4] = {{1.9, -1.9, 0.05, 0.05},         {1.5, -1.5, 1.4214, 1.2527},
                                   {0.4, -0.35, 0.3188, 0.5255},    {0.55, -0.54, 0.75, 0.8},
                                   {0.2289, -0.2543, 0.0273, 0.0279}, {0.1414, -0.2156, 0.0318, 0.0213},
                                   {0.1033, -0.1135, 0.0474, 0.0436}};
  const control::FrictionModel b1 = table_b1_model();
  const double rs_p = b1.positive.tau_s / b1.positive.tau_c, rs_n = b1.negative.tau_s / b1.negative.tau_c;
  const double re_p = b1.positive.eta / b1.positive.tau_c, re_n = b1.negative.eta / -b1.negative.tau_c;
  std::vector<SynthJoint> arm;
  for (const auto& r : t61) {
    SynthJoint j;
    j.model.positive = {r[2], r[0], rs_p * r[0], 4.0, re_p * r[0]};
    j.model.negative = {r[3], r[1], rs_n * r[1], 4.0, re_n * -r[1]};
    const double scale = r[0] / b1.positive.tau_c;
    j.inertia = 0.01 * scale;
    const double peak = std::max({r[0] + 5.0 * r[2], -r[1] + 5.0 * r[3], 1.3 * rs_p * r[0], 1.3 * rs_n * -r[1]});
    j.amplitude = peak / 1.2;
    j.amplitude2 = 0.33 * j.amplitude;
    arm.push_back(j);
  }
  return arm;
}

const char* to_string(SynthExperiment e) {
  switch (e) {
    case SynthExperiment::kTorque: return "torque";
    case SynthExperiment::kSweep: return "sweep";
    case SynthExperiment::kSpline: return "spline";
  }
  return "?";
}
SynthExperiment synth_experiment_from_string(const std::string& s) {
  if (s == "torque") return SynthExperiment::kTorque;
  if (s == "sweep") return SynthExperiment::kSweep;
  if (s == "spline") return SynthExperiment::kSpline;
  throw std::invalid_argument(fmt::format("experiment '{}': expected torque, sweep or spline", s));
}

std::string SynthFrictionOptions::validate() const {
  auto pos = [](double x) { return x > 0 && std::isfinite(x); };
  if (!pos(dt)) return fmt::format("dt must be > 0 [s], got {}", dt);
  if (substeps < 1) return fmt::format("substeps must be >= 1, got {}", substeps);
  if (!(duration >= 0) || !std::isfinite(duration)) return "duration must be >= 0 [s]";
  if (duration / dt > 5e7) return "duration / dt exceeds 5e7 samples";
  if (!pos(frequency) || !(frequency2 >= 0)) return "frequency must be > 0 and frequency2 >= 0 [Hz]";
  if (!pos(sweep_speed) || !pos(sweep_range) || !pos(sweep_accel))
    return "sweep_speed, sweep_range and sweep_accel must be > 0";
  if (!pos(spline_knot_interval) || !pos(spline_range)) return "spline_knot_interval and spline_range must be > 0";
  if (!(noise_tau >= 0) || !(noise_q >= 0)) return "noise_tau and noise_q must be >= 0";
  return {};
}

SynthFrictionLog synth_friction_log(const SynthJoint& joint, const SynthFrictionOptions& o,
                                    int joint_index) {
  if (const std::string why = o.validate(); !why.empty())
    throw std::invalid_argument("SynthFrictionOptions: " + why);
  if (!(joint.inertia > 0)) throw std::invalid_argument("SynthJoint.inertia must be > 0");
  const control::FrictionModel& m = joint.model;
  const double J = joint.inertia;
  Gauss noise(o.seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(joint_index) * 7919u +
              static_cast<std::uint64_t>(o.experiment));
  SynthFrictionLog L;
  auto push = [&](double t, double q, double qd, double qdd, double tau, double tf) {
    L.t.push_back(t);
    L.q.push_back(q);
    L.qd.push_back(qd);
    L.qdd.push_back(qdd);
    L.tau.push_back(tau);
    L.tau_f.push_back(tf);
  };

  if (o.experiment == SynthExperiment::kTorque) {
    const double T = o.duration > 0 ? o.duration : 10.0 / o.frequency;
    const auto n = static_cast<std::size_t>(std::llround(T / o.dt)) + 1;
    const double w1 = 2 * M_PI * o.frequency, w2 = 2 * M_PI * o.frequency2;
    auto torque = [&](double t) { return joint.amplitude * std::sin(w1 * t) + joint.amplitude2 * std::sin(w2 * t); };
    double q = 0, v = 0;
    int s = 0;  // 0 stuck, +-1 moving
    const double h = o.dt / o.substeps;
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * o.dt;
      const double tau = torque(t);
      if (s == 0) {
        push(t, q, 0.0, 0.0, tau, tau);  // stuck: friction balances the torque
      } else {
        const control::FrictionSide& side = s > 0 ? m.positive : m.negative;
        const double f = branch(side, m.q_o, q, v);
        push(t, q, v, (tau - f) / J, tau, f);
      }
      for (int sub = 0; sub < o.substeps; ++sub) {
        const double ts = t + sub * h;
        if (s == 0) {
          const double u = torque(ts);
          const double Q = q + m.q_o;
          if (u > m.positive.tau_s + m.positive.eta * Q)
            s = 1;
          else if (u < m.negative.tau_s + m.negative.eta * Q)
            s = -1;
          else
            continue;
        }
        const control::FrictionSide& side = s > 0 ? m.positive : m.negative;
        auto acc = [&](double tt, double qq, double vv) { return (torque(tt) - branch(side, m.q_o, qq, vv)) / J; };
        const double k1q = v, k1v = acc(ts, q, v);
        const double k2q = v + 0.5 * h * k1v, k2v = acc(ts + 0.5 * h, q + 0.5 * h * k1q, k2q);
        const double k3q = v + 0.5 * h * k2v, k3v = acc(ts + 0.5 * h, q + 0.5 * h * k2q, k3q);
        const double k4q = v + h * k3v, k4v = acc(ts + h, q + h * k3q, k4q);
        q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
        v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
        if (s * v <= 0) {  // the speed reached zero inside the step: the joint sticks
          v = 0;
          s = 0;
        }
      }
    }
  } else if (o.experiment == SynthExperiment::kSweep) {
    // -R -> +R -> -R, repeated, with 0.5 s dwells; starts from rest at -R.
    const double R = o.sweep_range, D = 2 * R, dwell = 0.5;
    const double Tm = trapezoid_duration(D, o.sweep_speed, o.sweep_accel);
    const double Tcycle = 2 * (Tm + dwell);
    const double T = o.duration > 0 ? o.duration : 2 * Tcycle + dwell;
    const auto n = static_cast<std::size_t>(std::llround(T / o.dt)) + 1;
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * o.dt;
      double u = std::fmod(t, Tcycle);
      Kin kin{};
      if (u < dwell) kin = {-R, 0, 0};
      else if (u < dwell + Tm) kin = trapezoid(u - dwell, -R, D, o.sweep_speed, o.sweep_accel);
      else if (u < 2 * dwell + Tm) kin = {R, 0, 0};
      else kin = trapezoid(u - 2 * dwell - Tm, R, -D, o.sweep_speed, o.sweep_accel);
      const double f = kin.qd == 0 ? 0.0 : b4(m, kin.q, kin.qd);
      push(t, kin.q, kin.qd, kin.qdd, J * kin.qdd + f, f);
    }
  } else {
    const double T = o.duration > 0 ? o.duration : 60.0;
    const double Tk = o.spline_knot_interval;
    const auto nk = static_cast<std::size_t>(std::ceil(T / Tk)) + 1;
    std::vector<double> p(nk + 1), mv(nk + 1, 0.0);
    p[0] = 0;
    for (std::size_t j = 1; j < nk; ++j) p[j] = o.spline_range * (2 * noise.uniform() - 1);
    p[nk] = 0;
    for (std::size_t j = 1; j < nk; ++j) mv[j] = (p[j + 1] - p[j - 1]) / (2 * Tk);  // Catmull-Rom
    const auto n = static_cast<std::size_t>(std::llround(T / o.dt)) + 1;
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * o.dt;
      const auto j = std::min(nk - 1, static_cast<std::size_t>(t / Tk));
      const double s = (t - static_cast<double>(j) * Tk) / Tk;
      const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s,
                   h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
      const double d00 = 6 * s * s - 6 * s, d10 = 3 * s * s - 4 * s + 1, d01 = -6 * s * s + 6 * s,
                   d11 = 3 * s * s - 2 * s;
      const double e00 = 12 * s - 6, e10 = 6 * s - 4, e01 = -12 * s + 6, e11 = 6 * s - 2;
      const double q = h00 * p[j] + h10 * Tk * mv[j] + h01 * p[j + 1] + h11 * Tk * mv[j + 1];
      const double qd = (d00 * p[j] + d10 * Tk * mv[j] + d01 * p[j + 1] + d11 * Tk * mv[j + 1]) / Tk;
      const double qdd = (e00 * p[j] + e10 * Tk * mv[j] + e01 * p[j + 1] + e11 * Tk * mv[j + 1]) / (Tk * Tk);
      const double f = qd == 0 ? 0.0 : b4(m, q, qd);
      push(t, q, qd, qdd, J * qdd + f, f);
    }
  }
  if (o.noise_tau > 0)
    for (double& x : L.tau) x += o.noise_tau * noise();
  if (o.noise_q > 0)
    for (double& x : L.q) x += o.noise_q * noise();
  return L;
}

}  // namespace teletune::ident
