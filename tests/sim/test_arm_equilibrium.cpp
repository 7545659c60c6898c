// The 5.4.1 arm without SMC: its exact static equilibrium (Newton on the static balance) against the
// limit of a long closed-loop simulation, and the printed (5.31) B21 typo.
#include <gtest/gtest.h>

#include <cmath>

#include "teletune/sim/experiments.hpp"

namespace ts = teletune::sim;

TEST(ArmEquilibrium, ResidualVanishes) {
  for (bool typo : {false, true}) {
    const ts::ArmEquilibrium eq = ts::arm2dof_static_equilibrium(typo);
    EXPECT_TRUE(eq.converged) << typo;
    EXPECT_LT(eq.residual, 1e-9) << typo;
    EXPECT_LT(eq.iterations, 100);
  }
}

// The root does not depend on where on the run's path Newton starts (5 s or 10 s state).
TEST(ArmEquilibrium, SameRootFromOtherStarts) {
  const std::vector<double> p5 = ts::arm2dof_no_smc_pose(5.0), p10 = ts::arm2dof_no_smc_pose(10.0);
  const ts::ArmEquilibrium a = ts::arm2dof_static_equilibrium(false, p5[2], p5[3]);
  const ts::ArmEquilibrium b = ts::arm2dof_static_equilibrium(false, p10[2], p10[3]);
  EXPECT_NEAR(a.x, b.x, 1e-9);
  EXPECT_NEAR(a.y, b.y, 1e-9);
}

// The closed loop settles where the static balance says: a long run's end pose equals the root.
TEST(ArmEquilibrium, MatchesLongSimulationLimit) {
  const std::vector<double> p10 = ts::arm2dof_no_smc_pose(10.0);
  const ts::ArmEquilibrium eq = ts::arm2dof_static_equilibrium(false, p10[2], p10[3]);
  const std::vector<double> p60 = ts::arm2dof_no_smc_pose(60.0);
  const std::vector<double> p120 = ts::arm2dof_no_smc_pose(120.0);
  std::printf("equilibrium [%.6f, %.6f]; run 60 s [%.6f, %.6f]; 120 s [%.6f, %.6f]\n", eq.x, eq.y, p60[0], p60[1], p120[0],
              p120[1]);
  EXPECT_NEAR(p120[0], eq.x, 1e-4);
  EXPECT_NEAR(p120[1], eq.y, 1e-4);
  // and the 10 s snapshot is not there yet (the reason for solving the balance)
  EXPECT_GT(std::hypot(p10[0] - eq.x, p10[1] - eq.y), 1e-3);
}
