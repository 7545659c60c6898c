// Example 01: load a tuning file, build its controllers, step them in a loop.
//
//   example_01_load_and_step tuning.json [L|H]
//
// The file needs an "smc" section with a master entry (write one with `teletune smc-gains`).
// Without arguments the example builds an in-memory tuning with a demo "smc" section instead.
// Loading is a gate: a file whose profile L is not absolutely stable from w = 0 at d + T (the
// check of `teletune check-config`) is refused with that check's message and exit 4; bad content
// exits 3. The loader's notes (profile H's report, deprecated keys) are printed on stderr.
// The loop closes the master controller on a simulated 1-DOF device m x'' + b x' = f_m + f_h
// (m = 1 kg, b = 2 N s/m; the demo's estimates are 20 % and 30 % high, Table 3.1) pushed by a
// 1 N operator force, and prints x, the force and Sigma every 0.25 s. Construction may allocate;
// nothing inside the loop does.
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "teletune/control_io/factory.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"

namespace tf = teletune::tuning_file;
namespace tc = teletune::control;

namespace {
tf::Tuning demo_tuning() {
  tf::Tuning t;  // defaults: T = 4 ms, master {1, 4, 0}, profiles L/H
  t.master.km = 10.0;
  teletune::Json dev{{"law", "saturation"},
                     {"gains", {{"K", 8.0}, {"phi", 0.05}}},
                     {"estimate", {{"m_hat", 1.2}, {"b_hat", 2.6}}},
                     {"uncertainty",
                      {{"zeta_min", 1.0}, {"zeta_max", 1.3}, {"eta_max", 1.0}, {"veq_max", 10.0}, {"mu", 0.1}}}};
  t.smc = teletune::Json{{"master", dev}, {"slave", dev}};
  return t;
}
}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string file = argc > 1 ? argv[1] : "(demo)";
    tf::FactoryOptions opt;
    if (argc > 2 && std::string(argv[2]) == "H") opt.slave_profile = tf::SlaveProfileChoice::kH;
    const tf::Tuning t = argc > 1 ? tf::load_tuning(file) : demo_tuning();  // refuses an unstable L
    for (const auto& note : t.notes) std::fprintf(stderr, "note: %s\n", note.message.c_str());
    tf::Controllers c = tf::build_controllers(t, file, opt);  // 1. load and construct
    if (!c.master) {
      std::fprintf(stderr, "%s has no smc.master entry: run teletune smc-gains first\n", file.c_str());
      return 3;
    }
    std::printf("master law %s%s, T = %g s\n", tf::to_string(c.master->law()),
                c.master->predictive() ? " (predictive)" : "", t.sample_time);
    double x = 0.0, xd = 0.0;  // the simulated device
    const double m = 1.0, b = 2.0, fh = 1.0, T = t.sample_time;
    const int n = static_cast<int>(std::lround(2.0 / T));
    for (int k = 0; k <= n; ++k) {  // 2. the real-time loop: step() only
      const tc::StepStatus st = c.master->step(tc::MasterSignals{x, xd, fh, 0.0});
      const double f = c.master->force();
      c.passivity.step(fh, xd, 0.0, 0.0);
      if (k % static_cast<int>(std::lround(0.25 / T)) == 0)
        std::printf("t = %5.2f s  x = %8.5f m  f_m = %8.4f N  Sigma = %+.2e  status %d  E = %.4f J\n", k * T, x, f,
                    c.master->Sigma(), static_cast<int>(st), c.passivity.energy());
      for (int j = 0; j < 10; ++j) {  // device dynamics over one sample (force held)
        xd += T / 10 * (f + fh - b * xd) / m;
        x += T / 10 * xd;
      }
    }
    // the target impedance settles at x = fh / km
    if (t.master.km > 0) std::printf("final x = %.5f m (target impedance: fh/km = %.5f m)\n", x, fh / t.master.km);
    return 0;
  } catch (const teletune::Error& e) {  // exit code as the CLI's: 3 bad content, 4 refused (unstable L)
    std::fprintf(stderr, "error: %s\n", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 3;
  }
}
