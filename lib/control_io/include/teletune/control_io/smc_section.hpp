#pragma once
// The "smc" section of the tuning file, typed, and the sufficient gain conditions that
// `teletune check-config` reports for it (thesis 3.3-3.5, 3.7, 5.6, 6.4, appendix A).
//
// Schema (SI units; every key below is checked, unknown keys are errors naming the JSON path):
//   "smc": {
//     "master": DEVICE,        optional; the master's sliding controller
//     "slave":  DEVICE,        optional; the slave's (its target is profile L or H, chosen when
//                              the controllers are built, see factory.hpp)
//     "note":   any            optional, ignored
//   }
//   DEVICE = {
//     "law": "sign" | "saturation" | "sigmoid" | "super_twisting" | "suboptimal",   required
//     "gains": {                                                                     required
//        sign:            "K" [m/s^2] >= 0                       (3.40)
//        saturation/sigmoid: "K" [m/s^2] >= 0, "phi" [m/s] > 0    (3.49)/(3.50)
//        super_twisting:  "k1" [m^1/2 s^-3/2] >= 0, "k2" [m/s^3] >= 0   (3.59)
//        suboptimal:      "u_max" [m/s^3] > 0, "alpha_star" in (0, 1),
//                         optional "diff_order" 1..5 (default 1) and "diff_lipschitz" [m/s^3]
//                         >= 0 (default 0 = 2 u_max) of the Levant differentiator on Sigma
//                         (Algorithm 1, Fig. 3.15)
//     },
//     "estimate": {"m_hat" [kg] > 0, "b_hat" [N s/m] >= 0},                        required
//     "uncertainty": {                                                               required
//        "zeta_min" > 0, "zeta_max" >= zeta_min    bounds of zeta = m_hat/m of (3.21) [-]
//        "eta_max"  >= 0   disturbance bound |eta| of (3.21) [m/s^2]
//        "veq_max"  >= 0   bound on |v_eq| of (3.33)/(3.39) [m/s^2]
//        "mu"       >= 0   mu-reachability margin of (3.46) [m/s^2], optional, default 0
//        "rho_rate_max" >= 0  C: bound on the rate of the matched perturbation rho of
//                          Sigma' = zeta u + rho [m/s^3]; required for super_twisting and
//                          suboptimal (there it is H0 of (3.58)), optional (default 0) otherwise
//     },
//     "ismc": true | false            integral sliding mode (3.63), optional, default true
//     "integral_limit": number | null  |iota| bound of the anti-windup (6.4.1-6.4.2) [m/s] >= 0;
//                                     null or absent = no limit, 0 = no integral part (6.14)
//     "predictive": {"delay_samples": D}   optional: predictive SMC (5.6) against an actuator
//                                     delay of D samples, 0..kMaxPredictiveDelay
//     "differentiator": {"order": n 1..5, "lipschitz": L > 0, "substeps": >= 1 (default 1)}
//                                     optional: Levant differentiator (appendix A) estimating
//                                     the device velocity from its position [L in m/s^(n+1)]
//     "design": any                   optional, ignored (written by `teletune smc-gains`)
//   }
// Gain checks, per device (check_smc_gains):
//   first-order laws: K > [mu + eta_max + max(zeta_max - 1, 1 - zeta_min) veq_max] / zeta_min
//     (3.48) with |zeta - 1| bounded on both sides (the printed (3.48) has zeta_max - 1 only);
//     with a boundary layer (saturation, sigmoid) it enforces reaching only outside |Sigma| > phi;
//   super_twisting: Levant's (1998) sufficient conditions for Sigma' = zeta u + rho, |rho'| <= C,
//     with the control gain bounded below by zeta_min (control::sta_gain_conditions on
//     zeta_min k1, zeta_min k2):  zeta_min k2 > C  and  (zeta_min k1)^2 >= 4 C (zeta_min k2 + C) /
//     (zeta_min k2 - C);
//   suboptimal: (3.58) U_max > max(H0 / (alpha* P1), 4 H0 / (3 P1 - alpha* P2)) with H0 = C,
//     P1 = zeta_min, P2 = zeta_max (requires alpha* < 3 zeta_min / zeta_max).
// These are sufficient, not necessary, conditions (Observation 3.1): a failed one is a warning.
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "teletune/control/impedance.hpp"
#include "teletune/control/levant.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/json.hpp"

