// Linear differentiators (A.9)-(A.10): Tustin dirty derivative and second-order differentiator.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>

#include "teletune/control/linear_diff.hpp"

namespace tc = teletune::control;
using cd = std::complex<double>;

TEST(LinearDiff, CoefficientsOfA9AndA10) {
  tc::DirtyDerivative hf({100.0, 0.004}), lf({1.0, 0.004});
  EXPECT_NEAR(hf.b(), 250.0 / 3.0, 1e-12);  // (A.9) 250/3 (z-1)/(z-2/3)
  EXPECT_NEAR(hf.a(), 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(lf.b(), 500.0 / 501.0, 1e-15);  // (A.10) 500 (z-1)/(501 z - 499)
  EXPECT_NEAR(lf.a(), 499.0 / 501.0, 1e-15);
  try {
    tc::DirtyDerivative bad({0.0, 0.004});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bandwidth"), std::string::npos);
  }
  EXPECT_THROW(tc::SecondOrderDifferentiator({100, 0.7, 0.0}), std::invalid_argument);
  EXPECT_THROW(tc::SecondOrderDifferentiator({100, -1, 0.004}), std::invalid_argument);
}

// Steady-state sine response equals |H(e^{jwT})| from the closed-form Tustin transfer function
// (H(s) at s = (2/T)(z-1)/(z+1)), and at low frequency approaches the ideal jw.
TEST(LinearDiff, FrequencyResponseMatchesClosedForm) {
  const double T = 0.004;
  for (double w : {0.5, 5.0, 50.0, 300.0}) {
    const cd z = std::exp(cd(0, w * T));
    const cd s = (2.0 / T) * (z - 1.0) / (z + 1.0);
    const double wp = 100, wn = 80, zeta = 0.7;
    const cd H1 = wp * s / (s + wp), H2 = wn * wn * s / (s * s + 2 * zeta * wn * s + wn * wn);
    tc::DirtyDerivative d1({wp, T});
    tc::SecondOrderDifferentiator d2({wn, zeta, T});
    d1.reset(0.0);
    d2.reset(0.0);
    double amp1 = 0, amp2 = 0;
    const int N = 20000;
    for (int k = 0; k < N; ++k) {
      const double f = std::sin(w * k * T);
      d1.step(f);
      d2.step(f);
      if (k > N / 2) {
        amp1 = std::max(amp1, std::fabs(d1.derivative()));
        amp2 = std::max(amp2, std::fabs(d2.derivative()));
      }
    }
    // sampled maximum of a sinusoid underestimates the amplitude by at most 1 - cos(wT/2)
    const double tol = 1 - std::cos(w * T / 2) + 1e-3;
    EXPECT_NEAR(amp1 / std::abs(H1), 1.0, tol) << w;
    EXPECT_NEAR(amp2 / std::abs(H2), 1.0, tol) << w;
    if (w < 1) {
      EXPECT_NEAR(std::abs(H1) / w, 1.0, 1e-3);
      EXPECT_NEAR(std::abs(H2) / w, 1.0, 1e-3);
    }
  }
}

// A ramp of slope 3 is differentiated exactly in steady state (H(1) derivative gain is 1).
TEST(LinearDiff, RampGivesSlope) {
  tc::DirtyDerivative d1({20.0, 0.004});
  tc::SecondOrderDifferentiator d2({20.0, 0.9, 0.004});
  d1.reset(1.0);
  d2.reset(1.0);
  for (int k = 0; k < 5000; ++k) {
    d1.step(1.0 + 3.0 * k * 0.004);
    d2.step(1.0 + 3.0 * k * 0.004);
  }
  EXPECT_NEAR(d1.derivative(), 3.0, 1e-9);
  EXPECT_NEAR(d2.derivative(), 3.0, 1e-9);
}

TEST(LinearDiff, NonFiniteInputLeavesStateUntouched) {
  tc::DirtyDerivative d1({20.0, 0.004});
  tc::SecondOrderDifferentiator d2({20.0, 0.9, 0.004});
  for (int k = 0; k < 10; ++k) {
    d1.step(k * 0.01);
    d2.step(k * 0.01);
  }
  const double y1 = d1.derivative(), y2 = d2.derivative();
  EXPECT_EQ(d1.step(NAN), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(d2.step(-INFINITY), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(d1.derivative(), y1);
  EXPECT_EQ(d2.derivative(), y2);
  d1.step(0.1);
  d2.step(0.1);
  EXPECT_NEAR(d1.derivative(), y1, 0.5);  // resumes from the held state, no jump from 0
  EXPECT_NEAR(d2.derivative(), y2, 0.5);
}
