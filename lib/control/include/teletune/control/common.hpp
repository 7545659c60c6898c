#pragma once
// Conventions shared by every runtime controller (real-time code, Eigen only):
// - parameters live in a plain `...Config` struct with units beside each field and defaults;
//   the controller validates it once in its constructor (std::invalid_argument naming the field);
// - `reset(...)` puts the state back to its initial value;
// - `step(...)` is noexcept, allocates nothing, never throws or logs, and returns a StepStatus;
// - non-finite inputs (NaN/inf): step() returns StepStatus::kNonFiniteInput, commands a zero
//   force/torque (the safe output: no actuation), and leaves the internal state as it was after
//   the last valid step, so the controller resumes cleanly when valid samples return. A result
//   that overflows from finite inputs is treated the same way (the state is only committed when
//   the command is finite);
// - non-finite robot-model output (an arm's RobotModel returning NaN/inf mass matrix, gravity,
//   kinematics): StepStatus::kModelFault, the safe torque is the model's gravity alone where it is
//   finite, else zero, state untouched;
// - online setters (set_target, QP box/row updates, profile changes) are noexcept, allocate
//   nothing and return false (or a fault status) for an invalid argument, keeping the old value.
#include <cmath>

namespace teletune::control {

enum class StepStatus : int {
  kOk = 0,
  kNonFiniteInput = 1,  ///< an input was NaN/inf: zero output, state untouched
  kSaturated = 2,       ///< output or integral state limited (still a valid output)
  kModelFault = 3,      ///< the robot model returned NaN/inf: safe torque (gravity or 0), state untouched
};

/// True for the statuses whose output is the safe command rather than the control law's.
inline bool is_fault(StepStatus s) noexcept {
  return s == StepStatus::kNonFiniteInput || s == StepStatus::kModelFault;
}

inline bool all_finite() noexcept { return true; }
template <class... T>
inline bool all_finite(double x, T... rest) noexcept {
  return std::isfinite(x) && all_finite(rest...);
}

}  // namespace teletune::control
