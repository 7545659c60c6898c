// Held-out validation on the tail of a log: the split, and the fit of the true model on the
// held-out part against its closed form at a known SNR.
#include <cmath>

#include <gtest/gtest.h>

#include "teletune/core/error.hpp"
#include "teletune/ident/actuator.hpp"
#include "teletune/ident/synth_actuator.hpp"

using namespace teletune::ident;

TEST(Holdout, Split) {
  EXPECT_EQ(holdout_split(1000, 0.25, 256, 52), 750u);
  EXPECT_EQ(holdout_split(1001, 0.25, 256, 52), 751u);  // round(750.75)
  EXPECT_EQ(holdout_split(1000, 0.0, 256, 52), 0u);     // off
  EXPECT_EQ(holdout_split(300, 0.25, 256, 52), 0u);     // estimation part below one segment
  EXPECT_EQ(holdout_split(1000, 0.95, 10, 52), 50u);
  EXPECT_EQ(holdout_split(100, 0.25, 10, 52), 0u);      // validation part too short
}

TEST(Holdout, TrueModelOnTheTailFitsAsTheSnrSays) {
  // y = F2 u + n at 30 dB: the true model's fit is 100 (1 - |n| / |y - mean y|), in expectation
  // 100 (1 - 1/sqrt(1 + 10^3)) = 96.839 %. The identified model, estimated on the first 75 %,
  // must come as close on the last 25 % it never saw.
  SynthActuatorOptions s;
  s.duration = 40;
  s.seed = 17;
  const SynthActuatorLog log = synth_actuator(s);
  const auto& u = log.input[0];
  const auto& y = log.output[0];
  const std::size_t split = holdout_split(u.size(), 0.25, 256, 52);
  ASSERT_GT(split, 0u);
  ActuatorIdentOptions o;
  o.fixed_delay = 1;
  ActuatorIdentResult r = identify_actuator(std::vector<double>(u.begin(), u.begin() + static_cast<long>(split)),
                                            std::vector<double>(y.begin(), y.begin() + static_cast<long>(split)),
                                            s.sample_time, o);
  EXPECT_EQ(r.samples, split);
  const ValidationFits v = validate_actuator_tail(r, u, y, split);
  const double expected = 100 * (1 - 1 / std::sqrt(1001.0));
  std::printf("held-out fit: second %.3f %% (closed form %.3f %%), estimation %.3f %%\n", v.second, expected,
              r.second.fit_percent);
  EXPECT_NEAR(v.second, expected, 0.3);  // |n|/|y| over 3750 samples: sd of the ratio ~ 0.04 % points
  // The true model's fit on the tail, brute force: simulate it over the whole log.
  ActuatorIdentResult t = r;
  t.second.tf = thesis_filter(ThesisFilter::kF2);
  const ValidationFits vt = validate_actuator_tail(t, u, y, split);
  EXPECT_NEAR(vt.second, expected, 0.3);
  EXPECT_LT(std::abs(v.second - vt.second), 0.1);  // the estimate is as good as the truth there
  EXPECT_FALSE(reject_on_validation(r, v));
  ValidationFits bad = v;
  bad.first = -5;
  EXPECT_TRUE(reject_on_validation(r, bad));
  EXPECT_FALSE(r.first.accepted);
  EXPECT_NE(r.first.reason.find("validation data"), std::string::npos);
  EXPECT_THROW(validate_actuator_tail(r, u, y, u.size()), teletune::InputError);
}
