#include "controllers.hpp"

#include <stdexcept>

namespace teletune::sim::detail {
namespace {

namespace tc = teletune::control;

tc::SurfaceOptions surface_options(const ControllerSpec& s, double T) {
  tc::SurfaceOptions o;
  o.dt = T;
  o.integral_sliding = s.integral_sliding;
  o.integral_limit = s.integral_limit;
  return o;
}

template <class Law>
typename Law::Config law_config(const LawParams& p);
template <>
tc::FirstOrderSwitchingConfig law_config<tc::FirstOrderSwitching>(const LawParams& p) {
  return {p.K, p.switching, p.phi};
}
template <>
tc::SuperTwistingConfig law_config<tc::SuperTwisting>(const LawParams& p) {
  return {p.k1, p.k2};
}
template <>
tc::SuboptimalConfig law_config<tc::Suboptimal>(const LawParams& p) {
  return {p.u_max, p.alpha_star, p.diff_order, p.diff_lipschitz};
}

// Sliding controllers (plain and predictive) of smc.hpp / predictive_smc.hpp.
template <class Device, class Ctl>
class SlidingAdapter final : public DeviceController<Device> {
 public:
  using Config = typename Ctl::Config;
  explicit SlidingAdapter(const Config& c) { ctl_.emplace(c); }
  void step(const typename Device::Signals& s) noexcept override {
    ctl_->step(s);
    this->f = ctl_->force();
    this->v = ctl_->v();
    this->sigma = ctl_->surface().Sigma();
  }
  // A profile switch (the runtime ImpedanceScheduler) retargets the running controller in place
  // with its bumpless set_target (surface state, integral and the predictor's delay line kept),
  // as the deployed controller does.
  void retarget(const tc::ImpedanceTarget& t) override {
    if (!ctl_->set_target(t)) throw std::invalid_argument("invalid impedance target for the sliding controller");
  }

 private:
  std::optional<Ctl> ctl_;
};

// Inverse dynamics + impedance (impedance.hpp); sigma of a diagnostic surface (no ISMC).
template <class Device>
class ImpedanceAdapter final : public DeviceController<Device> {
 public:
  using Ctl = std::conditional_t<std::is_same_v<Device, tc::MasterDevice>, tc::MasterImpedanceController,
                                 tc::SlaveImpedanceController>;
  ImpedanceAdapter(const typename Device::Params& p, double T) : p_(p), T_(T) { build(); }
  void step(const typename Device::Signals& s) noexcept override {
    ctl_->step(s);
    this->f = ctl_->force();
    const tc::ErrorSample m = Device::map(p_, s);
    surface_->update(m.e, m.ed, m.u_ext);
    this->v = m.veq;
    this->sigma = surface_->sigma();
  }
  void retarget(const tc::ImpedanceTarget& t) override {
    if (t.mbar == p_.target.mbar && t.bbar == p_.target.bbar && t.kbar == p_.target.kbar) return;
    p_.target = t;
    ctl_.emplace(p_);  // stateless controller: nothing is lost
  }

 private:
  void build() {
    ctl_.emplace(p_);
    tc::SurfaceOptions o;
    o.dt = T_;
    o.integral_sliding = false;
    surface_.emplace(p_.target, o, "impedance");
  }
  typename Device::Params p_;
  double T_;
  std::optional<Ctl> ctl_;
  std::optional<tc::SlidingSurface> surface_;
};

// Sliding-mode MPC with the device's inverse dynamics: the runtime SmpcController of smpc.hpp,
// retargeted in place (bumpless Smpc::set_target) on a profile switch.
template <class Device>
class SmpcAdapter final : public DeviceController<Device> {
 public:
  SmpcAdapter(const typename Device::Params& p, const ControllerSpec& s, double T) : ctl_(config(p, s, T)) {}
  void step(const typename Device::Signals& sig) noexcept override {
    ctl_.step(sig);
    this->v = ctl_.v();
    this->sigma = ctl_.Sigma();
    this->f = ctl_.force();
  }
  void retarget(const tc::ImpedanceTarget& t) override {
    if (!ctl_.set_target(t)) throw std::invalid_argument("invalid impedance target for the SMPC controller");
  }

