// Integration tests: each built-in reproduction runs (full length: each takes well under a second
// in Release) and its qualitative thesis claim holds.
#include <gtest/gtest.h>

#include "teletune/sim/experiments.hpp"

namespace ts = teletune::sim;

namespace {
const ts::Run& run(const ts::ExperimentResult& e, const std::string& name) {
  for (const auto& r : e.runs)
    if (r.name == name) return r;
  throw std::runtime_error("no run " + name);
}
double metric(const ts::ExperimentResult& e, const std::string& runname, const std::string& key) {
  return run(e, runname).metrics.at(key).get<double>();
}
void expect_claims(const ts::ExperimentResult& e, std::size_t n_expected_to_hold) {
  std::size_t held = 0;
  for (const auto& c : e.claims) {
    held += c.holds;
    std::printf("[%s] %s: %s (%s)\n", e.name.c_str(), c.holds ? "reproduced" : "NOT reproduced", c.text.c_str(),
                c.evidence.c_str());
  }
  EXPECT_GE(held, n_expected_to_hold);
}
}  // namespace

TEST(SimBuiltins, ListedAndRunnable) {
  EXPECT_EQ(ts::builtin_experiments().size(), 11u);
  EXPECT_TRUE(ts::is_builtin("chattering"));
  EXPECT_FALSE(ts::is_builtin("nope"));
  EXPECT_THROW(ts::run_builtin("nope"), std::invalid_argument);
}

// 3.6: STA's RMS below sigmoid's, sigmoid's below suboptimal's; control std sigmoid < STA <
// suboptimal; sign SMC chatters.
TEST(SimBuiltins, Chattering) {
  const auto e = ts::run_builtin("chattering");
  EXPECT_LT(metric(e, "sta", "rms_error_step"), metric(e, "sigmoid_smc", "rms_error_step"));
  EXPECT_LT(metric(e, "sigmoid_smc", "rms_error_step"), metric(e, "suboptimal", "rms_error_step"));
  EXPECT_LT(metric(e, "sigmoid_smc", "control_std_after_transient"), metric(e, "sta", "control_std_after_transient"));
  EXPECT_GT(metric(e, "sign_smc", "control_std_after_transient"), 10 * metric(e, "sta", "control_std_after_transient"));
  expect_claims(e, 3);
  EXPECT_EQ(e.verdict, ts::Verdict::kStable);
  // the gain grid (36 combinations) contains the default gains, for which both orderings hold
  auto count_of = [&](const std::string& prefix, int& n) -> int {
    for (const auto& row : e.table)
      if (row.quantity.rfind(prefix, 0) == 0) {
        int k = -1;
        EXPECT_EQ(std::sscanf(row.ours.c_str(), "%d of %d", &k, &n), 2) << row.ours;
        return k;
      }
    ADD_FAILURE() << "no row " << prefix;
    return -1;
  };
  int n = 0;
  const int rms_order = count_of("gain grid: Table 3.2", n);
  EXPECT_EQ(n, 36);
  const int both = count_of("gain grid: both", n);
  EXPECT_GE(both, 1);
  EXPECT_LE(both, rms_order);
  EXPECT_LT(rms_order, n) << "the issue's example (sigmoid K = 5 beats STA k1 = 2, k2 = 5) breaks it somewhere";
  EXPECT_NE(e.deviations.find("over a grid of 36 gain combinations"), std::string::npos);
  ts::ExperimentOptions o;
  o.sweeps = false;
  const auto quick = ts::run_builtin("chattering", o);
  EXPECT_EQ(quick.table.size() + 3, e.table.size());
}

TEST(SimBuiltins, Ismc) {
  const auto e = ts::run_builtin("ismc");
  EXPECT_NEAR(metric(e, "ismc", "sigma_at_t0"), 0.0, 1e-12);
  EXPECT_GT(metric(e, "standard_smc", "reaching_time"), 0.5);
  EXPECT_LT(metric(e, "ismc", "max_error_to_ideal"), 0.1 * metric(e, "standard_smc", "max_error_to_ideal"));
  expect_claims(e, 1);
}

