#include "teletune/control_io/smc_section.hpp"

#include <cmath>

#include <fmt/format.h>

#include "teletune/control/smc.hpp"
#include "teletune/control/suboptimal.hpp"
#include "teletune/control/super_twisting.hpp"
#include "teletune/core/error.hpp"

namespace teletune::tuning_file {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double positive(const JsonView& v, const std::string& key) {
  const double x = v.number(key);
  if (!(x > 0)) v.fail(fmt::format("expected a number > 0, got {}", x), key);
  return x;
}
double nonneg(const JsonView& v, const std::string& key) {
  const double x = v.number(key);
  if (!(x >= 0)) v.fail(fmt::format("expected a number >= 0, got {}", x), key);
  return x;
}
int int_in(const JsonView& v, const std::string& key, int lo, int hi) {
  const int n = v.integer(key);
  if (n < lo || n > hi) v.fail(fmt::format("expected an integer from {} to {}, got {}", lo, hi, n), key);
  return n;
}

void read_gains(const JsonView& g, SmcDevice& d) {
  switch (d.law) {
    case SmcLaw::kSign:
      g.only_keys({"K", "phi"});
      d.K = nonneg(g, "K");
      if (g.has("phi")) d.phi = positive(g, "phi");  // unused by sign, accepted for switching laws
      break;
    case SmcLaw::kSaturation:
    case SmcLaw::kSigmoid:
      g.only_keys({"K", "phi"});
      d.K = nonneg(g, "K");
      d.phi = positive(g, "phi");
      break;
    case SmcLaw::kSuperTwisting:
      g.only_keys({"k1", "k2"});
      d.k1 = nonneg(g, "k1");
      d.k2 = nonneg(g, "k2");
      break;
    case SmcLaw::kSuboptimal:
      g.only_keys({"u_max", "alpha_star", "diff_order", "diff_lipschitz"});
      d.u_max = positive(g, "u_max");
      d.alpha_star = g.number("alpha_star");
      if (!(d.alpha_star > 0 && d.alpha_star < 1))
        g.fail(fmt::format("expected a number in (0, 1), got {}", d.alpha_star), "alpha_star");
      d.diff_order = g.has("diff_order") ? int_in(g, "diff_order", 1, 5) : 1;
      d.diff_lipschitz = g.has("diff_lipschitz") ? nonneg(g, "diff_lipschitz") : 0.0;
      break;
  }
}

SmcDevice read_device(const JsonView& v) {
  v.only_keys({"law", "gains", "estimate", "uncertainty", "ismc", "integral_limit", "predictive",
               "differentiator", "design"});
  SmcDevice d;
  const std::string law = v.string("law");
  const auto l = smc_law_from_string(law);
  if (!l)
    v.fail(fmt::format("expected \"sign\", \"saturation\", \"sigmoid\", \"super_twisting\" or \"suboptimal\", "
                       "got \"{}\"",
                       law),
           "law");
  d.law = *l;
  read_gains(v.at("gains"), d);
  {
    JsonView e = v.at("estimate");
    e.only_keys({"m_hat", "b_hat"});
    d.estimate.m_hat = positive(e, "m_hat");
    d.estimate.b_hat = nonneg(e, "b_hat");
  }
  {
    JsonView u = v.at("uncertainty");
    u.only_keys({"zeta_min", "zeta_max", "eta_max", "veq_max", "mu", "rho_rate_max"});
    SmcUncertainty& q = d.uncertainty;
    q.zeta_min = positive(u, "zeta_min");
    q.zeta_max = u.number("zeta_max");
    if (!(q.zeta_max >= q.zeta_min))
      u.fail(fmt::format("expected zeta_max >= zeta_min = {}, got {}", q.zeta_min, q.zeta_max), "zeta_max");
    q.eta_max = nonneg(u, "eta_max");
    q.veq_max = nonneg(u, "veq_max");
    q.mu = u.has("mu") ? nonneg(u, "mu") : 0.0;
    if (d.law == SmcLaw::kSuperTwisting || d.law == SmcLaw::kSuboptimal)
      q.rho_rate_max = nonneg(u, "rho_rate_max");  // required: the conditions need C
    else
      q.rho_rate_max = u.has("rho_rate_max") ? nonneg(u, "rho_rate_max") : 0.0;
  }
  if (v.has("ismc")) d.ismc = v.boolean("ismc");
  if (v.has("integral_limit") && !v.json()["integral_limit"].is_null())
    d.integral_limit = nonneg(v, "integral_limit");
  if (v.has("predictive")) {
    JsonView p = v.at("predictive");
    p.only_keys({"delay_samples"});
    d.predictive_delay = int_in(p, "delay_samples", 0, kMaxPredictiveDelay);
  }
  if (v.has("differentiator")) {
    JsonView f = v.at("differentiator");
    f.only_keys({"order", "lipschitz", "substeps"});
    SmcDifferentiator df;
    df.order = int_in(f, "order", 1, control::LevantDifferentiator::kMaxOrder);
    df.lipschitz = positive(f, "lipschitz");
    df.substeps = f.has("substeps") ? int_in(f, "substeps", 1, 1000) : 1;
    d.differentiator = df;
  }
  if (v.has("design")) d.design = v.json()["design"];
  return d;
}

Json device_to_json(const SmcDevice& d) {
  Json j;
  j["law"] = to_string(d.law);
  switch (d.law) {
    case SmcLaw::kSign:
      j["gains"] = {{"K", d.K}};
      break;
    case SmcLaw::kSaturation:
    case SmcLaw::kSigmoid:
      j["gains"] = {{"K", d.K}, {"phi", d.phi}};
      break;
    case SmcLaw::kSuperTwisting:
      j["gains"] = {{"k1", d.k1}, {"k2", d.k2}};
      break;
    case SmcLaw::kSuboptimal:
      j["gains"] = {{"u_max", d.u_max},
                    {"alpha_star", d.alpha_star},
                    {"diff_order", d.diff_order},
                    {"diff_lipschitz", d.diff_lipschitz}};
      break;
  }
  j["estimate"] = {{"m_hat", d.estimate.m_hat}, {"b_hat", d.estimate.b_hat}};
  const SmcUncertainty& q = d.uncertainty;
  j["uncertainty"] = {{"zeta_min", q.zeta_min}, {"zeta_max", q.zeta_max}, {"eta_max", q.eta_max},
                      {"veq_max", q.veq_max},   {"mu", q.mu},             {"rho_rate_max", q.rho_rate_max}};
  j["ismc"] = d.ismc;
  j["integral_limit"] = json_number(d.integral_limit);  // +inf -> null (no limit)
  if (d.predictive_delay) j["predictive"] = {{"delay_samples", *d.predictive_delay}};
  if (d.differentiator)
    j["differentiator"] = {{"order", d.differentiator->order},
                           {"lipschitz", d.differentiator->lipschitz},
                           {"substeps", d.differentiator->substeps}};
  if (!d.design.is_null()) j["design"] = d.design;
  return j;
}

SmcGainCheck make_check(const std::string& device, const char* id, std::string form, const char* gain,
                        double value, double bound, bool holds) {
  SmcGainCheck c;
  c.device = device;
  c.id = id;
  c.form = std::move(form);
  c.gain = gain;
  c.value = value;
  c.bound = bound;
  c.margin = std::isfinite(bound) ? value - bound : kNaN;
  c.holds = holds;
  return c;
}

void check_device(const std::string& name, const SmcDevice& d, std::vector<SmcGainCheck>& out) {
  const SmcUncertainty& q = d.uncertainty;
  const std::string pred =
      d.predictive_delay && *d.predictive_delay > 0
          ? fmt::format("predictive (D = {}): checked on the undelayed nominal model; the delay is not covered",
                        *d.predictive_delay)
          : std::string();
  if (is_first_order(d.law)) {
    const double b = control::smc_gain_bound(q.mu, q.eta_max, q.zeta_min, q.zeta_max, q.veq_max);
    SmcGainCheck c = make_check(
        name, "smc_bound_3.48",
        "(3.48) K > [mu + eta_max + max(zeta_max - 1, 1 - zeta_min) veq_max] / zeta_min", "K", d.K, b,
        std::isfinite(b) && d.K > b);
    if (d.law != SmcLaw::kSign) c.note = fmt::format("boundary layer: reaching enforced only for |Sigma| > phi = {}", d.phi);
    if (!pred.empty()) c.note += (c.note.empty() ? "" : "; ") + pred;
    out.push_back(std::move(c));
  } else if (d.law == SmcLaw::kSuperTwisting) {
    // Reuse the library's condition for the verdict; the bounds are for the report.
    const double zm = q.zeta_min, C = q.rho_rate_max;
    const control::StaGainCheck r = control::sta_gain_conditions(d.k1, d.k2, C, zm, q.zeta_max);
    const char* form_tail = "Levant 1993 for Sigma' = zeta u + rho, |rho'| <= C, zeta_min <= zeta <= zeta_max";
    SmcGainCheck c2 = make_check(name, "sta_k2", fmt::format("zeta_min k2 > C ({})", form_tail), "k2", d.k2,
                                 control::sta_k2_bound(C, zm),
                                 r != control::StaGainCheck::kInvalidInput && r != control::StaGainCheck::kK2TooSmall);
    SmcGainCheck c1 = make_check(name, "sta_k1",
                                 fmt::format("(zeta_min k1)^2 >= 4 C (zeta_max k2 + C) / (zeta_min k2 - C) ({})",
                                             form_tail),
                                 "k1", d.k1, control::sta_k1_bound(d.k2, C, zm, q.zeta_max),
                                 r == control::StaGainCheck::kOk);
    if (!c2.holds) c1.note = "undefined while zeta_min k2 > C fails";
    if (!pred.empty()) {
      c2.note += (c2.note.empty() ? "" : "; ") + pred;
      c1.note += (c1.note.empty() ? "" : "; ") + pred;
    }
    out.push_back(std::move(c2));
    out.push_back(std::move(c1));
  } else {
    const double b = control::suboptimal_umax_bound(q.rho_rate_max, q.zeta_min, q.zeta_max, d.alpha_star);
    SmcGainCheck c = make_check(name, "suboptimal_3.58",
                                "(3.58) U_max > max(H0 / (alpha* P1), 4 H0 / (3 P1 - alpha* P2)), H0 = C, "
                                "P1 = zeta_min, P2 = zeta_max",
                                "u_max", d.u_max, b, std::isfinite(b) && d.u_max > b);
    if (!std::isfinite(b))
      c.note = fmt::format("undefined: requires alpha* = {} < 3 zeta_min / zeta_max = {:.6g}", d.alpha_star,
                           3.0 * q.zeta_min / q.zeta_max);
    if (!pred.empty()) c.note += (c.note.empty() ? "" : "; ") + pred;
    out.push_back(std::move(c));
  }
}

}  // namespace

