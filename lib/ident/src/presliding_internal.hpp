#pragma once
// Private to lib/ident: what the position-driven dynamic friction models (lugre.cpp,
// presliding.cpp) share.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "teletune/control/friction_ff.hpp"
#include "teletune/ident/friction_fit.hpp"

namespace teletune::ident::detail {

// The two branches of the static model (B.4) at (q, qd), unsmoothed, as midpoint M and half gap D:
// B+ = M + D, B- = M - D. A presliding state s in [-1, 1] gives tau_f = M + D s: s = +-1 in steady
// sliding is the static model of that direction; the switch between the branches (Coulomb,
// Stribeck, and the spring and viscous terms of the two sides) follows the bristles, not sgn(qd).
// The runtime's own (control::PositionLugre uses them): one definition.
using control::detail::branch_mid_gap;
using control::detail::gap_floor;

// Median (0 for an empty vector).
double median_or_zero(std::vector<double> v);

// Smallest non-zero |q_{k+1} - q_k| (the position quantum of an encoder log); 0 if q is constant.
double position_quantum(const std::vector<double>& q);

// Motion direction (+1/-1) of every sample with hysteresis: a play operator of half width eps on q,
// so that position noise at rest does not flip the side. Starts with the sign of qd[0].
std::vector<signed char> motion_direction(const std::vector<double>& q, const std::vector<double>& qd,
                                          double eps);

// Sample intervals h_k = t_{k+1} - t_k from d.t when given (size n - 1), else dt.
std::vector<double> sample_steps(const FrictionData& d, double dt);

}  // namespace teletune::ident::detail
