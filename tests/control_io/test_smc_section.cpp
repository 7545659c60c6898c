// "smc" section of the tuning file: round trip, one test per rejection (JSON path named), and
// the sufficient gain conditions against hand-computed bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "teletune/control_io/smc_section.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"

using namespace teletune;
using namespace teletune::tuning_file;

namespace {

Json device(const char* law) {
  Json d;
  d["law"] = law;
  const std::string l = law;
  if (l == "super_twisting") d["gains"] = {{"k1", 8.0}, {"k2", 5.0}};
  else if (l == "suboptimal") d["gains"] = {{"u_max", 30.0}, {"alpha_star", 0.5}, {"diff_order", 2}, {"diff_lipschitz", 60.0}};
  else if (l == "sign") d["gains"] = {{"K", 5.0}};
  else d["gains"] = {{"K", 5.0}, {"phi", 0.02}};
  d["estimate"] = {{"m_hat", 1.2}, {"b_hat", 2.6}};
  d["uncertainty"] = {{"zeta_min", 0.8}, {"zeta_max", 1.25}, {"eta_max", 1.0},
                      {"veq_max", 10.0}, {"mu", 0.1},       {"rho_rate_max", 2.0}};
  return d;
}

Json section() {
  Json s;
  s["master"] = device("saturation");
  s["master"]["ismc"] = false;
  s["master"]["integral_limit"] = 0.5;
  s["master"]["predictive"] = {{"delay_samples", 3}};
  s["master"]["differentiator"] = {{"order", 2}, {"lipschitz", 100.0}, {"substeps", 4}};
  s["master"]["design"] = {{"safety_factor", 1.5}};
  s["slave"] = device("super_twisting");
  return s;
}

// Applies `edit` to the sample section and expects an InputError whose JSON path contains `path`.
void expect_rejected(const std::function<void(Json&)>& edit, const std::string& path) {
  Json s = section();
  edit(s);
  try {
    smc_section_from_json(s, "t.json");
    FAIL() << "accepted a bad section; expected an error at " << path;
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().json_path, path) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_EQ(e.code(), ExitCode::kBadInput);
  }
}

const SmcGainCheck& find(const std::vector<SmcGainCheck>& v, const std::string& dev, const std::string& id) {
  for (const auto& c : v)
    if (c.device == dev && c.id == id) return c;
  throw std::runtime_error("check not found: " + dev + " " + id);
}

SmcSection one(SmcLaw law, double zmin, double zmax, double eta, double veq, double mu, double C) {
  SmcDevice d;
  d.law = law;
  d.uncertainty = {zmin, zmax, eta, veq, mu, C};
  SmcSection s;
  s.master = d;
  return s;
}

}  // namespace

TEST(SmcSection, ParsesEveryField) {
  const SmcSection s = smc_section_from_json(section(), "t.json");
  ASSERT_TRUE(s.master && s.slave);
  const SmcDevice& m = *s.master;
  EXPECT_EQ(m.law, SmcLaw::kSaturation);
  EXPECT_EQ(m.K, 5.0);
  EXPECT_EQ(m.phi, 0.02);
  EXPECT_EQ(m.estimate.m_hat, 1.2);
  EXPECT_EQ(m.estimate.b_hat, 2.6);
  EXPECT_EQ(m.uncertainty.zeta_min, 0.8);
  EXPECT_EQ(m.uncertainty.zeta_max, 1.25);
  EXPECT_EQ(m.uncertainty.eta_max, 1.0);
  EXPECT_EQ(m.uncertainty.veq_max, 10.0);
  EXPECT_EQ(m.uncertainty.mu, 0.1);
  EXPECT_FALSE(m.ismc);
  EXPECT_EQ(m.integral_limit, 0.5);
  ASSERT_TRUE(m.predictive_delay);
  EXPECT_EQ(*m.predictive_delay, 3);
  ASSERT_TRUE(m.differentiator);
  EXPECT_EQ(m.differentiator->order, 2);
  EXPECT_EQ(m.differentiator->lipschitz, 100.0);
  EXPECT_EQ(m.differentiator->substeps, 4);
  EXPECT_EQ(m.design["safety_factor"], 1.5);
  const SmcDevice& sl = *s.slave;
  EXPECT_EQ(sl.law, SmcLaw::kSuperTwisting);
  EXPECT_EQ(sl.k1, 8.0);
  EXPECT_EQ(sl.k2, 5.0);
  EXPECT_TRUE(sl.ismc);                          // default
  EXPECT_TRUE(std::isinf(sl.integral_limit));    // default: no limit
  EXPECT_FALSE(sl.predictive_delay);
  EXPECT_FALSE(sl.differentiator);
}

