// Order and delay selection by AIC: a planted 6-tap FIR is chosen among FIR lengths, the thesis's
// second-order filter with a one-sample read delay among continuous orders and dead times; the
// table's AIC and FPE against their formulas.
#include <cmath>

#include <gtest/gtest.h>

#include "signals.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/synth_actuator.hpp"

using namespace teletune::ident;

TEST(OrderSelection, PlantedFirLengthAndSecondOrderDelay) {
  {
    const std::size_t n = 4000;
    const auto u = test::white(n, 51), e = test::white(n, 52);
    const std::vector<double> h = {0.0, 0.2, 0.5, 0.3, -0.15, 0.08};  // lags 0..5, the last one small
    std::vector<double> y(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < h.size(); ++i)
        if (k >= i) y[k] += h[i] * u[k - i];
      y[k] += 0.02 * e[k];
    }
    ActuatorIdentOptions o;
    o.fixed_delay = 1;
    const ActuatorIdentResult r = identify_actuator(u, y, 0.004, o);
    ASSERT_GE(r.best_fir, 0);
    EXPECT_EQ(r.candidates[static_cast<std::size_t>(r.best_fir)].order, 6);
    const double N = static_cast<double>(n);
    for (const auto& c : r.candidates) {
      EXPECT_NEAR(c.aic, N * std::log(c.sse / N) + 2 * c.parameters, 1e-9 * std::abs(c.aic));
      EXPECT_NEAR(c.fpe, c.sse / N * (N + c.parameters) / (N - c.parameters), 1e-12 * c.fpe);
    }
  }
  {
    SynthActuatorOptions s;  // F2, one-sample read delay
    s.duration = 20;
    s.seed = 3;
    const SynthActuatorLog log = synth_actuator(s);
    ActuatorIdentOptions o;
    o.max_delay = 4;
    const ActuatorIdentResult r = identify_actuator(log.input[0], log.output[0], s.sample_time, o);
    ASSERT_GE(r.best_continuous, 0);
    const auto& b = r.candidates[static_cast<std::size_t>(r.best_continuous)];
    EXPECT_EQ(b.order, 2);
    EXPECT_EQ(b.delay, 1);
    int continuous = 0;
    for (const auto& c : r.candidates) continuous += c.family == "continuous";
    EXPECT_EQ(continuous, 15);  // orders 1, 2, 3 at dead times 0..4
  }
}
