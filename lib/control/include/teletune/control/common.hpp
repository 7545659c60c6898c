#pragma once
// Conventions shared by every runtime controller (real-time code, Eigen only):
// - parameters live in a plain `...Config` struct with units beside each field and defaults;
//   the controller validates it once in its constructor (std::invalid_argument naming the field);
// - `reset(...)` puts the state back to its initial value;
// - `step(...)` is noexcept, allocates nothing, never throws or logs, and returns a StepStatus;
// - non-finite inputs (NaN/inf): step() returns StepStatus::kNonFiniteInput, commands a zero
//   force/torque (the safe output: no actuation), and leaves the internal state as it was after
//   the last valid step, so the controller resumes cleanly when valid samples return.
#include <cmath>

namespace teletune::control {

enum class StepStatus : int {
  kOk = 0,
  kNonFiniteInput = 1,  ///< an input was NaN/inf: zero output, state untouched
  kSaturated = 2,       ///< output or integral state limited (still a valid output)
};

inline bool all_finite() noexcept { return true; }
template <class... T>
inline bool all_finite(double x, T... rest) noexcept {
  return std::isfinite(x) && all_finite(rest...);
}

}  // namespace teletune::control