// 3.8: the adaptive SMPC never exceeds its limit; the fixed one does.
TEST(SimBuiltins, Smpc) {
  const auto e = ts::run_builtin("smpc");
  EXPECT_LE(metric(e, "adaptive", "max_abs_v"), 1.0 + 0.02);
  EXPECT_GT(metric(e, "fixed", "max_abs_v"), 1.5);
  expect_claims(e, 1);
}

TEST(SimBuiltins, WallContact) {
  const auto e = ts::run_builtin("wall-contact");
  EXPECT_EQ(run(e, "filtered_force_sensor").verdict, ts::Verdict::kStable);
  EXPECT_LT(metric(e, "filtered_force_sensor", "free_motion_tracking_rms"), 1e-3);
  EXPECT_GT(metric(e, "filtered_force_sensor", "peak_contact_force"), 0.0);
  expect_claims(e, 1);
}

// 4.5 with tune's own L and H (lib/tuning in-process) and the runtime scheduler: the report states
// whether the thesis's claims hold; the test checks that the profiles are tune's (L absolutely
// stable from w = 0 at d = 1 s is the design's promise, so fixed L must be stable in closed loop)
// and that each claim's verdict is the one its runs imply.
TEST(SimBuiltins, VariableImpedance) {
  ts::ExperimentOptions o;
  o.sweeps = false;  // the robustness map is the report's (180 runs per observer)
  const auto e = ts::run_builtin("variable-impedance", o);
  EXPECT_EQ(run(e, "fixed_L").verdict, ts::Verdict::kStable);
  ASSERT_EQ(e.claims.size(), 5u);  // four claims with the non-conservative observer, one with slave_received
  const auto& L = run(e, "fixed_L");
  const auto& H = run(e, "fixed_H");
  const auto& two = run(e, "two_state");
  const double window = std::min(H.verdict_time, 40.0);
  int in_window = 0;
  for (const auto& t : two.metrics.at("bounce_times")) in_window += t.get<double>() < window ? 1 : 0;
  EXPECT_EQ(e.claims[0].holds, in_window < H.metrics.at("bounces").get<int>());
  EXPECT_EQ(e.claims[1].holds, metric(e, "two_state", "peak_contact_force") > 1.05 * metric(e, "fixed_L", "peak_contact_force"));
  EXPECT_EQ(e.claims[2].holds, two.verdict == ts::Verdict::kStable && H.verdict == ts::Verdict::kUnstable);
  EXPECT_EQ(e.claims[3].holds, L.verdict == ts::Verdict::kStable && two.verdict == ts::Verdict::kStable);
  EXPECT_GE(two.metrics.at("profile_switches").get<int>(), 1);
  EXPECT_EQ(e.verdict == ts::Verdict::kStable, two.verdict == ts::Verdict::kStable);
  // the setup names tune's design, not hand-picked profiles
  EXPECT_NE(e.setup.find("teletune tune"), std::string::npos);
  EXPECT_EQ(e.setup.find("nan"), std::string::npos);
}

// Every built-in renders the report's parts (setup, table, claims, runs, verdict, deviations) and
// no NaN anywhere in the Markdown.
TEST(SimBuiltins, ReportSectionsComplete) {
  ts::ExperimentOptions o;
  o.sweeps = false;
  for (const auto& b : ts::builtin_experiments()) {
    const auto e = ts::run_builtin(b.name, o);
    const std::string md = ts::experiment_markdown(e, "figures/" + b.name + ".png");
    for (const char* part : {"## ", "**Setup.**", "| quantity | thesis | ours | note |", "Runs: ", "Verdict: **",
                             "**Deviations.**", "![" })
      EXPECT_NE(md.find(part), std::string::npos) << b.name << " lacks " << part;
    EXPECT_FALSE(e.claims.empty()) << b.name;
    EXPECT_EQ(md.find("nan"), std::string::npos) << b.name;
    EXPECT_EQ(md.find("0000000"), std::string::npos) << b.name << ": float noise in the prose";
  }
}