TEST(SmcSection, RoundTripEveryLaw) {
  for (const char* law : {"sign", "saturation", "sigmoid", "super_twisting", "suboptimal"}) {
    Json s = section();
    s["slave"] = device(law);
    const SmcSection a = smc_section_from_json(s, "t.json");
    const Json j = smc_section_to_json(a);
    const SmcSection b = smc_section_from_json(j, "t.json");
    EXPECT_EQ(smc_section_to_json(b), j) << law;
    EXPECT_EQ(to_string(b.slave->law), std::string(law));
    EXPECT_EQ(smc_law_from_string(law), b.slave->law);
  }
  // integral_limit: +inf is written as null and read back as +inf
  Json s = section();
  s["slave"]["integral_limit"] = nullptr;
  const Json j = smc_section_to_json(smc_section_from_json(s, "t.json"));
  EXPECT_TRUE(j["slave"]["integral_limit"].is_null());
  EXPECT_TRUE(std::isinf(smc_section_from_json(j, "t.json").slave->integral_limit));
}

TEST(SmcSection, RoundTripThroughTheTuningFile) {
  Tuning t;
  t.smc = section();
  const Tuning u = tuning_from_json(tuning_to_json(t), "t.json");
  EXPECT_EQ(smc_section_to_json(smc_section(u, "t.json")),
            smc_section_to_json(smc_section_from_json(section(), "t.json")));
  Tuning none;
  EXPECT_TRUE(smc_section(none, "t.json").empty());
  EXPECT_FALSE(smc_law_from_string("twisting"));
}

