// Predictive SMC against a D-sample actuator delay (5.6, (5.43)-(5.51) re-derived for any D).
#include <gtest/gtest.h>

#include "plants_1dof.hpp"

#include <array>
#include <cmath>
#include <deque>
#include <random>

#include "teletune/control/predictive_smc.hpp"

namespace tc = teletune::control;

namespace {
using teletune::test::Ideal;
using teletune::test::Plant;


tc::MasterSmcConfig table31(double K) {
  tc::MasterSmcConfig c;
  c.device.estimate = {1.2, 2.6};
  c.device.target = {1.0, 4.0, 4.0};
  c.surface.dt = 0.004;
  c.law.K = K;
  c.law.kind = tc::Switching::kSign;
  return c;
}

// Peak-to-peak of Sigma and of x - x_ideal over 6..10 s on the Table 3.1 master whose force
// reaches the plant `plant_delay` samples late; the controller predicts `D` steps.
struct CycleResult {
  double sigma_pp, err_pp;
};
CycleResult limit_cycle(int plant_delay, int D, double K) {
  tc::PredictiveMasterSmcConfig c;
  c.base = table31(K);
  c.delay_steps = D;
  tc::PredictiveMasterSmc<8> ctl(c);
  Plant p{1.0, 2.0};
  Ideal ideal{1.0, 4.0, 4.0};
  std::deque<double> fifo(static_cast<std::size_t>(plant_delay), 0.0);
  double smin = 1e9, smax = -1e9, emin = 1e9, emax = -1e9;
  for (int k = 0; k < 2500; ++k) {
    const double t = k * 0.004, fh = t >= 1.0 ? 5.0 : 0.0;
    ctl.step({p.x, p.v, fh, 0.0});
    fifo.push_back(ctl.force());
    const double f = fifo.front();
    fifo.pop_front();
    if (t > 6.0) {
      smin = std::min(smin, ctl.surface().Sigma());
      smax = std::max(smax, ctl.surface().Sigma());
      emin = std::min(emin, p.x - ideal.x);
      emax = std::max(emax, p.x - ideal.x);
    }
    p.advance(f + fh, 0.004);
    ideal.advance(fh, 0.004);
  }
  return {smax - smin, emax - emin};
}
}  // namespace

TEST(PredictiveSmc, ConfigValidation) {
  tc::PredictiveMasterSmcConfig c;
  c.delay_steps = 9;
  EXPECT_THROW(tc::PredictiveMasterSmc<8>{c}, std::invalid_argument);
  c.delay_steps = -1;
  EXPECT_THROW(tc::PredictiveMasterSmc<8>{c}, std::invalid_argument);
  c.delay_steps = 8;
  EXPECT_NO_THROW(tc::PredictiveMasterSmc<8>{c});
}

// D = 0 is plain SMC, sample for sample.
TEST(PredictiveSmc, ZeroDelayIsPlainSmc) {
  tc::PredictiveMasterSmcConfig c;
  c.base = table31(7.0);
  c.base.law.kind = tc::Switching::kSigmoid;
  c.base.law.phi = 0.1;
  c.delay_steps = 0;
  tc::PredictiveMasterSmc<4> pred(c);
  tc::MasterSmc plain(c.base);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 500; ++k) {
    const tc::MasterSignals s{u(rng), u(rng), u(rng), u(rng)};
    pred.step(s);
    plain.step(s);
    ASSERT_EQ(pred.force(), plain.force());
    ASSERT_EQ(pred.sigma_hat(), plain.surface().Sigma());
  }
}

