#pragma once
// Impedance profiles (thesis 4.3, 4.5). Profile L is the stability optimum. Profile H keeps L's
// slave poles and scales the whole slave impedance (ms, bs, ks) by S, so that the transmitted
// impedance approaches the ideal Zt = kp kf Ze (4.25 with scaling): the smallest S in
// [1, scale_max] such that |20 log10 |Zt / (kp kf Ze)|| <= tolerance_db over [wlo, whi], or a
// given S. As in the thesis, the transparency target is evaluated without delay (its effect on
// |Zt| is marginal, 4.3); the stability band of H is computed with the delay.
#include <optional>
#include <string>

#include "teletune/network/pff.hpp"
#include "teletune/network/transparency.hpp"

namespace teletune::tuning {

struct ProfileOptions {
  double wlo = 0.1, whi = 10.0;  ///< transparency band [rad/s]
  double tolerance_db = 1.0;     ///< allowed |Zt / (kp kf Ze)| deviation [dB]
  double scale_max = 1e9;        ///< largest factor tried [-]
  std::optional<double> scale;   ///< user factor (skips the search)
  network::Environment env;      ///< be = 100 N s/m, ke = 6e5 N/m
  int points = 400;              ///< band grid (log spaced)
};

struct ProfileMetrics {
  double zt_deviation_db = 0;  ///< max |20 log10 |Zt / (kp kf Ze)|| over the band
  double kt_deviation_db = 0;  ///< max |20 log10 |Kt / kf|| over the band
  double z_width = 0;          ///< (2.1) over the band [decades]
  network::StabilityBand band; ///< Llewellyn analysis at the design delay
};

struct ProfilesResult {
  network::PffParams L, H;  ///< full parameter sets (H has ms, bs, ks scaled)
  double scale = 1.0;
  bool target_met = true;   ///< false: no factor up to scale_max meets the tolerance
  ProfileMetrics metrics_L, metrics_H;
};

ProfileMetrics profile_metrics(const network::PffParams& p, const ProfileOptions& o);
/// Builds H from L. UsageError for invalid options.
ProfilesResult make_profiles(const network::PffParams& L, const ProfileOptions& o);

}  // namespace teletune::tuning
