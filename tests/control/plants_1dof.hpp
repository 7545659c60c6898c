#pragma once
// Plants shared by the 1-DOF controller tests, simulated independently of lib/control.
namespace teletune::test {

// m x'' + b x' = u (u held over the sample), RK4 with n substeps.
struct Plant {
  double m, b, x = 0, v = 0;
  void advance(double u, double dt, int n = 8) {
    const double h = dt / n;
    auto acc = [&](double vv) { return (u - b * vv) / m; };
    for (int i = 0; i < n; ++i) {
      const double k1x = v, k1v = acc(v);
      const double k2x = v + 0.5 * h * k1v, k2v = acc(v + 0.5 * h * k1v);
      const double k3x = v + 0.5 * h * k2v, k3v = acc(v + 0.5 * h * k2v);
      const double k4x = v + h * k3v, k4v = acc(v + h * k3v);
      x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
};
// a x'' + b x' + c x = f (f held over the sample), RK4 with n substeps.
struct Ideal {
  double a, b, c, x = 0, v = 0;
  void advance(double f, double dt, int n = 8) {
    const double h = dt / n;
    auto acc = [&](double xx, double vv) { return (f - b * vv - c * xx) / a; };
    for (int i = 0; i < n; ++i) {
      const double k1x = v, k1v = acc(x, v);
      const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
      const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
      const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
      x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
};

}  // namespace teletune::test
