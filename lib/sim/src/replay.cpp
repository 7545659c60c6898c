// Offline replay of the passivity observers, the two-state logic and the momentum observer on a
// logged run (see replay.hpp). Only the driving of the runtime classes lives here.
#include "teletune/sim/replay.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "teletune/control/impedance_scheduler.hpp"
#include "teletune/control/momentum_observer.hpp"
#include "teletune/control/passivity_observer.hpp"
#include "teletune/core/error.hpp"

namespace teletune::sim {

namespace tc = teletune::control;

const char* to_string(TwoStateSource s) noexcept {
  switch (s) {
    case TwoStateSource::kSlaveObserver: return "slave";
    case TwoStateSource::kTotal: return "total";
    case TwoStateSource::kNonConservative: return "nc";
  }
  return "?";
}
bool two_state_source_from_string(const std::string& s, TwoStateSource& out) noexcept {
  for (TwoStateSource v : {TwoStateSource::kSlaveObserver, TwoStateSource::kTotal, TwoStateSource::kNonConservative})
    if (s == to_string(v)) {
      out = v;
      return true;
    }
  return false;
}

const char* to_string(Detector d) noexcept {
  switch (d) {
    case Detector::kTotal: return "total";
    case Detector::kTotalTrend: return "total_trend";
    case Detector::kSlaveObserverTrend: return "slave_observer_trend";
    case Detector::kNonConservative: return "non_conservative";
    case Detector::kNonConservativeTrend: return "non_conservative_trend";
    case Detector::kTwoSidedMaster: return "two_sided_master";
    case Detector::kTwoSidedSlave: return "two_sided_slave";
  }
  return "?";
}
const char* detector_quantity(Detector d) noexcept {
  switch (d) {
    case Detector::kTotal: return "E";
    case Detector::kTotalTrend: return "trend";
    case Detector::kSlaveObserverTrend: return "trend_obs";
    case Detector::kNonConservative: return "E_nc";
    case Detector::kNonConservativeTrend: return "trend_nc";
    case Detector::kTwoSidedMaster: return "W_m";
    case Detector::kTwoSidedSlave: return "W_s";
  }
  return "?";
}

const char* to_string(ReplayStatus s) noexcept {
  switch (s) {
    case ReplayStatus::kOk: return "ok";
    case ReplayStatus::kTooFewSamples: return "too_few_samples";
    case ReplayStatus::kTimeNotIncreasing: return "time_not_increasing";
    case ReplayStatus::kIrregularTime: return "irregular_time";
    case ReplayStatus::kSampleTimeMismatch: return "sample_time_mismatch";
    case ReplayStatus::kNonFinite: return "non_finite";
  }
  return "?";
}

std::string ReplayConfig::validate() const {
  auto fin = [](double x) { return std::isfinite(x); };
  if (!(fin(sample_time) && sample_time >= 0)) return "sample_time must be finite and >= 0 (0: from the time column)";
  if (!(time_tolerance > 0 && time_tolerance < 1)) return "time_tolerance must be in (0, 1)";
  if (!(fin(delay) && delay >= 0)) return "delay must be finite and >= 0";
  if (!fin(kp)) return "kp must be finite";
  if (!(fin(E0) && E0 >= 0)) return "E0 must be finite and >= 0";
  for (auto [v, name] : {std::pair{mbar_m, "mbar_m"}, {kbar_m, "kbar_m"}, {mbar_s, "mbar_s"}, {kbar_s, "kbar_s"}})
    if (!(fin(v) && v >= 0)) return fmt::format("{} must be finite and >= 0", name);
  if (!(fin(trend_tau) && trend_tau > 0)) return "trend_tau must be finite and > 0";
  if (!(fin(energy_threshold) && energy_threshold > 0)) return "energy_threshold must be finite and > 0";
  if (!(recover_fraction >= 0 && recover_fraction <= 1)) return "recover_fraction must be in [0, 1]";
  if (!(fin(dwell) && dwell >= 0)) return "dwell must be finite and >= 0";
  if (!fin(contact_force)) return "contact_force must be finite";
  if (!(fin(contact_release_time) && contact_release_time >= 0)) return "contact_release_time must be finite and >= 0";
  if (!(fin(slave_mass) && slave_mass >= 0)) return "slave_mass must be finite and >= 0 (0: no momentum observer)";
  if (!(fin(slave_damping) && slave_damping >= 0)) return "slave_damping must be finite and >= 0";
  if (!(fin(momentum_gain) && momentum_gain > 0)) return "momentum_gain must be finite and > 0";
  if (two_state) {
    if (source == TwoStateSource::kNonConservative && !non_conservative)
      return "two-state source 'nc' needs the non-conservative observer";
    if (source != TwoStateSource::kNonConservative && !total)
      return fmt::format("two-state source '{}' needs the total observer", to_string(source));
  }
  return {};
}

namespace {

ReplayResult data_error(ReplayStatus s, std::size_t row, std::string column, std::string message) {
  ReplayResult r;
  r.status = s;
  r.bad_row = row;
  r.bad_column = std::move(column);
  r.message = std::move(message);
  return r;
}

// Time base: increasing, every step within tolerance of the median step, T_column the mean step.
std::optional<ReplayResult> check_time(const std::vector<double>& t, const ReplayConfig& cfg, double& T_column) {
  const std::size_t n = t.size();
  for (std::size_t k = 1; k < n; ++k)
    if (!(t[k] > t[k - 1]))
      return data_error(ReplayStatus::kTimeNotIncreasing, k, "t",
                        fmt::format("time does not increase ({} after {})", t[k], t[k - 1]));
  std::vector<double> steps(n - 1);
  for (std::size_t k = 1; k < n; ++k) steps[k - 1] = t[k] - t[k - 1];
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double ref = steps[steps.size() / 2];
  for (std::size_t k = 1; k < n; ++k) {
    const double dt = t[k] - t[k - 1];
    if (std::abs(dt - ref) > cfg.time_tolerance * ref)
      return data_error(ReplayStatus::kIrregularTime, k, "t",
                        fmt::format("irregular sampling: time step {:.6g} s, the median step is {:.6g} s "
                                    "(tolerance {:g} %); the observers need a regular sample time: resample "
                                    "the log first",
                                    dt, ref, 100 * cfg.time_tolerance));
  }
  T_column = (t.back() - t.front()) / static_cast<double>(n - 1);
  if (cfg.sample_time > 0 && std::abs(cfg.sample_time - T_column) > cfg.time_tolerance * T_column)
    return data_error(ReplayStatus::kSampleTimeMismatch, 0, "t",
                      fmt::format("the time column's sample time is {:.6g} s, the given sample time {:.6g} s "
                                  "(tolerance {:g} %)",
                                  T_column, cfg.sample_time, 100 * cfg.time_tolerance));
  return std::nullopt;
}

struct IntervalBuilder {
  Detector d;
  bool on = false;
  ActiveInterval cur;
  void step(std::size_t k, double t, bool active, double value, std::vector<ActiveInterval>& out) {
    if (active && !on) {
      on = true;
      cur = ActiveInterval{};
      cur.detector = d;
      cur.first_row = k;
      cur.start = t;
      cur.min_value = value;
      cur.t_min = t;
    } else if (active && value < cur.min_value) {
      cur.min_value = value;
      cur.t_min = t;
    } else if (!active && on) {
      on = false;
      cur.end_row = k;
      cur.end = t;
      out.push_back(cur);
    }
  }
  void finish(std::size_t n, double t_last, std::vector<ActiveInterval>& out) {
    if (!on) return;
    cur.end_row = n;
    cur.end = t_last;
    cur.open = true;
    out.push_back(cur);
    on = false;
  }
};

}  // namespace

ReplayResult replay(const ReplayLog& log, const ReplayConfig& cfg) {
  if (const std::string why = cfg.validate(); !why.empty()) throw std::invalid_argument("ReplayConfig." + why);
  const std::size_t n = log.t.size();
  const std::array<std::pair<const std::vector<double>*, const char*>, 7> cols = {{{&log.t, "t"},
                                                                                   {&log.x_m, "x_m"},
                                                                                   {&log.v_m, "v_m"},
                                                                                   {&log.f_h, "f_h"},
                                                                                   {&log.x_s, "x_s"},
                                                                                   {&log.v_s, "v_s"},
                                                                                   {&log.f_e, "f_e"}}};
  for (const auto& [c, name] : cols)
    if (c->size() != n)
      throw std::invalid_argument(fmt::format("ReplayLog.{} has {} samples, t has {}", name, c->size(), n));
  if (!log.u_s.empty() && log.u_s.size() != n)
    throw std::invalid_argument(fmt::format("ReplayLog.u_s has {} samples, t has {}", log.u_s.size(), n));
  if (n < 2) return data_error(ReplayStatus::kTooFewSamples, 0, "t", fmt::format("{} samples: at least 2 needed", n));
  for (const auto& [c, name] : cols)
    for (std::size_t k = 0; k < n; ++k)
      if (!std::isfinite((*c)[k])) return data_error(ReplayStatus::kNonFinite, k, name, "non-finite sample");
  for (std::size_t k = 0; k < log.u_s.size(); ++k)
    if (!std::isfinite(log.u_s[k])) return data_error(ReplayStatus::kNonFinite, k, "u_s", "non-finite sample");
  double T_column = 0.0;
  if (auto bad = check_time(log.t, cfg, T_column)) return std::move(*bad);

  ReplayResult r;
  r.rows = n;
  r.T_column = T_column;
  const double T = cfg.sample_time > 0 ? cfg.sample_time : T_column;
  r.T = T;
  // D = ceil(d/T - 1e-9): the sample received at k is the one sent at k - D (lib/sim's rule)
  const double D_real = cfg.delay > 0 ? std::ceil(cfg.delay / T - 1e-9) : 0.0;
  const std::size_t D = D_real >= static_cast<double>(n) ? n : static_cast<std::size_t>(D_real);
  r.delay_samples = D;
  const bool momentum = cfg.slave_mass > 0 && !log.u_s.empty();
  if (momentum && !(cfg.momentum_gain * T < 2.0))
    throw std::invalid_argument(fmt::format("ReplayConfig.momentum_gain {} times the sample time {} s must be < 2",
                                            cfg.momentum_gain, T));

  // --- the runtime observers
  tc::EnergyTrendConfig trend_cfg{T, cfg.trend_tau, cfg.energy_threshold};
  tc::PassivityObserverConfig pc;
  pc.T = T;
  pc.E0 = cfg.E0;
  pc.trapezoidal = cfg.trapezoidal;
  pc.trend = trend_cfg;
  tc::PassivityObserver central(pc), slave_side(pc);
  tc::NonConservativeObserverConfig ncc;
  ncc.T = T;
  ncc.mbar_m = cfg.mbar_m;
  ncc.kbar_m = cfg.kbar_m;
  ncc.mbar_s = cfg.mbar_s;
  ncc.kbar_s = cfg.kbar_s;
  ncc.trend = trend_cfg;
  tc::NonConservativePassivityObserver nc(ncc);
  const tc::TwoSidedObserverConfig tsc{T};
  tc::TwoSidedPassivityObserver ts_master(tsc), ts_slave(tsc);
  tc::TwoStateImpedanceConfig twc;  // profiles H, L do not enter the switching decisions
  twc.E_bar = cfg.energy_threshold;
  twc.recover_fraction = cfg.recover_fraction;
  twc.dwell = cfg.dwell;
  twc.T = T;
  twc.require_contact = cfg.require_contact;
  twc.restore_requires_no_contact = cfg.restore_requires_no_contact;
  tc::TwoStateImpedance two_state(twc);
  // Source "slave" is what runs at the slave site: the runtime ImpedanceScheduler itself (its
  // observer on the delayed master packet, contact detection and two-state law), stepped on the
  // log's signals as the slave controller received them. The other sources are offline what-ifs
  // (centralised observers a slave does not have) with the runtime's two-state law and contact rule.
  std::optional<tc::ImpedanceScheduler> scheduler;
  if (cfg.two_state && cfg.source == TwoStateSource::kSlaveObserver) {
    tc::ImpedanceSchedulerConfig sc;
    sc.T = T;
    sc.mode = tc::AdaptationMode::kTwoState;
    sc.observer = tc::AdaptationObserver::kSlaveReceived;
    sc.two_state = twc;
    sc.fixed = twc.L;
    sc.trend_tau = cfg.trend_tau;
    sc.contact_force = cfg.contact_force;
    sc.contact_release_time = cfg.contact_release_time;
    sc.master_target = {cfg.mbar_m, 0.0, cfg.kbar_m};
    sc.kp = cfg.kp;
    scheduler.emplace(sc);
  }
  // The scheduler's own observer has the runtime's E0 = 0 and rectangular rule; with those the
  // replay's slave-side series is the scheduler's (one observer, not two identical copies).
  const bool reuse_scheduler_observer = scheduler && cfg.E0 == 0.0 && !cfg.trapezoidal;
  tc::ContactDetector contact_detector(cfg.contact_force, cfg.contact_release_time, T);
  std::optional<tc::MomentumObserver1Dof> mo;
  if (momentum) mo.emplace(tc::MomentumObserver1DofConfig{cfg.momentum_gain, T});

  // Two-sided: each port's incoming energy does not depend on the other port, so a first pass
  // with the same class gives the series the other side receives delayed (also for D = 0).
  std::vector<double> Ein_m, Ein_s;
  if (cfg.two_sided) {
    tc::TwoSidedPassivityObserver m1(tsc), s1(tsc);
    Ein_m.resize(n);
    Ein_s.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      m1.step(log.f_h[k], log.v_m[k], 0.0);
      s1.step(-log.f_e[k], log.v_s[k], 0.0);
      Ein_m[k] = m1.incoming();
      Ein_s[k] = s1.incoming();
    }
  }

