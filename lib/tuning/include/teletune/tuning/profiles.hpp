#pragma once
// Impedance profiles (thesis 4.3, 4.5). Profile L is the stability optimum. Profile H keeps L's
// slave poles and scales the whole slave impedance Zs = ms s + bs + ks/s by S (thesis 4.3), with S
// chosen from the force fidelity (4.31). For the PF-F matrix (4.6)-(4.9), H12 = kf e^{-sd},
// H21 = -kp e^{-sd}, H22 = 1/(S Zs), and (4.31) reads
//   Kt / kf = e^{-jwd} [1 + e^{2jwd} (H11 / (kp kf)) (1/Ze + 1/(S Zs))]          (derivation: with
// Fe = Ze Ve, -Ve = H21 Vh + H22 Fe gives Vh = -(H22 + 1/Ze) Fe / H21, then Fh = H11 Vh + H12 Fe).
// |Kt/kf| = |z0 + c t| with t = 1/S, z0 = 1 + e^{2jwd} H11/(kp kf Ze), c = e^{2jwd} H11/(kp kf Zs).
// At one frequency the tolerance |20 log10|Kt/kf|| <= tol holds on an interval 0 <= t <= t_w when it
// holds at t = 0 (S = inf); t_w is the first root of |z0 + c t|^2 = 10^{+-tol/10}, a quadratic in t.
// S_req = max over the band of 1/t_w is the smallest S from which every larger factor meets the
// tolerance (closed form per frequency, the maximum refined by Brent). The fidelity model is
// `kDelayed` (e^{-sd} at the design delay, what the operator feels; default) or `kDelayFree`
// (d = 0, as the thesis's 4.3 does).
//
// S is capped by the limits the user gives (ks <= ks_max, ms <= ms_max, or ks <= force_max /
// penetration_max: the actuator force a stiffness ks needs at the largest expected penetration)
// and by scale_max. If S_req exceeds the cap, H is the best factor within [1, cap] (smallest
// deviation) and target_met is false.
#include <limits>
#include <optional>
#include <string>

#include "teletune/network/pff.hpp"
#include "teletune/network/transparency.hpp"

namespace teletune::tuning {

enum class FidelityModel { kDelayed, kDelayFree };
const char* to_string(FidelityModel m);

struct ProfileOptions {
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  double wlo = 0.1, whi = 10.0;   ///< transparency band [rad/s]
  double tolerance_db = 1.0;      ///< allowed |20 log10 |Kt / kf|| over the band [dB]
  FidelityModel fidelity = FidelityModel::kDelayed;
  double scale_max = 1e9;         ///< largest factor allowed [-], >= 1
  double ks_max = kNone;          ///< largest slave stiffness of H [N/m]
  double ms_max = kNone;          ///< largest slave mass of H [kg]
  double force_max = kNone;       ///< actuator force limit [N] (with penetration_max)
  double penetration_max = kNone; ///< largest expected penetration into the environment [m]
  std::optional<double> scale;    ///< user factor: H is exactly L scaled by it
  network::Environment env;       ///< be = 100 N s/m, ke = 6e5 N/m
  int points = 400;               ///< band grid (log spaced), refined around the worst frequency
  /// Empty if valid, else a message naming the option.
  std::string validate() const;
};

struct ProfileMetrics {
  double kt_deviation_db = 0;  ///< max |20 log10 |Kt / kf|| over the band (fidelity model) [dB]
  double kt_worst_w = 0;       ///< where it is reached [rad/s]
  double zt_deviation_db = 0;  ///< max |20 log10 |Zt / (kp kf Ze)|| over the band (outcome) [dB]
  double z_width = 0;          ///< (2.1) over the band, delay-free [decades]
  network::StabilityBand band; ///< Llewellyn analysis at the design delay
};

struct ProfilesResult {
  network::PffParams L, H;  ///< full parameter sets (H has ms, bs, ks scaled)
  double scale = 1.0;
  double scale_required = 1.0;  ///< S_req; +inf when no factor reaches the tolerance
  double scale_cap = 1e9;       ///< min of scale_max and the physical limits
  std::string limited_by;       ///< which limit sets scale_cap ("--ks-max", ...)
  bool target_met = true;       ///< false: the tolerance is not met by H
  bool user_scale = false;      ///< H from --scale
  ProfileMetrics metrics_L, metrics_H;
};

/// |Kt/kf| of (4.31) at w for slave scale S (closed form above).
double kt_over_kf(const network::PffParams& L, double S, const ProfileOptions& o, double w) noexcept;
/// S_req (see above) for L; +inf when unreachable.
double required_scale(const network::PffParams& L, const ProfileOptions& o);
ProfileMetrics profile_metrics(const network::PffParams& p, const ProfileOptions& o);
/// Builds H from L. UsageError for invalid options or limits below L itself.
ProfilesResult make_profiles(const network::PffParams& L, const ProfileOptions& o);

}  // namespace teletune::tuning