const char* to_string(SmcLaw law) noexcept {
  switch (law) {
    case SmcLaw::kSign: return "sign";
    case SmcLaw::kSaturation: return "saturation";
    case SmcLaw::kSigmoid: return "sigmoid";
    case SmcLaw::kSuperTwisting: return "super_twisting";
    case SmcLaw::kSuboptimal: return "suboptimal";
  }
  return "?";
}

std::optional<SmcLaw> smc_law_from_string(std::string_view name) noexcept {
  for (SmcLaw l : {SmcLaw::kSign, SmcLaw::kSaturation, SmcLaw::kSigmoid, SmcLaw::kSuperTwisting, SmcLaw::kSuboptimal})
    if (name == to_string(l)) return l;
  return std::nullopt;
}

SmcSection smc_section_from_json(const Json& smc, const std::string& file) {
  SmcSection s;
  if (smc.is_null()) return s;
  JsonView v(smc, file, "/smc");
  v.only_keys({"master", "slave", "note"});
  if (v.has("master")) s.master = read_device(v.at("master"));
  if (v.has("slave")) s.slave = read_device(v.at("slave"));
  return s;
}

SmcSection smc_section(const Tuning& t, const std::string& file) { return smc_section_from_json(t.smc, file); }

Json smc_section_to_json(const SmcSection& s) {
  Json j = Json::object();
  if (s.master) j["master"] = device_to_json(*s.master);
  if (s.slave) j["slave"] = device_to_json(*s.slave);
  return j;
}

std::vector<SmcGainCheck> check_smc_gains(const SmcSection& s) {
  std::vector<SmcGainCheck> out;
  if (s.master) check_device("master", *s.master, out);
  if (s.slave) check_device("slave", *s.slave, out);
  return out;
}

}  // namespace teletune::tuning_file