  // --- series
  Trace& tr = r.series;
  std::array<bool, kDetectorCount> ran{};
  ran[static_cast<int>(Detector::kTotal)] = ran[static_cast<int>(Detector::kTotalTrend)] =
      ran[static_cast<int>(Detector::kSlaveObserverTrend)] = cfg.total;
  ran[static_cast<int>(Detector::kNonConservative)] = ran[static_cast<int>(Detector::kNonConservativeTrend)] =
      cfg.non_conservative;
  ran[static_cast<int>(Detector::kTwoSidedMaster)] = ran[static_cast<int>(Detector::kTwoSidedSlave)] = cfg.two_sided;
  // column order of the series
  std::vector<std::string> names = {"t"};
  if (cfg.total) names.insert(names.end(), {"E_m", "E_s", "E", "trend", "E_obs", "trend_obs"});
  if (cfg.non_conservative) names.insert(names.end(), {"E_stored", "E_nc", "trend_nc"});
  if (cfg.two_sided) names.insert(names.end(), {"E_in_m", "E_out_m", "E_in_s", "E_out_s", "W_m", "W_s"});
  for (int d = 0; d < kDetectorCount; ++d)
    if (ran[static_cast<std::size_t>(d)]) names.push_back(std::string("active_") + to_string(static_cast<Detector>(d)));
  names.push_back("active");
  if (cfg.two_state) names.insert(names.end(), {"contact", "profile"});
  if (momentum) names.push_back("f_e_hat");
  for (const auto& nm : names) tr.add(nm);
  for (auto& c : tr.columns) c.reserve(n);
  // pointers taken after every add() (the vector of columns no longer grows)
  auto ptr = [&](const std::string& name) -> std::vector<double>* {
    return tr.has(name) ? &tr[name] : nullptr;
  };
  std::vector<double>* c_t = ptr("t");
  std::vector<double>* c_Em = ptr("E_m");
  std::vector<double>* c_Es = ptr("E_s");
  std::vector<double>* c_E = ptr("E");
  std::vector<double>* c_trend = ptr("trend");
  std::vector<double>* c_Eobs = ptr("E_obs");
  std::vector<double>* c_trend_obs = ptr("trend_obs");
  std::vector<double>* c_Estored = ptr("E_stored");
  std::vector<double>* c_Enc = ptr("E_nc");
  std::vector<double>* c_trend_nc = ptr("trend_nc");
  std::vector<double>* c_Ein_m = ptr("E_in_m");
  std::vector<double>* c_Eout_m = ptr("E_out_m");
  std::vector<double>* c_Ein_s = ptr("E_in_s");
  std::vector<double>* c_Eout_s = ptr("E_out_s");
  std::vector<double>* c_Wm = ptr("W_m");
  std::vector<double>* c_Ws = ptr("W_s");
  std::vector<double>* c_active = ptr("active");
  std::vector<double>* c_contact = ptr("contact");
  std::vector<double>* c_profile = ptr("profile");
  std::vector<double>* c_fe_hat = ptr("f_e_hat");
  std::array<std::vector<double>*, kDetectorCount> c_flag{};
  for (int d = 0; d < kDetectorCount; ++d)
    c_flag[static_cast<std::size_t>(d)] = ptr(std::string("active_") + to_string(static_cast<Detector>(d)));