namespace teletune::tuning_file {

/// Largest predictive delay D the factory's predictive controllers hold (ring-buffer capacity).
inline constexpr int kMaxPredictiveDelay = 32;

enum class SmcLaw : int { kSign = 0, kSaturation, kSigmoid, kSuperTwisting, kSuboptimal };

const char* to_string(SmcLaw law) noexcept;
/// nullopt if `name` is not one of the schema's law names.
std::optional<SmcLaw> smc_law_from_string(std::string_view name) noexcept;
/// True for sign, saturation and sigmoid (the (3.40) family).
inline bool is_first_order(SmcLaw law) noexcept {
  return law == SmcLaw::kSign || law == SmcLaw::kSaturation || law == SmcLaw::kSigmoid;
}

/// Uncertainty bounds of (3.21) and Theorem 3.2.
struct SmcUncertainty {
  double zeta_min = 0.8;      ///< lower bound of zeta = m_hat/m [-], > 0
  double zeta_max = 1.2;      ///< upper bound of zeta [-], >= zeta_min
  double eta_max = 0.0;       ///< bound on |eta| [m/s^2], >= 0
  double veq_max = 10.0;      ///< bound on |v_eq| [m/s^2], >= 0
  double mu = 0.0;            ///< mu-reachability margin (3.46) [m/s^2], >= 0
  double rho_rate_max = 0.0;  ///< C = bound on |rho'| [m/s^3], >= 0 (STA C, suboptimal H0)
};

/// Levant velocity estimator of the device position (dt comes from the file's sample_time).
struct SmcDifferentiator {
  int order = 2;           ///< n, 1..5
  double lipschitz = 1.0;  ///< L > 0 [m/s^(n+1)]
  int substeps = 1;        ///< >= 1
};

/// One device's sliding controller as configured in the file.
struct SmcDevice {
  SmcLaw law = SmcLaw::kSaturation;
  // first-order laws (3.40), (3.49), (3.50)
  double K = 1.0;     ///< [m/s^2]
  double phi = 0.01;  ///< boundary layer [m/s] (saturation, sigmoid)
  // super-twisting (3.59)
  double k1 = 20.0;  ///< [m^1/2 s^-3/2]
  double k2 = 10.0;  ///< [m/s^3]
  // suboptimal (Algorithm 1)
  double u_max = 20.0;
  double alpha_star = 0.5;
  int diff_order = 1;
  double diff_lipschitz = 0.0;  ///< 0 = 2 u_max
  control::PlantEstimate estimate;  ///< m_hat, b_hat used by the inverse dynamics
  SmcUncertainty uncertainty;
  bool ismc = true;  ///< (3.63)
  double integral_limit = std::numeric_limits<double>::infinity();  ///< anti-windup [m/s]
  std::optional<int> predictive_delay;  ///< D of 5.6 when the predictive SMC is requested
  std::optional<SmcDifferentiator> differentiator;
  Json design;  ///< "design" as written (null if absent), carried through
};

struct SmcSection {
  std::optional<SmcDevice> master;
  std::optional<SmcDevice> slave;
  bool empty() const noexcept { return !master && !slave; }
};

/// Parses the "smc" section `smc` (the object itself); `file` names it in errors, which are
/// InputErrors at "/smc/...". A null `smc` gives an empty section.
SmcSection smc_section_from_json(const Json& smc, const std::string& file);
/// The typed section of a loaded tuning file (t.smc).
SmcSection smc_section(const Tuning& t, const std::string& file);
/// The "smc" JSON object for a section (inverse of smc_section_from_json).
Json smc_section_to_json(const SmcSection& s);

/// One sufficient condition checked on one device.
struct SmcGainCheck {
  std::string device;     ///< "master" or "slave"
  std::string id;         ///< "smc_bound_3.48", "sta_k2", "sta_k1", "suboptimal_3.58"
  std::string form;       ///< the inequality checked, as text
  std::string gain;       ///< the gain checked ("K", "k2", "k1", "u_max")
  double value = 0.0;     ///< the gain's value
  double bound = 0.0;     ///< the bound it must exceed (NaN if the bound is undefined)
  double margin = 0.0;    ///< value - bound (NaN if the bound is undefined)
  bool holds = false;
  std::string note;       ///< why the bound is undefined, or what the condition does not cover
};

/// Every sufficient condition of the configured laws, master first. Never throws for a section
/// that smc_section_from_json accepted.
std::vector<SmcGainCheck> check_smc_gains(const SmcSection& s);

}  // namespace teletune::tuning_file
