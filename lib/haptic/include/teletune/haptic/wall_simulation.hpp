#pragma once
// Brute-force time simulations of the sampled virtual wall of device.hpp, independent of the
// frequency-domain and matrix-exponential code of zwidth.hpp (RK4 sub-steps, the runtime's
// control::DirtyDerivative, an explicit delay line): the checks of the predicted Z-width.
#include <vector>

#include "teletune/haptic/device.hpp"

namespace teletune::haptic {

/// Energy test (passivity). The human moves the device through the sample positions x[k]
/// (k = 0..N-1; x[0] is the rest position of the wall's history) and, between samples, with the
/// velocity that absorbs the least energy for those samples, x' = dx_k/T + (fbar_k - f_a(t))/(2b)
/// (f_a on the sample integrated first: it depends on past samples only). Returns the energy the
/// device absorbs, int (b x'^2 + fc |x'| + f_a x') dt [J], and the dissipated part
/// int (b x'^2 + fc |x'|) dt [J] (with dev.quantum > 0 the controller reads the quantised
/// position Delta floor(x / Delta); fc = dev.coulomb_friction); a negative `absorbed` is energy extracted from the wall. `substeps` RK4 steps of the actuator
/// filter per sample (the midpoint rule for the integrals).
struct WallEnergy {
  double absorbed = 0;
  double dissipated = 0;
};
WallEnergy wall_energy(const HapticDevice& dev, double K, double B, const std::vector<double>& x, int substeps = 16);

/// Decay test (stability). The loop (device, filter, controller, delays) from rest at x = x0,
/// integrated by RK4 with `substeps` per sample for `samples` samples; the peaks of |x| over the
/// third and the last quarter of the run. A stable loop has late_peak < mid_peak. (Coulomb
/// friction is not simulated here: the decay test checks the linear pole test.)
struct WallDecay {
  double mid_peak = 0, late_peak = 0;
  bool decays() const { return late_peak < mid_peak; }
};
WallDecay wall_decay(const HapticDevice& dev, double K, double B, double x0, int samples, int substeps = 8);

}  // namespace teletune::haptic