  std::array<IntervalBuilder, kDetectorCount> ib{};
  r.detectors.resize(kDetectorCount);
  for (int d = 0; d < kDetectorCount; ++d) {
    ib[static_cast<std::size_t>(d)].d = static_cast<Detector>(d);
    r.detectors[static_cast<std::size_t>(d)].detector = static_cast<Detector>(d);
    r.detectors[static_cast<std::size_t>(d)].ran = ran[static_cast<std::size_t>(d)];
  }

  MomentumSummary& ms = r.momentum;
  double fe_filtered = 0.0, fe_prev = 0.0;
  double sum_e2 = 0.0, sum_ef2 = 0.0, sum_fe2 = 0.0;
  if (momentum) {
    ms.ran = true;
    ms.settle_time = 5.0 / cfg.momentum_gain;
  }

  for (std::size_t k = 0; k < n; ++k) {
    if ((k & 0xFFF) == 0xFFF) check_interrupted();
    const double t = log.t[k];
    const bool arrived = k >= D;  // a packet from k - D has been received
    const std::size_t j = arrived ? k - D : 0;
    std::array<bool, kDetectorCount> act{};
    std::array<double, kDetectorCount> val{};
    // Source "slave": the scheduler is what runs at the slave site; it is stepped first so that
    // the slave-side observer's series can be read from it instead of a second copy.
    bool contact = false;
    tc::ImpedanceState before{}, after{};
    double trend = 0.0;
    if (scheduler) {
      before = scheduler->state();
      scheduler->step(tc::SlaveSignals{log.x_s[k], log.v_s[k], log.x_m[j], log.v_m[j], arrived ? log.f_h[j] : 0.0,
                                       log.f_e[k], 0.0});
      contact = scheduler->in_contact();
      trend = scheduler->trend();
      after = scheduler->state();
    }
    if (cfg.total) {
      central.step(log.f_h[k], log.v_m[k], log.f_e[k], log.v_s[k]);
      const tc::PassivityObserver* obs = &slave_side;
      if (reuse_scheduler_observer)
        obs = &scheduler->slave_observer();
      else
        slave_side.step(arrived ? log.f_h[j] : 0.0, log.v_m[j], log.f_e[k], log.v_s[k]);
      c_Em->push_back(central.energy_master());
      c_Es->push_back(central.energy_slave());
      c_E->push_back(central.energy());
      c_trend->push_back(central.trend());
      c_Eobs->push_back(obs->energy());
      c_trend_obs->push_back(obs->trend());
      act[0] = central.violated();
      val[0] = central.energy();
      act[1] = central.trend_active();
      val[1] = central.trend();
      act[2] = obs->trend_active();
      val[2] = obs->trend();
    }
    if (cfg.non_conservative) {
      tc::NonConservativeSample s;
      s.f_h = log.f_h[k];
      s.xd_m = log.v_m[k];
      s.x_m = log.x_m[k];
      s.f_e = log.f_e[k];
      s.xd_s = log.v_s[k];
      s.xt_s = log.x_s[k] - cfg.kp * log.x_m[j];
      s.xtd_s = log.v_s[k] - cfg.kp * log.v_m[j];
      nc.step(s);
      c_Estored->push_back(nc.energy_stored());
      c_Enc->push_back(nc.energy_nc());
      c_trend_nc->push_back(nc.trend());
      act[3] = nc.violated();
      val[3] = nc.energy_nc();
      act[4] = nc.trend_active();
      val[4] = nc.trend();
    }
    if (cfg.two_sided) {
      ts_master.step(log.f_h[k], log.v_m[k], arrived ? Ein_s[j] : 0.0);
      ts_slave.step(-log.f_e[k], log.v_s[k], arrived ? Ein_m[j] : 0.0);
      c_Ein_m->push_back(ts_master.incoming());
      c_Eout_m->push_back(ts_master.outgoing());
      c_Ein_s->push_back(ts_slave.incoming());
      c_Eout_s->push_back(ts_slave.outgoing());
      c_Wm->push_back(ts_master.observed());
      c_Ws->push_back(ts_slave.observed());
      act[5] = ts_master.violated();
      val[5] = ts_master.observed();
      act[6] = ts_slave.violated();
      val[6] = ts_slave.observed();
    }
    c_t->push_back(t);
    bool any_absolute = false;
    for (int d = 0; d < kDetectorCount; ++d) {
      const auto ud = static_cast<std::size_t>(d);
      if (!ran[ud]) continue;
      c_flag[ud]->push_back(act[ud] ? 1.0 : 0.0);
      ib[ud].step(k, t, act[ud], val[ud], r.intervals);
      DetectorSummary& ds = r.detectors[ud];
      if (k == 0 || val[ud] < ds.min_value) {
        ds.min_value = val[ud];
        ds.t_min = t;
      }
      if (act[ud]) {
        ++ds.active_samples;
        if (!std::isfinite(ds.first_active)) ds.first_active = t;
      }
      const auto det = static_cast<Detector>(d);
      if (det == Detector::kTotal || (!cfg.total && (det == Detector::kNonConservative ||
                                                     det == Detector::kTwoSidedMaster || det == Detector::kTwoSidedSlave)))
        any_absolute = any_absolute || act[ud];
    }
    c_active->push_back(any_absolute ? 1.0 : 0.0);
    r.network_active = r.network_active || any_absolute;

    if (cfg.two_state) {
      if (!scheduler) {
        contact = contact_detector.step(log.f_e[k]);
        trend = cfg.source == TwoStateSource::kTotal ? central.trend() : nc.trend();
        before = two_state.state();
        two_state.step(trend, contact);
        after = two_state.state();
      }
      if (after != before) r.switches.push_back({k, t, before, after, trend, contact});
      const bool L = after == tc::ImpedanceState::kL;
      if (L) r.time_in_L += T;
      c_contact->push_back(contact ? 1.0 : 0.0);
      c_profile->push_back(L ? 1.0 : 0.0);
    }

    if (mo) {
      mo->step(cfg.slave_mass, 0.0, log.v_s[k], log.u_s[k], 0.0, cfg.slave_damping * log.v_s[k]);
      const double fe_hat = -mo->residual();  // residual estimates tau_ext = -f_e (2.7)
      c_fe_hat->push_back(fe_hat);
      if (k > 0) fe_filtered += cfg.momentum_gain * T * (fe_prev - fe_filtered);
      fe_prev = log.f_e[k];
      if (t - log.t.front() >= ms.settle_time) {
        const double e = fe_hat - log.f_e[k], ef = fe_hat - fe_filtered;
        sum_e2 += e * e;
        sum_ef2 += ef * ef;
        sum_fe2 += log.f_e[k] * log.f_e[k];
        ms.max_abs_error = std::max(ms.max_abs_error, std::abs(e));
        ++ms.samples;
      }
    }
  }
  for (auto& b : ib) b.finish(n, log.t.back(), r.intervals);
  std::stable_sort(r.intervals.begin(), r.intervals.end(),
                   [](const ActiveInterval& a, const ActiveInterval& b) { return a.first_row < b.first_row; });
  for (auto& ds : r.detectors) {
    ds.active_time = static_cast<double>(ds.active_samples) * T;
    for (const auto& iv : r.intervals) ds.intervals += iv.detector == ds.detector ? 1u : 0u;
  }
  if (ms.ran && ms.samples > 0) {
    const double m = static_cast<double>(ms.samples);
    ms.rms_error = std::sqrt(sum_e2 / m);
    ms.rms_error_filtered = std::sqrt(sum_ef2 / m);
    ms.rms_fe = std::sqrt(sum_fe2 / m);
  }
  return r;
}

}  // namespace teletune::sim
