#include "teletune/control_io/factory.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::tuning_file {
namespace {

template <class Device, class Law, class Variant>
Variant build_variant(const SmcDevice& d, const typename Device::Params& p, double dt,
                      const typename Law::Config& law) {
  const control::SurfaceOptions so{dt, d.ismc, d.integral_limit};
  const control::SlidingConfig<Device, Law> base{p, so, law};
  if (d.predictive_delay) {
    const control::PredictiveSlidingConfig<Device, Law> pc{base, *d.predictive_delay};
    return Variant(std::in_place_type<control::PredictiveSlidingController<Device, Law, kMaxPredictiveDelay>>, pc);
  }
  return Variant(std::in_place_type<control::SlidingController<Device, Law>>, base);
}

control::Switching switching_kind(SmcLaw law) {
  switch (law) {
    case SmcLaw::kSaturation: return control::Switching::kSaturation;
    case SmcLaw::kSigmoid: return control::Switching::kSigmoid;
    default: return control::Switching::kSign;
  }
}

control::EnergyTrendConfig trend_config(const Tuning& t, const FactoryOptions& opt) {
  control::EnergyTrendConfig c;
  c.T = t.sample_time;
  c.tau = opt.energy_trend_tau;
  c.threshold = t.switching.energy_threshold;
  return c;
}

[[noreturn]] void rethrow_as_input(const std::string& file, const std::string& path, const std::exception& e) {
  InputLocation loc(file);
  loc.json_path = path;
  throw InputError(loc, fmt::format("rejected by the controller: {}", e.what()));
}

}  // namespace

template <class Device>
typename DeviceSmc<Device>::Variant DeviceSmc<Device>::make(const SmcDevice& d, const typename Device::Params& p,
                                                            double dt) {
  switch (d.law) {
    case SmcLaw::kSign:
    case SmcLaw::kSaturation:
    case SmcLaw::kSigmoid: {
      control::FirstOrderSwitchingConfig law;
      law.K = d.K;
      law.kind = switching_kind(d.law);
      law.phi = d.phi;
      return build_variant<Device, control::FirstOrderSwitching, Variant>(d, p, dt, law);
    }
    case SmcLaw::kSuperTwisting: {
      control::SuperTwistingConfig law;
      law.k1 = d.k1;
      law.k2 = d.k2;
      return build_variant<Device, control::SuperTwisting, Variant>(d, p, dt, law);
    }
    case SmcLaw::kSuboptimal: {
      control::SuboptimalConfig law;
      law.u_max = d.u_max;
      law.alpha_star = d.alpha_star;
      law.diff_order = d.diff_order;
      law.diff_lipschitz = d.diff_lipschitz;
      return build_variant<Device, control::Suboptimal, Variant>(d, p, dt, law);
    }
  }
  throw std::invalid_argument("unknown SMC law");
}

template <class Device>
DeviceSmc<Device>::DeviceSmc(const SmcDevice& cfg, const typename Device::Params& device, double dt)
    : law_(cfg.law), c_(make(cfg, device, dt)) {}

template class DeviceSmc<control::MasterDevice>;
template class DeviceSmc<control::SlaveDevice>;

control::MasterImpedanceConfig master_device_params(const Tuning& t, const SmcDevice& d) {
  control::MasterImpedanceConfig c;
  c.estimate = d.estimate;
  c.target = {t.master.mm, t.master.bm, t.master.km};
  c.kf = t.kf;
  return c;
}

control::SlaveImpedanceConfig slave_device_params(const Tuning& t, const SmcDevice& d, SlaveProfileChoice p) {
  const SlaveProfile& s = p == SlaveProfileChoice::kH ? t.H : t.L;
  control::SlaveImpedanceConfig c;
  c.estimate = d.estimate;
  c.target = {s.ms, s.bs, s.ks};
  c.master_target = {t.master.mm, t.master.bm, t.master.km};
  c.kp = t.kp;
  c.kf = t.kf;
  return c;
}