TEST(SmcSection, RejectsNonObject) { expect_rejected([](Json& s) { s = Json::array(); }, "/smc"); }
TEST(SmcSection, RejectsUnknownTopKey) { expect_rejected([](Json& s) { s["operator"] = 1; }, "/smc/operator"); }
TEST(SmcSection, RejectsUnknownDeviceKey) {
  expect_rejected([](Json& s) { s["master"]["gainz"] = 1; }, "/smc/master/gainz");
}
TEST(SmcSection, RejectsUnknownLaw) {
  expect_rejected([](Json& s) { s["master"]["law"] = "twisting"; }, "/smc/master/law");
}
TEST(SmcSection, RejectsLawNotString) { expect_rejected([](Json& s) { s["slave"]["law"] = 3; }, "/smc/slave/law"); }
TEST(SmcSection, RejectsMissingLaw) { expect_rejected([](Json& s) { s["slave"].erase("law"); }, "/smc/slave/law"); }
TEST(SmcSection, RejectsMissingGains) {
  expect_rejected([](Json& s) { s["master"].erase("gains"); }, "/smc/master/gains");
}
TEST(SmcSection, RejectsNegativeK) {
  expect_rejected([](Json& s) { s["master"]["gains"]["K"] = -1.0; }, "/smc/master/gains/K");
}
TEST(SmcSection, RejectsKNotNumber) {
  expect_rejected([](Json& s) { s["master"]["gains"]["K"] = "5"; }, "/smc/master/gains/K");
}
TEST(SmcSection, RejectsZeroPhi) {
  expect_rejected([](Json& s) { s["master"]["gains"]["phi"] = 0.0; }, "/smc/master/gains/phi");
}
TEST(SmcSection, RejectsMissingPhiForSaturation) {
  expect_rejected([](Json& s) { s["master"]["gains"].erase("phi"); }, "/smc/master/gains/phi");
}
TEST(SmcSection, RejectsGainOfAnotherLaw) {
  expect_rejected([](Json& s) { s["master"]["gains"]["k1"] = 1.0; }, "/smc/master/gains/k1");
}
TEST(SmcSection, RejectsNegativeK2) {
  expect_rejected([](Json& s) { s["slave"]["gains"]["k2"] = -0.1; }, "/smc/slave/gains/k2");
}
TEST(SmcSection, RejectsMissingK1) {
  expect_rejected([](Json& s) { s["slave"]["gains"].erase("k1"); }, "/smc/slave/gains/k1");
}
TEST(SmcSection, RejectsAlphaStarOutOfRange) {
  expect_rejected([](Json& s) { s["slave"] = device("suboptimal"); s["slave"]["gains"]["alpha_star"] = 1.0; },
                  "/smc/slave/gains/alpha_star");
}
TEST(SmcSection, RejectsZeroUmax) {
  expect_rejected([](Json& s) { s["slave"] = device("suboptimal"); s["slave"]["gains"]["u_max"] = 0.0; },
                  "/smc/slave/gains/u_max");
}
TEST(SmcSection, RejectsDiffOrderOutOfRange) {
  expect_rejected([](Json& s) { s["slave"] = device("suboptimal"); s["slave"]["gains"]["diff_order"] = 6; },
                  "/smc/slave/gains/diff_order");
}
TEST(SmcSection, RejectsNonIntegerDiffOrder) {
  expect_rejected([](Json& s) { s["slave"] = device("suboptimal"); s["slave"]["gains"]["diff_order"] = 1.5; },
                  "/smc/slave/gains/diff_order");
}
TEST(SmcSection, RejectsZeroMhat) {
  expect_rejected([](Json& s) { s["master"]["estimate"]["m_hat"] = 0.0; }, "/smc/master/estimate/m_hat");
}
TEST(SmcSection, RejectsNegativeBhat) {
  expect_rejected([](Json& s) { s["slave"]["estimate"]["b_hat"] = -1.0; }, "/smc/slave/estimate/b_hat");
}
TEST(SmcSection, RejectsUnknownEstimateKey) {
  expect_rejected([](Json& s) { s["slave"]["estimate"]["k_hat"] = 1.0; }, "/smc/slave/estimate/k_hat");
}
TEST(SmcSection, RejectsMissingUncertainty) {
  expect_rejected([](Json& s) { s["slave"].erase("uncertainty"); }, "/smc/slave/uncertainty");
}
TEST(SmcSection, RejectsZeroZetaMin) {
  expect_rejected([](Json& s) { s["master"]["uncertainty"]["zeta_min"] = 0.0; }, "/smc/master/uncertainty/zeta_min");
}
TEST(SmcSection, RejectsZetaMaxBelowZetaMin) {
  expect_rejected([](Json& s) { s["master"]["uncertainty"]["zeta_max"] = 0.7; }, "/smc/master/uncertainty/zeta_max");
}
TEST(SmcSection, RejectsNegativeEtaMax) {
  expect_rejected([](Json& s) { s["master"]["uncertainty"]["eta_max"] = -1.0; }, "/smc/master/uncertainty/eta_max");
}
TEST(SmcSection, RejectsVeqMaxNotNumber) {
  expect_rejected([](Json& s) { s["master"]["uncertainty"]["veq_max"] = nullptr; }, "/smc/master/uncertainty/veq_max");
}
TEST(SmcSection, RejectsNegativeMu) {
  expect_rejected([](Json& s) { s["master"]["uncertainty"]["mu"] = -0.1; }, "/smc/master/uncertainty/mu");
}
TEST(SmcSection, RejectsMissingRhoRateForSta) {
  expect_rejected([](Json& s) { s["slave"]["uncertainty"].erase("rho_rate_max"); },
                  "/smc/slave/uncertainty/rho_rate_max");
}
TEST(SmcSection, RejectsIsmcNotBoolean) {
  expect_rejected([](Json& s) { s["master"]["ismc"] = 1; }, "/smc/master/ismc");
}
TEST(SmcSection, RejectsNegativeIntegralLimit) {
  expect_rejected([](Json& s) { s["master"]["integral_limit"] = -0.5; }, "/smc/master/integral_limit");
}
TEST(SmcSection, RejectsPredictiveDelayTooLong) {
  expect_rejected([](Json& s) { s["master"]["predictive"]["delay_samples"] = kMaxPredictiveDelay + 1; },
                  "/smc/master/predictive/delay_samples");
}
TEST(SmcSection, RejectsNegativePredictiveDelay) {
  expect_rejected([](Json& s) { s["master"]["predictive"]["delay_samples"] = -1; },
                  "/smc/master/predictive/delay_samples");
}
TEST(SmcSection, RejectsUnknownPredictiveKey) {
  expect_rejected([](Json& s) { s["master"]["predictive"]["delay"] = 0.012; }, "/smc/master/predictive/delay");
}
TEST(SmcSection, RejectsDifferentiatorOrder) {
  expect_rejected([](Json& s) { s["master"]["differentiator"]["order"] = 0; }, "/smc/master/differentiator/order");
}
TEST(SmcSection, RejectsDifferentiatorLipschitz) {
  expect_rejected([](Json& s) { s["master"]["differentiator"]["lipschitz"] = 0.0; },
                  "/smc/master/differentiator/lipschitz");
}
TEST(SmcSection, RejectsDifferentiatorSubsteps) {
  expect_rejected([](Json& s) { s["master"]["differentiator"]["substeps"] = 0; },
                  "/smc/master/differentiator/substeps");
}
TEST(SmcSection, TuningLoaderRejectsNonObjectSection) {
  Tuning t;
  Json doc = tuning_to_json(t);
  doc["smc"] = 3;
  EXPECT_THROW(tuning_from_json(doc, "t.json"), InputError);
}

