#pragma once
// The stability gate of a tuning file: the Llewellyn analysis (4.15) of each profile at the
// sampled-data delay d_eff = design_delay + sample_time (each one-way path gains the zero-order
// hold's T/2 at the sender plus up to T/2 of sampling latency at the receiver).
//   - profile L must be absolutely stable from w = 0 (no early crossing (4.18)/(4.19), w1 = 0):
//     load_tuning() refuses the file otherwise and `teletune check-config` exits 4;
//   - profile H is by design not absolutely stable under delay in contact (4.5): it is reported,
//     never refused.
// One function, check_stability(), is used by both the loader and check-config.
#include <stdexcept>
#include <string>

#include "teletune/core/error.hpp"
#include "teletune/network/pff.hpp"

namespace teletune::tuning_file {

struct Tuning;

/// One profile's verdict.
struct ProfileStability {
  const char* name = "L";         ///< "L" or "H"
  network::PffParams params;      ///< what was analysed (d = d_eff)
  network::StabilityBand band;    ///< network::analyze_pff(params)
  bool stable_from_zero = false;  ///< absolutely stable from w = 0: !early_crossing && w1 == 0
  /// Empty when stable_from_zero; else the failed check, e.g.
  /// "early crossing: ks = 1e6 > bound 2309 N/m of (4.19)".
  std::string reason;
};

struct StabilityCheck {
  double d_eff = 0.0;  ///< design_delay + sample_time [s]
  ProfileStability L, H;
  bool passed() const noexcept { return L.stable_from_zero; }  ///< the gate: L only
};

/// Analyses profiles L and H of `t` at d + T. Parameters invalid for the analysis (which a loaded
/// file cannot have) give stable_from_zero = false with the validation message as the reason.
StabilityCheck check_stability(const Tuning& t);

/// "FILE: profiles.L is not absolutely stable from w = 0 at d + T = 0.104 s (early crossing:
/// ks = 1e6 > bound 2309 N/m of (4.19)); refused" (for profile H: "...; reported, not refused:
/// profile H is not meant to be stable under delay in contact (4.5)"). Empty if stable.
std::string stability_message(const StabilityCheck& c, const ProfileStability& p, const std::string& file,
                              bool refused);

/// Thrown by load_tuning() when the gate fails: exit 4 (negative verdict), as check-config.
class UnstableTuningError : public Error {
 public:
  UnstableTuningError(StabilityCheck check, const std::string& message)
      : Error(ExitCode::kNegativeVerdict, message), check_(std::move(check)) {}
  const StabilityCheck& check() const noexcept { return check_; }

 private:
  StabilityCheck check_;
};

}  // namespace teletune::tuning_file
