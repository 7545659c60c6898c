#include "teletune/haptic/wall_simulation.hpp"

#include <cmath>
#include <deque>
#include <stdexcept>
#include <string>

#include "teletune/control/linear_diff.hpp"

namespace teletune::haptic {
namespace {

void check(const HapticDevice& dev) {
  if (std::string e = dev.validate(); !e.empty()) throw std::invalid_argument("HapticDevice: " + e);
}

// The actuator filter F(s) = N(s)/D(s) as xi' = A xi + e_n u, f = c . xi (controllable form).
struct Filter {
  std::vector<double> a, c;  // a: monic D coefficients (a[i] multiplies xi_i), c: N coefficients
  std::size_t n = 0;
  explicit Filter(const ActuatorModel& m) {
    if (m.denominator.empty()) return;
    n = m.denominator.size() - 1;
    a.assign(n, 0.0);
    c.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) a[i] = m.denominator[n - i] / m.denominator.front();
    for (std::size_t i = 0; i < m.numerator.size(); ++i)
      c[i] = m.numerator[m.numerator.size() - 1 - i] / m.denominator.front();
  }
  void deriv(const std::vector<double>& x, double u, std::vector<double>& dx) const {
    for (std::size_t i = 0; i + 1 < n; ++i) dx[i] = x[i + 1];
    double s = u;
    for (std::size_t i = 0; i < n; ++i) s -= a[i] * x[i];
    dx[n - 1] = s;
  }
  double out(const std::vector<double>& x, double u) const {
    if (n == 0) return u;
    double f = 0;
    for (std::size_t i = 0; i < n; ++i) f += c[i] * x[i];
    return f;
  }
};

// The sampled controller: velocity estimate, c_k = K x_k + B v_k, delay line and FIR.
class Controller {
 public:
  Controller(const HapticDevice& dev, double K, double B, double x_rest)
      : K_(K), B_(B), T_(dev.sample_time), bd_(dev.velocity == VelocityEstimate::kBackwardDifference),
        dd_({dev.velocity == VelocityEstimate::kDirtyDerivative ? dev.velocity_cutoff : 1.0, dev.sample_time}),
        quantum_(dev.quantum), x_prev_(read(x_rest)) {
    dd_.reset(x_prev_);
    taps_ = dev.actuator.fir_taps.empty() ? std::vector<double>{1.0} : dev.actuator.fir_taps;
    delay_ = static_cast<std::size_t>(dev.compute_delay + dev.actuator.dead_samples);
    hist_.assign(delay_ + taps_.size(), 0.0);
  }
  // The encoder's position: Delta floor(x / Delta) (exact when quantum = 0).
  double read(double x) const { return quantum_ > 0 ? quantum_ * std::floor(x / quantum_) : x; }
  double step(double x_true) {
    const double x = read(x_true);
    double v;
    if (bd_) {
      v = (x - x_prev_) / T_;
    } else {
      dd_.step(x);
      v = dd_.derivative();
    }
    x_prev_ = x;
    hist_.pop_back();
    hist_.push_front(K_ * x + B_ * v);
    double u = 0;
    for (std::size_t i = 0; i < taps_.size(); ++i) u += taps_[i] * hist_[delay_ + i];
    return u;
  }

 private:
  double K_, B_, T_;
  bool bd_;
  control::DirtyDerivative dd_;
  double quantum_;
  double x_prev_;
  std::vector<double> taps_;
  std::size_t delay_ = 0;
  std::deque<double> hist_;
};

}  // namespace