 private:
  static tc::SmpcControllerConfig<Device> config(const typename Device::Params& p, const ControllerSpec& s,
                                                 double T) {
    tc::SmpcControllerConfig<Device> c;
    c.device = p;
    c.smpc.K = s.law.K;
    c.smpc.switching = s.law.switching;
    c.smpc.phi = s.law.phi;
    c.smpc.T = T;
    c.smpc.v_low = s.law.v_low;
    c.smpc.v_high = s.law.v_high;
    c.smpc.adaptive_reaching = s.law.adaptive_reaching;
    c.smpc.box_includes_smc = s.law.box_includes_smc;
    return c;
  }
  tc::SmpcController<Device> ctl_;
};

// The runtime factory's controller of a tuning file (tuning_file::DeviceSmc), as a robot runs it.
template <class Device>
class RuntimeAdapter final : public DeviceController<Device> {
 public:
  RuntimeAdapter(tuning_file::DeviceSmc<Device> smc, std::optional<tc::LevantDifferentiator> velocity)
      : smc_(std::move(smc)), velocity_(std::move(velocity)) {}
  double measure_velocity(double x, double xd) noexcept override {
    if (!velocity_) return xd;
    velocity_->step(x);
    return velocity_->estimate(1);
  }
  void step(const typename Device::Signals& s) noexcept override {
    smc_.step(s);
    this->f = smc_.force();
    this->v = smc_.v();
    this->sigma = smc_.Sigma();
  }
  void retarget(const tc::ImpedanceTarget& t) override {
    if (!smc_.set_target(t)) throw std::invalid_argument("invalid impedance target for the tuning file's controller");
  }

 private:
  tuning_file::DeviceSmc<Device> smc_;
  std::optional<tc::LevantDifferentiator> velocity_;
};

constexpr int kPredictiveCapacity = 16;

template <class Device, class Law>
ControllerPtr<Device> make_sliding(const ControllerSpec& spec, const typename Device::Params& params, double T) {
  tc::SlidingConfig<Device, Law> c;
  c.device = params;
  c.surface = surface_options(spec, T);
  c.law = law_config<Law>(spec.law);
  return std::make_unique<SlidingAdapter<Device, tc::SlidingController<Device, Law>>>(c);
}

}  // namespace

template <class Device>
ControllerPtr<Device> make_controller(const ControllerSpec& spec, const typename Device::Params& params,
                                      double T) {
  using Params = typename Device::Params;
  switch (spec.kind) {
    case ControllerKind::kImpedance:
      return std::make_unique<ImpedanceAdapter<Device>>(Params(params), T);
    case ControllerKind::kSmc:
      return make_sliding<Device, tc::FirstOrderSwitching>(spec, params, T);
    case ControllerKind::kSta:
      return make_sliding<Device, tc::SuperTwisting>(spec, params, T);
    case ControllerKind::kSuboptimal:
      return make_sliding<Device, tc::Suboptimal>(spec, params, T);
    case ControllerKind::kPredictiveSmc: {
      tc::PredictiveSlidingConfig<Device, tc::FirstOrderSwitching> c;
      c.base.device = params;
      c.base.surface = surface_options(spec, T);
      c.base.law = law_config<tc::FirstOrderSwitching>(spec.law);
      c.delay_steps = spec.law.delay_steps;
      return std::make_unique<
          SlidingAdapter<Device, tc::PredictiveSlidingController<Device, tc::FirstOrderSwitching, kPredictiveCapacity>>>(c);
    }
    case ControllerKind::kSmpc:
      return std::make_unique<SmpcAdapter<Device>>(params, spec, T);
  }
  throw std::invalid_argument("unknown controller kind");
}

template <class Device>
ControllerPtr<Device> make_runtime_controller(tuning_file::DeviceSmc<Device> smc,
                                              std::optional<control::LevantDifferentiator> velocity) {
  return std::make_unique<RuntimeAdapter<Device>>(std::move(smc), std::move(velocity));
}
template ControllerPtr<tc::MasterDevice> make_runtime_controller<tc::MasterDevice>(
    tuning_file::DeviceSmc<tc::MasterDevice>, std::optional<control::LevantDifferentiator>);
template ControllerPtr<tc::SlaveDevice> make_runtime_controller<tc::SlaveDevice>(
    tuning_file::DeviceSmc<tc::SlaveDevice>, std::optional<control::LevantDifferentiator>);

template ControllerPtr<tc::MasterDevice> make_controller<tc::MasterDevice>(const ControllerSpec&,
                                                                            const tc::MasterDevice::Params&, double);
template ControllerPtr<tc::SlaveDevice> make_controller<tc::SlaveDevice>(const ControllerSpec&,
                                                                          const tc::SlaveDevice::Params&, double);

}  // namespace teletune::sim::detail