// (3.48): mu = 0.1, eta_max = 1, zeta in [0.8, 1.25], veq_max = 10: max(0.25, 0.2) = 0.25, so
// K > (0.1 + 1 + 0.25 * 10) / 0.8 = 4.5.
TEST(SmcGainChecks, FirstOrderBound348) {
  SmcSection s = one(SmcLaw::kSaturation, 0.8, 1.25, 1.0, 10.0, 0.1, 0.0);
  s.master->K = 4.51;
  auto c = find(check_smc_gains(s), "master", "smc_bound_3.48");
  EXPECT_NEAR(c.bound, 4.5, 1e-12);
  EXPECT_NEAR(c.margin, 0.01, 1e-12);
  EXPECT_TRUE(c.holds);
  EXPECT_EQ(c.gain, "K");
  EXPECT_NE(c.note.find("boundary layer"), std::string::npos);
  s.master->K = 4.49;
  c = find(check_smc_gains(s), "master", "smc_bound_3.48");
  EXPECT_FALSE(c.holds);
  EXPECT_NEAR(c.margin, -0.01, 1e-12);
  s.master->K = 4.5;  // the bound is strict
  EXPECT_FALSE(find(check_smc_gains(s), "master", "smc_bound_3.48").holds);
}

// The lower side of zeta dominates: zeta in [0.5, 1.1]: max(0.1, 0.5) = 0.5,
// K > (0.1 + 1 + 0.5 * 10) / 0.5 = 12.2 (the printed zeta_max - 1 alone would give 4.2).
TEST(SmcGainChecks, FirstOrderBoundUsesBothSidesOfZeta) {
  SmcSection s = one(SmcLaw::kSign, 0.5, 1.1, 1.0, 10.0, 0.1, 0.0);
  s.master->K = 12.21;
  auto c = find(check_smc_gains(s), "master", "smc_bound_3.48");
  EXPECT_NEAR(c.bound, 12.2, 1e-12);
  EXPECT_TRUE(c.holds);
  EXPECT_TRUE(c.note.empty());
  s.master->K = 12.19;
  EXPECT_FALSE(find(check_smc_gains(s), "master", "smc_bound_3.48").holds);
}