WallEnergy wall_energy(const HapticDevice& dev, double K, double B, const std::vector<double>& x, int substeps) {
  check(dev);
  if (x.size() < 2 || substeps < 1) throw std::invalid_argument("wall_energy: need >= 2 samples and substeps >= 1");
  const double T = dev.sample_time, b = dev.damping, h = T / substeps;
  Filter F(dev.actuator);
  Controller ctl(dev, K, B, x.front());
  std::vector<double> xi(F.n, 0.0), k1(F.n), k2(F.n), k3(F.n), k4(F.n), tmp(F.n), fa(static_cast<std::size_t>(substeps));
  WallEnergy E;
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    const double u = ctl.step(x[k]);
    // f_a over the sample (midpoint of each sub-step), known before the human moves.
    double fbar = 0;
    for (int s = 0; s < substeps; ++s) {
      if (F.n == 0) {
        fa[static_cast<std::size_t>(s)] = u;
      } else {
        auto rk = [&](double dt) {
          F.deriv(xi, u, k1);
          for (std::size_t i = 0; i < F.n; ++i) tmp[i] = xi[i] + 0.5 * dt * k1[i];
          F.deriv(tmp, u, k2);
          for (std::size_t i = 0; i < F.n; ++i) tmp[i] = xi[i] + 0.5 * dt * k2[i];
          F.deriv(tmp, u, k3);
          for (std::size_t i = 0; i < F.n; ++i) tmp[i] = xi[i] + dt * k3[i];
          F.deriv(tmp, u, k4);
          for (std::size_t i = 0; i < F.n; ++i) xi[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        };
        rk(0.5 * h);  // to the midpoint
        fa[static_cast<std::size_t>(s)] = F.out(xi, u);
        rk(0.5 * h);
      }
      fbar += fa[static_cast<std::size_t>(s)] / substeps;
    }
    const double vbar = (x[k + 1] - x[k]) / T;
    for (int s = 0; s < substeps; ++s) {
      const double f = fa[static_cast<std::size_t>(s)];
      const double v = vbar + (fbar - f) / (2 * b);
      E.dissipated += (b * v * v + dev.coulomb_friction * std::fabs(v)) * h;
      E.absorbed += (b * v * v + dev.coulomb_friction * std::fabs(v) + f * v) * h;
    }
  }
  return E;
}

WallDecay wall_decay(const HapticDevice& dev, double K, double B, double x0, int samples, int substeps) {
  check(dev);
  if (samples < 8 || substeps < 1) throw std::invalid_argument("wall_decay: need >= 8 samples and substeps >= 1");
  const double T = dev.sample_time, h = T / substeps, m = dev.mass, b = dev.damping;
  Filter F(dev.actuator);
  Controller ctl(dev, K, B, x0);
  const std::size_t n = 2 + F.n;
  std::vector<double> q(n, 0.0), k1(n), k2(n), k3(n), k4(n), tmp(n);
  q[0] = x0;
  std::vector<double> xf(F.n);
  auto deriv = [&](const std::vector<double>& s, double u, std::vector<double>& d) {
    for (std::size_t i = 0; i < F.n; ++i) xf[i] = s[2 + i];
    const double fa = F.out(xf, u);
    d[0] = s[1];
    d[1] = (-b * s[1] - fa) / m;
    if (F.n) {
      std::vector<double> dx(F.n);
      F.deriv(xf, u, dx);
      for (std::size_t i = 0; i < F.n; ++i) d[2 + i] = dx[i];
    }
  };
  WallDecay r;
  for (int k = 0; k < samples; ++k) {
    const double ax = std::fabs(q[0]);
    if (k >= samples / 2 && k < 3 * samples / 4) r.mid_peak = std::max(r.mid_peak, ax);
    if (k >= 3 * samples / 4) r.late_peak = std::max(r.late_peak, ax);
    if (!std::isfinite(ax)) {
      r.late_peak = INFINITY;
      return r;
    }
    const double u = ctl.step(q[0]);
    for (int s = 0; s < substeps; ++s) {
      deriv(q, u, k1);
      for (std::size_t i = 0; i < n; ++i) tmp[i] = q[i] + 0.5 * h * k1[i];
      deriv(tmp, u, k2);
      for (std::size_t i = 0; i < n; ++i) tmp[i] = q[i] + 0.5 * h * k2[i];
      deriv(tmp, u, k3);
      for (std::size_t i = 0; i < n; ++i) tmp[i] = q[i] + h * k3[i];
      deriv(tmp, u, k4);
      for (std::size_t i = 0; i < n; ++i) q[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
  }
  return r;
}

}  // namespace teletune::haptic