// On the nominal plant (m = m_hat, b = b_hat = 0, constant f_h) with a D-sample input delay,
// Sigma_hat(k+D|k) predicts the Sigma measured D samples later. The sign law (K = 5) keeps
// Sigma moving (the delay makes it cycle); the prediction error is the Euler error only, below
// 10 % of the error of the no-prediction guess Sigma(k), for D = 1..5. The delay line starts
// with the force of v = 0 (f = -f_h), consistent with the controller's empty command buffer.
TEST(PredictiveSmc, PredictionMatchesFutureSigma) {
  for (int D = 1; D <= 5; ++D) {
    tc::PredictiveMasterSmcConfig c;
    c.base = table31(5.0);
    c.base.device.estimate = {1.0, 0.0};
    c.base.surface.integral_sliding = false;  // start off the surface: a reaching phase
    c.delay_steps = D;
    tc::PredictiveMasterSmc<8> ctl(c);
    Plant p{1.0, 0.0, 0.5, 0.0};
    const double fh = 2.0;
    std::deque<double> fifo(static_cast<std::size_t>(D), -fh);
    std::vector<double> sig, pred;
    for (int k = 0; k < 1000; ++k) {
      ctl.step({p.x, p.v, fh, 0.0});
      sig.push_back(ctl.surface().Sigma());
      pred.push_back(ctl.sigma_hat());
      fifo.push_back(ctl.force());
      const double f = fifo.front();
      fifo.pop_front();
      p.advance(f + fh, 0.004);
    }
    double err_pred = 0, err_hold = 0;
    for (std::size_t k = 0; k + D < sig.size(); ++k) {
      err_pred = std::max(err_pred, std::fabs(pred[k] - sig[k + D]));
      err_hold = std::max(err_hold, std::fabs(sig[k] - sig[k + D]));
    }
    EXPECT_GT(err_hold, 0.02) << D;  // Sigma does move over D samples
    EXPECT_LT(err_pred, 0.1 * err_hold) << "D=" << D;
    std::printf("D=%d: max |Sigma_hat(k+D|k) - Sigma(k+D)| %.2e vs hold %.2e\n", D, err_pred,
                err_hold);
  }
}

// 12 ms actuator delay at T = 4 ms (D = 3): plain sign SMC falls into a limit cycle; the
// predictive SMC with D = 3 shrinks it (Fig. 5.11/5.13).
TEST(PredictiveSmc, ReducesLimitCycleWithThreeSampleDelay) {
  const auto none = limit_cycle(0, 0, 10.0);
  const auto plain = limit_cycle(3, 0, 10.0);
  const auto pred = limit_cycle(3, 3, 10.0);
  std::printf("peak-to-peak Sigma / x-error over 6-10 s: no delay %.3e / %.3e, delay 3 plain "
              "%.3e / %.3e, predictive D=3 %.3e / %.3e\n",
              none.sigma_pp, none.err_pp, plain.sigma_pp, plain.err_pp, pred.sigma_pp,
              pred.err_pp);
  EXPECT_GT(plain.sigma_pp, 2 * none.sigma_pp);  // the delay does create the cycle
  EXPECT_LT(pred.sigma_pp, 0.5 * plain.sigma_pp);
  EXPECT_LT(pred.err_pp, 0.5 * plain.err_pp);
}

TEST(PredictiveSmc, NonFiniteInputZeroForceStateUntouched) {
  tc::PredictiveMasterSmcConfig c;
  c.base = table31(5.0);
  c.delay_steps = 3;
  tc::PredictiveMasterSmc<8> a(c), b(c);
  for (int k = 0; k < 5; ++k) {
    a.step({0.1 * k, 0.1, 1.0, 0.0});
    b.step({0.1 * k, 0.1, 1.0, 0.0});
  }
  EXPECT_EQ(a.step({NAN, 0.1, 1.0, 0.0}), tc::StepStatus::kNonFiniteInput);
  EXPECT_EQ(a.force(), 0.0);
  // surface and law untouched: they resume like a controller that never saw the NaN ...
  EXPECT_EQ(a.surface().integral(), b.surface().integral());
  EXPECT_EQ(a.surface().Sigma(), b.surface().Sigma());
  // ... but the delay line advanced with the 0 N really sent, as the acceleration it means at the
  // last valid sample (x' = 0.1, f_h = 1): v_safe = -(b_hat x' - f_h) / m_hat
  const auto& e = c.base.device.estimate;
  EXPECT_EQ(a.past_command(2), -(e.b_hat * 0.1 - 1.0) / e.m_hat);
  EXPECT_EQ(a.past_command(0), b.past_command(1));
  EXPECT_EQ(a.past_command(1), b.past_command(2));
  a.step({0.6, 0.1, 1.0, 0.0});
  b.step({0.6, 0.1, 1.0, 0.0});
  EXPECT_TRUE(std::isfinite(a.force()));
  EXPECT_EQ(a.surface().integral(), b.surface().integral());
}