// Super-twisting, C = 2, zeta_min = 0.8: k2 > C / zeta_min = 2.5; with k2 = 5, zeta_min k2 = 4 and
// k1 >= sqrt(4 * 2 * (4 + 2) / (4 - 2)) / 0.8 = sqrt(24) / 0.8 = 6.1237244.
TEST(SmcGainChecks, SuperTwistingConditions) {
  SmcSection s = one(SmcLaw::kSuperTwisting, 0.8, 1.25, 1.0, 10.0, 0.0, 2.0);
  s.master->k2 = 5.0;
  s.master->k1 = 7.19;  // Levant 1993: k1^2 >= 4 C (zeta_max k2 + C) / (zeta_min^2 (zeta_min k2 - C))
  auto v = check_smc_gains(s);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_NEAR(find(v, "master", "sta_k2").bound, 2.5, 1e-12);
  EXPECT_TRUE(find(v, "master", "sta_k2").holds);
  EXPECT_NEAR(find(v, "master", "sta_k1").bound, std::sqrt(4 * 2.0 * (1.25 * 5 + 2) / (0.64 * (0.8 * 5 - 2))), 1e-12);
  EXPECT_TRUE(find(v, "master", "sta_k1").holds);
  EXPECT_NE(find(v, "master", "sta_k1").form.find("Levant"), std::string::npos);
  s.master->k1 = 7.17;
  v = check_smc_gains(s);
  EXPECT_TRUE(find(v, "master", "sta_k2").holds);
  EXPECT_FALSE(find(v, "master", "sta_k1").holds);
  EXPECT_LT(find(v, "master", "sta_k1").margin, 0.0);
  s.master->k2 = 2.51;  // just above C / zeta_min
  EXPECT_TRUE(find(check_smc_gains(s), "master", "sta_k2").holds);
  s.master->k2 = 2.49;  // just below: the k1 condition is undefined
  v = check_smc_gains(s);
  EXPECT_FALSE(find(v, "master", "sta_k2").holds);
  EXPECT_NEAR(find(v, "master", "sta_k2").margin, -0.01, 1e-12);
  EXPECT_FALSE(find(v, "master", "sta_k1").holds);
  EXPECT_TRUE(std::isnan(find(v, "master", "sta_k1").bound));
  EXPECT_FALSE(find(v, "master", "sta_k1").note.empty());
}

// Suboptimal (3.58), H0 = C = 1, P1 = 0.8, P2 = 1.25, alpha* = 0.5:
// max(1 / 0.4, 4 / (2.4 - 0.625)) = max(2.5, 2.2535) = 2.5.
TEST(SmcGainChecks, SuboptimalBound358) {
  SmcSection s = one(SmcLaw::kSuboptimal, 0.8, 1.25, 1.0, 10.0, 0.0, 1.0);
  s.master->alpha_star = 0.5;
  s.master->u_max = 2.51;
  auto c = find(check_smc_gains(s), "master", "suboptimal_3.58");
  EXPECT_NEAR(c.bound, 2.5, 1e-12);
  EXPECT_TRUE(c.holds);
  s.master->u_max = 2.49;
  EXPECT_FALSE(find(check_smc_gains(s), "master", "suboptimal_3.58").holds);
  // alpha* >= 3 zeta_min / zeta_max = 0.9375 for zeta in [0.5, 1.6]: undefined, fails with a note
  s = one(SmcLaw::kSuboptimal, 0.5, 1.6, 1.0, 10.0, 0.0, 1.0);
  s.master->alpha_star = 0.99;
  s.master->u_max = 1e6;
  c = find(check_smc_gains(s), "master", "suboptimal_3.58");
  EXPECT_FALSE(c.holds);
  EXPECT_TRUE(std::isnan(c.bound));
  EXPECT_NE(c.note.find("0.9375"), std::string::npos) << c.note;
}

TEST(SmcGainChecks, BothDevicesMasterFirstAndPredictiveNoted) {
  SmcSection s = smc_section_from_json(section(), "t.json");
  const auto v = check_smc_gains(s);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].device, "master");
  EXPECT_EQ(v[1].device, "slave");
  EXPECT_NE(v[0].note.find("predictive (D = 3)"), std::string::npos) << v[0].note;
  EXPECT_TRUE(check_smc_gains(SmcSection{}).empty());
}