Controllers build_controllers(const Tuning& t, const std::string& file, const FactoryOptions& opt) {
  if (!(opt.energy_trend_tau > 0.0) || !std::isfinite(opt.energy_trend_tau))
    throw std::invalid_argument("FactoryOptions.energy_trend_tau must be finite and > 0");
  if (!std::isfinite(opt.contact_force))
    throw std::invalid_argument("FactoryOptions.contact_force must be finite");
  if (!(opt.contact_release_time >= 0.0) || !std::isfinite(opt.contact_release_time))
    throw std::invalid_argument("FactoryOptions.contact_release_time must be finite and >= 0");
  Controllers c;
  c.smc = smc_section(t, file);
  c.slave_profile = opt.slave_profile;
  const double T = t.sample_time;
  auto levant = [&](const SmcDifferentiator& d) {
    return control::LevantDifferentiator(control::LevantConfig{d.order, d.lipschitz, T, d.substeps});
  };
  if (c.smc.master) {
    try {
      c.master.emplace(*c.smc.master, master_device_params(t, *c.smc.master), T);
      if (c.smc.master->differentiator) c.master_velocity.emplace(levant(*c.smc.master->differentiator));
    } catch (const std::invalid_argument& e) {
      rethrow_as_input(file, "/smc/master", e);
    }
  }
  if (c.smc.slave) {
    try {
      c.slave.emplace(*c.smc.slave, slave_device_params(t, *c.smc.slave, opt.slave_profile), T);
      if (c.smc.slave->differentiator) c.slave_velocity.emplace(levant(*c.smc.slave->differentiator));
    } catch (const std::invalid_argument& e) {
      rethrow_as_input(file, "/smc/slave", e);
    }
  }
  const SlaveProfile& sp = opt.slave_profile == SlaveProfileChoice::kH ? t.H : t.L;
  try {
    control::PassivityObserverConfig po;
    po.T = T;
    po.trend = trend_config(t, opt);
    c.passivity = control::PassivityObserver(po);
    control::NonConservativeObserverConfig nc;
    nc.T = T;
    nc.mbar_m = t.master.mm;
    nc.kbar_m = t.master.km;
    nc.mbar_s = sp.ms;
    nc.kbar_s = sp.ks;
    nc.trend = trend_config(t, opt);
    c.passivity_nc = control::NonConservativePassivityObserver(nc);
  } catch (const std::invalid_argument& e) {
    rethrow_as_input(file, "/sample_time", e);
  }
  try {
    control::TwoStateImpedanceConfig ts;
    ts.H = t.H.profile();
    ts.L = t.L.profile();
    ts.E_bar = t.switching.energy_threshold;
    ts.recover_fraction = t.switching.recover_fraction;
    ts.dwell = t.switching.dwell;
    ts.T = T;
    c.two_state = control::TwoStateImpedance(ts);
  } catch (const std::invalid_argument& e) {
    rethrow_as_input(file, "/switching", e);
  }
  try {
    control::ContinuousAdaptationConfig ad;
    ad.H = t.H.profile();
    ad.L = t.L.profile();
    ad.E_dead = t.adaptation.e_dead;
    ad.E_span = t.adaptation.e_span;
    ad.tau_to_L = t.adaptation.tau_to_l;
    ad.tau_to_H = t.adaptation.tau_to_h;
    ad.T = T;
    c.adaptation = control::ContinuousImpedanceAdaptation(ad);
  } catch (const std::invalid_argument& e) {
    rethrow_as_input(file, "/adaptation", e);
  }
  try {
    control::ImpedanceSchedulerConfig sc;
    sc.T = T;
    sc.mode = opt.scheduler_mode;
    sc.observer = opt.scheduler_observer;
    sc.two_state = c.two_state.config();
    sc.continuous = c.adaptation.config();
    sc.fixed = sp.profile();
    sc.trend_tau = opt.energy_trend_tau;
    sc.contact_force = opt.contact_force;
    sc.contact_release_time = opt.contact_release_time;
    sc.master_target = {t.master.mm, t.master.bm, t.master.km};
    sc.kp = t.kp;
    c.scheduler.emplace(sc);
  } catch (const std::invalid_argument& e) {
    rethrow_as_input(file, opt.scheduler_mode == control::AdaptationMode::kContinuous ? "/adaptation" : "/switching", e);
  }
  c.friction.reserve(t.friction.size());
  for (std::size_t i = 0; i < t.friction.size(); ++i) {
    const FrictionJoint& f = t.friction[i];
    for (const control::FrictionModel* m : {&f.model, &f.simplified})
      if (const char* bad = control::friction_model_error(*m)) {
        InputLocation loc(file);
        loc.json_path = fmt::format("/friction/joints/{}", i);
        throw InputError(loc, fmt::format("rejected by the feed-forward: {} is not usable", bad));
      }
    const std::string& rm = f.runtime_model;
    const bool simple = rm == "simplified_613", memory = rm == "frictional_memory",
               lugre = rm == "lugre" || rm == "lugre_joint";
    if ((!simple && !memory && !lugre && rm != "static_b4") || memory != (f.memory_time > 0) ||
        lugre != (f.lugre_sigma0 > 0) || !(f.lugre_sigma1 >= 0)) {
      InputLocation loc(file);
      loc.json_path = fmt::format("/friction/joints/{}/runtime_model", i);
      throw InputError(loc, fmt::format("runtime model \"{}\" with a velocity lag of {} s and LuGre sigma0 = {}, sigma1 = {}: "
                                        "frictional_memory and only it needs a lag > 0, lugre and lugre_joint and only "
                                        "they need sigma0 > 0 (and sigma1 >= 0)",
                                        rm, f.memory_time, f.lugre_sigma0, f.lugre_sigma1));
    }
    c.friction.push_back(
        {f.joint, f.model, f.simplified,
         simple  ? control::FrictionCompensator(f.simplified, 0.0, t.sample_time, control::FrictionCurve::kSimplified)
         : lugre ? control::FrictionCompensator::lugre(f.model, f.lugre_sigma0, f.lugre_sigma1, t.sample_time)
                 : control::FrictionCompensator(f.model, f.memory_time, t.sample_time)});
  }
  return c;
}

Controllers load_controllers(const std::string& path, const FactoryOptions& opt) {
  return build_controllers(load_tuning(path), path, opt);
}

}  // namespace teletune::tuning_file