TEST(SimBuiltins, PredictiveSmc) {
  const auto e = ts::run_builtin("predictive-smc");
  const double plain = metric(e, "delay_plain_smc", "sigma_pp_master");
  EXPECT_GT(plain, 2 * metric(e, "no_delay", "sigma_pp_master"));
  EXPECT_LT(metric(e, "delay_predictive_smc", "sigma_pp_master"), 0.5 * plain);
  expect_claims(e, 1);
}

TEST(SimBuiltins, Arm2Dof) {
  const auto e = ts::run_builtin("arm-2dof");
  // without SMC a static error of the order of the thesis's [1.608, -0.977]
  EXPECT_NEAR(metric(e, "no_smc", "final_x"), 1.608, 0.2);
  EXPECT_NEAR(metric(e, "no_smc", "final_y"), -0.977, 0.2);
  EXPECT_NEAR(metric(e, "sta_ismc", "final_x"), 2.0, 1e-3);
  EXPECT_NEAR(metric(e, "sta_ismc", "final_y"), -2.0, 1e-3);
  EXPECT_LT(metric(e, "y_trapezoid_sigma0", "rms_y_violation"), 0.1 * metric(e, "y_trapezoid_no_sigma0", "rms_y_violation"));
  EXPECT_LT(metric(e, "y_zero_sigma0", "rms_y_violation"), 0.1 * metric(e, "y_zero_no_sigma0", "rms_y_violation"));
  expect_claims(e, 2);
}

// 4.2.2-4.2.3: the sensitivity sweep, the envelope counterexample and the optimum, checked against
// independent evaluations of lib/network (not against typed numbers).
TEST(SimBuiltins, StabilityAnalysis) {
  ts::ExperimentOptions o;
  o.sweeps = false;
  const auto e = ts::run_builtin("stability-analysis", o);
  const auto& m = run(e, "analysis").metrics;
  // ks sweep at d = 0.1 s: w2 grows monotonically with ks, so the claim "almost no effect" is judged on the ends
  const auto w2ks = m.at("w2_vs_ks").get<std::vector<double>>();
  for (std::size_t i = 1; i < w2ks.size(); ++i) EXPECT_GT(w2ks[i], w2ks[i - 1]);
  EXPECT_NEAR(m.at("ks_relative_change").get<double>(), (w2ks.back() - w2ks.front()) / w2ks.front(), 1e-12);
  // the counterexample: its band from w = 0 ends before the envelope's root
  EXPECT_LT(metric(e, "analysis", "counterexample_w2"), metric(e, "analysis", "counterexample_w2_envelope"));
  // the substituted problem (4.24) has fewer degrees of freedom: its optimum cannot beat (4.23)'s
  EXPECT_LE(metric(e, "analysis", "optimum_w2_substitute"), metric(e, "analysis", "optimum_w2_envelope") * (1 + 1e-9));
}

// Table A.2 within a factor of the thesis's values where they are reproducible.
TEST(SimBuiltins, Differentiators) {
  const auto e = ts::run_builtin("differentiators");
  EXPECT_NEAR(metric(e, "no_noise", "rms_low_bandwidth"), 0.4975, 0.02);
  EXPECT_NEAR(metric(e, "no_noise", "rms_high_bandwidth"), 0.0100, 0.001);
  EXPECT_NEAR(metric(e, "noise", "rms_high_bandwidth"), 4.5472, 0.5);
  EXPECT_LT(metric(e, "no_noise", "rms_levant_2"), metric(e, "no_noise", "rms_levant_1"));
  EXPECT_LT(metric(e, "noise", "rms_levant_2"), 0.2);
  expect_claims(e, 2);
}

// Short runs (duration_scale) still run end to end.
TEST(SimBuiltins, ShortRuns) {
  ts::ExperimentOptions o;
  o.duration_scale = 0.2;
  o.substeps = 4;
  o.sweeps = false;
  for (const auto& b : ts::builtin_experiments()) {
    const auto e = ts::run_builtin(b.name, o);
    EXPECT_FALSE(e.runs.empty()) << b.name;
    if (b.name == "stability-analysis")  // network analysis: no trace, its figures are in the table
      EXPECT_GE(e.table.size(), 6u);
    else
      EXPECT_GT(e.runs[0].trace.rows(), 10u) << b.name;
  }
}
