// teletune tune | check-config: stable-band tuning under delay, profiles, and the tuning file.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "commands.hpp"
#include "system_options.hpp"
#include "teletune/control_io/smc_section.hpp"
#include "teletune/control_io/stability_check.hpp"
#include "teletune/control_io/tuning.hpp"
#include "teletune/control_io/tuning_file.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/grid.hpp"
#include "teletune/tuning/profiles.hpp"
#include "teletune/tuning/tuner.hpp"

namespace teletune::cli {
namespace {

using namespace tuning;

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string("none"); }

Json band_json(const network::StabilityBand& b) {
  return Json{{"w1", json_number(b.w1)},
              {"w2", json_number(b.w2)},
              {"w2_envelope", json_number(b.w2_envelope)},
              {"band", network::to_string(b.band)},
              {"ks_bound", json_number(b.ks_bound)},
              {"early_crossing", b.early_crossing}};
}

struct TuneCmd {
  TuneOptions o;
  std::string objective = "robust", method = "constrained", fidelity = "delayed";
  std::string out_file, delays, format, band = "0.1:10";
  ProfileOptions po;
  double scale = std::numeric_limits<double>::quiet_NaN();
  double sample_time = 0.004;
  tuning_file::SwitchingParams sw;
  tuning_file::AdaptationParams ad;
  int threads = 0;
  bool json = false, quiet = false;

  void resolve() {
    if (objective == "robust") o.objective = Objective::kRobust;
    else if (objective == "envelope") o.objective = Objective::kEnvelope;
    else if (objective == "actual") o.objective = Objective::kActual;
    else throw UsageError(fmt::format("--objective must be robust, envelope or actual, got '{}'", objective));
    if (fidelity == "delayed") po.fidelity = FidelityModel::kDelayed;
    else if (fidelity == "delay-free") po.fidelity = FidelityModel::kDelayFree;
    else throw UsageError(fmt::format("--fidelity must be delayed or delay-free, got '{}'", fidelity));
    if (method == "constrained") o.method = Method::kConstrained;
    else if (method == "substitute") o.method = Method::kSubstitute;
    else throw UsageError(fmt::format("--method must be constrained or substitute, got '{}'", method));
    if (auto c = band.find(':'); c == std::string::npos ||
                                 std::sscanf(band.c_str(), "%lf:%lf", &po.wlo, &po.whi) != 2)
      throw UsageError(fmt::format("--band '{}': expected WLO:WHI in rad/s", band));
    if (!std::isnan(scale)) po.scale = scale;
    if (!(sample_time > 0 && sample_time <= 1)) throw UsageError("--sample-time must be in (0, 1] s");
    // The loader refuses a file whose L is not stable at d + T: the robust design holds there.
    o.gate_delay = sample_time;
    if (!(sw.energy_threshold > 0)) throw UsageError("--switch-energy must be > 0 J");
    if (!(sw.recover_fraction >= 0 && sw.recover_fraction <= 1)) throw UsageError("--switch-recover must be in [0, 1]");
    if (!(sw.dwell >= 0)) throw UsageError("--switch-dwell must be >= 0 s");
    if (!(ad.e_dead >= 0) || !(ad.e_span > 0) || !(ad.tau_to_l > 0) || !(ad.tau_to_h > 0))
      throw UsageError("--adapt-dead must be >= 0 J; --adapt-span, --adapt-tau-l, --adapt-tau-h must be > 0");
    if (std::string e = o.validate(); !e.empty()) throw UsageError(e);
    if (std::string e = po.validate(); !e.empty()) throw UsageError(e);
  }

  int run() {
    resolve();
    if (o.km == 0 && !quiet)
      std::cerr << "teletune tune: warning: km = 0 leaves the master without a return spring: under a steady "
                   "operator force it drifts at f_h / bm (teletune simulate reports 'drifted', not unstable); give "
                   "--km > 0 for a master that returns to its rest position\n";
    if (!delays.empty()) return run_delays();
    TuneResult r = tune(o);
    ProfilesResult pr = make_profiles(r.params, po);
    // H missing its fidelity target is a warning (H is still the best within the limits), not exit 4.
    const bool ok = r.stable_from_zero;
    if (!pr.target_met) warn_fidelity(pr);
    if (json) {
      std::cout << result_json(r, pr).dump(2) << "\n";
    } else {
      print_human(r, pr);
    }
    if (!out_file.empty()) {
      if (!ok) {
        std::cerr << "teletune tune: not writing " << out_file << " (negative verdict, see above)\n";
      } else {
        tuning_file::Tuning t;
        t.sample_time = sample_time;
        t.design_delay = o.d;
        t.kp = o.kp;
        t.kf = o.kf;
        t.master = {o.mm, r.params.bm, o.km};
        t.L = {r.params.ms, r.params.bs, r.params.ks, 1.0};
        t.H = {pr.H.ms, pr.H.bs, pr.H.ks, pr.scale};
        t.switching = sw;
        t.adaptation = ad;
        t.provenance = tuning_file::make_provenance(command_line(), {});
        Json doc = tuning_file::tuning_to_json(t);
        Json res = result_json(r, pr);
        doc["optimisation"] = res["optimisation"];
        doc["analysis"] = res["analysis"];
        write_file_atomically(out_file, doc.dump(2) + "\n");
        if (!quiet) std::cerr << "teletune tune: wrote " << out_file << "\n";
      }
    }
    if (!r.stable_from_zero) return static_cast<int>(ExitCode::kNegativeVerdict);
    return 0;
  }

  void warn_fidelity(const ProfilesResult& pr) const {
    if (pr.user_scale)
      std::cerr << fmt::format("teletune tune: WARNING: profile H = L x {:.6g} (--scale) misses the force-fidelity "
                               "target: |Kt/kf| deviates by {:.3g} dB > {} dB over [{}, {}] rad/s\n",
                               pr.scale, pr.metrics_H.kt_deviation_db, po.tolerance_db, po.wlo, po.whi);
    else
      std::cerr << fmt::format(
          "teletune tune: WARNING: the force-fidelity target ({} dB over [{}, {}] rad/s) is OUT OF REACH within the "
          "limits: it needs S = {} but {} allows S <= {:.6g}. Profile H is the best within the limits, S = {:.6g}, "
          "with |Kt/kf| deviating by {:.3g} dB (JSON profiles.H.target_met = false).\n",
          po.tolerance_db, po.wlo, po.whi, num(pr.scale_required), pr.limited_by, pr.scale_cap, pr.scale,
          pr.metrics_H.kt_deviation_db);
  }

  Json result_json(const TuneResult& r, const ProfilesResult& pr) const {
    Json j;
    j["bm"] = r.params.bm;
    j["bs"] = r.params.bs;
    j["ks"] = r.params.ks;
    j["ms"] = r.params.ms;
    j["mm"] = o.mm;
    j["km"] = o.km;
    // w2: the end of the actual band at the optimum (the curve's first crossing, as `stability`
    // reports); w2_envelope: the envelope's (4.22); w2_objective: the optimised objective's value
    // (what "w2" held before issue 16: the envelope root for envelope and robust).
    j["w2"] = json_number(r.check.w2);
    j["w2_envelope"] = json_number(r.w2_envelope);
    j["w2_objective"] = r.w2;
    json_echo(j,
              {{"kp", o.kp}, {"kf", o.kf}, {"delay", o.d}, {"mm", o.mm}, {"km", o.km}, {"bm_max", o.bm_max},
               {"ms_min", o.ms_min}, {"bs_max", o.bs_max}, {"ks_margin", o.ks_margin},
               {"objective", to_string(o.objective)}, {"method", to_string(o.method)},
               {"margin", o.objective == Objective::kRobust ? Json(o.margin) : Json(nullptr)},
               {"alpha", o.method == Method::kSubstitute ? Json(o.alpha) : Json(nullptr)}, {"seed", o.seed},
               {"band", {po.wlo, po.whi}}, {"tolerance_db", po.tolerance_db}, {"fidelity", to_string(po.fidelity)},
               {"be", po.env.be}, {"ke", po.env.ke}, {"sample_time", sample_time}},
              {{"w2", "rad/s"}, {"w2_envelope", "rad/s"}, {"w2_objective", "rad/s"}, {"ks_bound", "N/m"},
               {"bm_max", "N s/m"}, {"ms_min", "kg"}, {"bs_max", "N s/m"}, {"band", "rad/s"}, {"tolerance_db", "dB"},
               {"be", "N s/m"}, {"ke", "N/m"}, {"sample_time", "s"}, {"seconds", "s"}},
              true);
    j["ks_bound"] = json_number(r.ks_bound);
    j["verdict"] = {{"absolutely_stable_from_zero", r.stable_from_zero}, {"message", r.verdict},
                    {"actual", band_json(r.check)},
                    {"stable_after_rounding_to_6_digits", r.stable_after_rounding}};
    if (o.objective == Objective::kRobust)
      j["verdict"]["margin"] = {{"gain_margin", o.margin}, {"w2", json_number(r.margin_w2)},
                                {"actual", band_json(r.check_margin)},
                                {"note", "kp kf raised by the margin: absolutely stable on [0, w2] (envelope root of "
                                         "the raised problem, actual curve positive up to it)"}};
    Json runs = Json::array();
    for (const auto& x : r.runs)
      runs.push_back({{"optimiser", x.name}, {"w2", json_number(x.w2)}, {"evaluations", x.evaluations},
                      {"status", x.status}});
    j["optimisation"] = {{"objective", to_string(o.objective)}, {"method", to_string(o.method)},
                         {"margin", o.objective == Objective::kRobust ? Json(o.margin) : Json(nullptr)},
                         {"curve_constraint_active", r.curve_constraint_active},
                         {"alpha", o.method == Method::kSubstitute ? Json(o.alpha) : Json(nullptr)},
                         {"ks_margin", o.ks_margin},
                         {"bounds", {{"bm_max", o.bm_max}, {"ms_min", o.ms_min}, {"bs_max", o.bs_max}}},
                         {"active_constraints", r.active}, {"constraint_slack", r.constraint_slack},
                         {"optimisers", runs}, {"evaluations", r.evaluations}, {"seconds", r.seconds},
                         {"seed", o.seed}};
    auto prof = [&](const ProfileMetrics& m, const network::PffParams& p, double s) {
      return Json{{"ms", p.ms}, {"bs", p.bs}, {"ks", p.ks}, {"scale", s},
                  {"zt_deviation_db", m.zt_deviation_db}, {"kt_deviation_db", m.kt_deviation_db},
                  {"z_width", m.z_width}, {"stability", band_json(m.band)}};
    };
    j["profiles"] = {{"L", prof(pr.metrics_L, pr.L, 1.0)}, {"H", prof(pr.metrics_H, pr.H, pr.scale)}};
    j["profiles"]["H"]["target_met"] = pr.target_met;
    j["profiles"]["H"]["scale_required"] = json_number(pr.scale_required);
    j["profiles"]["H"]["scale_cap"] = pr.scale_cap;
    j["profiles"]["H"]["limited_by"] = pr.limited_by;
    j["profiles"]["H"]["scale_from_user"] = pr.user_scale;
    j["profiles"]["H"]["kt_worst_w"] = pr.metrics_H.kt_worst_w;
    j["analysis"] = {{"transparency_band", {po.wlo, po.whi}}, {"tolerance_db", po.tolerance_db},
                     {"fidelity_model", to_string(po.fidelity)},
                     {"fidelity_target", "|20 log10 |Kt/kf|| <= tolerance_db over the band (4.31)"},
                     {"environment", {{"be", po.env.be}, {"ke", po.env.ke}}},
                     {"L", j["profiles"]["L"]}, {"H", j["profiles"]["H"]},
                     {"note", po.fidelity == FidelityModel::kDelayed
                                  ? "Kt (4.31) with e^{-sd} at the design delay; Zt and Z-width without delay (4.3); "
                                    "stability at the design delay"
                                  : "Kt (4.31), Zt and Z-width without delay (4.3); stability at the design delay"}};
    return j;
  }

  void print_human(const TuneResult& r, const ProfilesResult& pr) const {
    fmt::print("Stable-band tuning (4.23), objective {}, method {}, d = {} s, kp = {}, kf = {}\n",
               to_string(o.objective), to_string(o.method), o.d, o.kp, o.kf);
    fmt::print("  bounds           bm <= {}, ms >= {}, bs <= {}, ks <= {} x bound (4.19)\n", o.bm_max, o.ms_min,
               o.bs_max, o.method == Method::kConstrained ? o.ks_margin : o.alpha);
    fmt::print("  optimum          bm = {:.6g} N s/m, bs = {:.6g} N s/m, ks = {:.6g} N/m, ms = {:.6g} kg\n",
               r.params.bm, r.params.bs, r.params.ks, r.params.ms);
    fmt::print("  master           mm = {} kg, km = {} N/m (do not affect stability, carried through)\n", o.mm, o.km);
    fmt::print("  w2               {:.10g} rad/s ({})   w2_envelope {} rad/s\n", r.w2, to_string(o.objective),
               num(r.w2_envelope));
    fmt::print("  ks_bound         {:.6g} N/m, slack {:.3g} N/m; active: {}\n", r.ks_bound, r.constraint_slack,
               fmt::join(r.active, ", "));
    for (const auto& x : r.runs)
      fmt::print("  optimiser        {}: w2 = {:.10g}, {} evaluations, {}\n", x.name, x.w2, x.evaluations, x.status);
    fmt::print("  total            {} evaluations, {:.3g} s\n", r.evaluations, r.seconds);
    fmt::print("  verdict          {}\n", r.verdict);
    if (o.objective == Objective::kRobust)
      fmt::print("  margin           {:g} % on kp kf: band [0, {:.6g}] rad/s kept with it{}\n", 100 * o.margin,
                 r.margin_w2, r.curve_constraint_active ? " (actual-curve constraint active)" : "");
    fmt::print("  rounding         the design as printed (6 significant digits) is {}\n",
               r.stable_after_rounding ? "still absolutely stable from w = 0" : "NOT absolutely stable from w = 0");
    {
      network::PffParams q = r.params;
      q.d = o.d + sample_time;
      const network::StabilityBand b = network::analyze_pff(q);
      if (b.early_crossing || b.w1 > 0)
        fmt::print("  warning          with the sample time counted (d + T = {:.6g} s, as check-config does) the\n"
                   "                   optimum has an early crossing: use --ks-margin < 1 (the thesis's \"<<\" in 4.19);\n"
                   "                   check-config and the runtime loader (load_tuning) refuse such a file\n",
                   q.d);
    }
    fmt::print("Profiles (4.3): force fidelity |Kt/kf| (4.31, {}) within {} dB over [{}, {}] rad/s for Ze = {} + {}/s\n",
               po.fidelity == FidelityModel::kDelayed ? "with e^{-sd} at the design delay" : "delay-free",
               po.tolerance_db, po.wlo, po.whi, po.env.be, po.env.ke);
    auto line = [&](const char* n, const network::PffParams& p, const ProfileMetrics& m, double s) {
      fmt::print("  {}  x{:<9.4g} ms {:<10.5g} bs {:<10.5g} ks {:<10.5g} |Zt/kpkfZe| {:6.2f} dB  |Kt/kf| {:6.2f} dB  "
                 "Z-width {:.4g}  band [{}, {}] rad/s\n",
                 n, s, p.ms, p.bs, p.ks, m.zt_deviation_db, m.kt_deviation_db, m.z_width, num(m.band.w1), num(m.band.w2));
    };
    line("L", pr.L, pr.metrics_L, 1.0);
    line("H", pr.H, pr.metrics_H, pr.scale);
    fmt::print("  H scale          {}: required S = {}, allowed S <= {:.6g} ({})\n",
               pr.user_scale ? "from --scale" : "smallest meeting the target", num(pr.scale_required), pr.scale_cap,
               pr.limited_by);
    if (!pr.target_met)
      fmt::print("  WARNING          H misses the {} dB fidelity target: {:.3g} dB at S = {:.6g} (best within the "
                 "limits)\n", po.tolerance_db, pr.metrics_H.kt_deviation_db, pr.scale);
    fmt::print("  H is not meant to be stable under delay in contact (4.5): its band is reported, not judged.\n");
  }

  int run_delays() {
    RangeSpec rs = parse_range(delays, "--delays");
    std::vector<double> ds = rs.values();
    for (double d : ds) {
      if (!(d > 0)) throw UsageError("--delays: every delay must be > 0 s");
      TuneOptions oi = o;  // refuse at once (exit 2) a delay whose problem leaves double range
      oi.d = d;
      if (std::string e = oi.validate(); !e.empty()) throw UsageError(fmt::format("--delays {}: {}", d, e));
    }
    std::string f = format;
    if (f.empty()) f = (out_file.size() > 6 && out_file.substr(out_file.size() - 6) == ".jsonl") ? "jsonl" : "csv";
    if (f != "csv" && f != "jsonl") throw UsageError("--format must be csv or jsonl");
    std::vector<std::string> rows(ds.size());
    std::vector<std::string> errors(ds.size());
    std::atomic<std::size_t> next{0}, done{0};
    const unsigned nt = threads > 0 ? static_cast<unsigned>(threads) : std::max(1u, std::thread::hardware_concurrency());
    auto worker = [&] {
      for (std::size_t i; (i = next++) < ds.size();) {
        if (interrupt_signal()) return;
        TuneOptions oi = o;
        oi.d = ds[i];
        try {
          TuneResult r = tune(oi);
          // w2 is the actual band's end as in tune --json; w2_actual (the same) is a deprecated
          // alias kept for one release; w2_objective is what "w2" held before issue 16.
          const std::string w2a = std::isfinite(r.check.w2) ? fmt::format("{}", r.check.w2) : "";
          if (f == "csv")
            rows[i] = fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", ds[i], r.params.bm, r.params.bs, r.params.ks,
                                  r.params.ms, w2a, std::isfinite(r.w2_envelope) ? fmt::format("{}", r.w2_envelope) : "",
                                  r.ks_bound, w2a, r.stable_from_zero ? 1 : 0, r.evaluations, r.w2);
          else
            rows[i] = Json{{"delay", ds[i]}, {"bm", r.params.bm}, {"bs", r.params.bs}, {"ks", r.params.ks},
                           {"ms", r.params.ms}, {"w2", json_number(r.check.w2)},
                           {"w2_envelope", json_number(r.w2_envelope)}, {"ks_bound", r.ks_bound},
                           {"w2_actual", json_number(r.check.w2)}, {"w2_objective", r.w2},
                           {"stable_from_zero", r.stable_from_zero}, {"evaluations", r.evaluations}}
                          .dump() + "\n";
        } catch (const std::exception& e) {
          errors[i] = e.what();
        }
        ++done;
      }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < nt; ++t) pool.emplace_back(worker);
    const bool show = !quiet && ::isatty(2);
    while (done < ds.size() && !interrupt_signal()) {
      if (show) std::cerr << fmt::format("\rtuning {} / {} delays", done.load(), ds.size()) << std::flush;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (auto& t : pool) t.join();
    if (show) std::cerr << "\r" << std::string(40, ' ') << "\r";
    check_interrupted();
    for (std::size_t i = 0; i < ds.size(); ++i)
      if (!errors[i].empty()) throw ComputationError(fmt::format("delay {} s: {}", ds[i], errors[i]));
    std::unique_ptr<AtomicOutputFile> file;
    std::ostream* os = &std::cout;
    if (!out_file.empty()) {
      file = std::make_unique<AtomicOutputFile>(out_file);
      os = &file->stream();
    }
    if (f == "csv") *os << "delay,bm,bs,ks,ms,w2,w2_envelope,ks_bound,w2_actual,stable_from_zero,evaluations,w2_objective\n";
    for (const auto& r : rows) *os << r;
    os->flush();
    if (file) file->commit();
    return 0;
  }
};

struct CheckConfigCmd {
  std::string file;
  bool json = false;

  int run() {
    // Loaded unchecked, then judged by the loader's own verdict (t.stability, computed by
    // tuning_file::check_stability(): the very function that makes load_tuning() refuse a file).
    tuning_file::Tuning t = tuning_file::load_tuning(file, {.check_stability = false});
    const tuning_file::SmcSection smc = tuning_file::smc_section(t, file);  // schema errors: exit 3
    const std::vector<tuning_file::SmcGainCheck> checks = tuning_file::check_smc_gains(smc);
    for (const auto& n : t.notes)
      if (n.kind == tuning_file::LoadNote::Kind::kDeprecatedKey) std::cerr << "teletune check-config: warning: " << n.message << "\n";
    const tuning_file::StabilityCheck& sc = *t.stability;
    const double d_eff = sc.d_eff;
    const network::StabilityBand &L = sc.L.band, &H = sc.H.band;
    auto stable0 = [](const tuning_file::ProfileStability& p) { return p.stable_from_zero; };
    if (json) {
      Json j;
      j["file"] = file;
      j["schema"] = "ok";
      j["delay_model"] = "d_eff = design_delay + sample_time";
      j["d_eff"] = d_eff;
      j["L"] = band_json(L);
      j["L"]["absolutely_stable_from_zero"] = stable0(sc.L);
      j["L"]["reason"] = sc.L.reason;
      j["H"] = band_json(H);
      j["H"]["absolutely_stable_from_zero"] = stable0(sc.H);
      j["H"]["reason"] = sc.H.reason;
      j["verdict"] = sc.passed() ? std::string("loadable: profile L absolutely stable from w = 0 at d + T")
                                 : tuning_file::stability_message(sc, sc.L, file, true);
      j["sections"] = {{"actuator", !t.actuator.empty()}, {"friction", !t.friction.empty()}, {"smc", !t.smc.is_null()}};
      Json fr = Json::array();
      for (const auto& f : t.friction)
        fr.push_back({{"joint", f.joint}, {"runtime_model", f.runtime_model}, {"velocity_lag", json_number(f.memory_time)},
                      {"lugre_sigma0", json_number(f.lugre_sigma0)}, {"lugre_sigma1", json_number(f.lugre_sigma1)}});
      j["friction_feed_forward"] = fr;
      Json sc = Json::array();
      for (const auto& c : checks)
        sc.push_back({{"device", c.device}, {"id", c.id}, {"condition", c.form}, {"gain", c.gain},
                      {"value", c.value}, {"bound", json_number(c.bound)}, {"margin", json_number(c.margin)},
                      {"holds", c.holds}, {"note", c.note}});
      j["smc_checks"] = sc;
      j["smc_checks_note"] = "sufficient conditions: a failed one is a warning and does not change the exit code";
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("{}: schema ok (format {} version {})\n", file, tuning_file::kFormatName, tuning_file::kFormatVersion);
      fmt::print("  delay model      d_eff = design delay {} s + sample time {} s = {:.6g} s\n", t.design_delay,
                 t.sample_time, d_eff);
      auto line = [&](const tuning_file::ProfileStability& p) {
        const network::StabilityBand& b = p.band;
        fmt::print("  profile {}        {}: band [{}, {}] rad/s{}\n", p.name,
                   stable0(p) ? "absolutely stable from w = 0" : "NOT absolutely stable from w = 0", num(b.w1),
                   num(b.w2), b.early_crossing ? " (early crossing)" : "");
      };
      line(sc.L);
      line(sc.H);
      fmt::print("  sections         actuator: {}, friction: {}, smc: {}\n", t.actuator.empty() ? "no" : "yes",
                 t.friction.empty() ? "no" : "yes", t.smc.is_null() ? "no" : "yes");
      for (const auto& f : t.friction)
        fmt::print("  friction joint {} runtime feed-forward {}{}\n", f.joint, f.runtime_model,
                   f.memory_time > 0 ? fmt::format(" ((B.4)/(B.7) driven by a velocity lag T_L = {:.4g} s)", f.memory_time)
                   : f.lugre_sigma0 > 0 ? fmt::format(" (LuGre on (B.4), driven by the position: sigma0 = {:.4g} N m/rad, "
                                                      "sigma1 = {:.4g} N m s/rad)", f.lugre_sigma0, f.lugre_sigma1)
                   : f.runtime_model == "simplified_613" ? std::string(" ((6.13) at the measured velocity)")
                                                         : std::string(" ((B.4)/(B.7) at the measured velocity)"));
      if (!checks.empty())
        fmt::print("  smc gain checks  sufficient conditions (a failed one is a warning, not exit 4):\n");
      for (const auto& c : checks) {
        fmt::print("    {:<6} {:<16} {} = {:.6g}, bound {}, margin {}: {}\n", c.device, c.id, c.gain, c.value,
                   num(c.bound), num(c.margin), c.holds ? "holds" : "WARNING: does not hold");
        fmt::print("           {}\n", c.form);
        if (!c.note.empty()) fmt::print("           note: {}\n", c.note);
      }
    }
    if (!sc.passed()) {
      // The loader's message, word for word: what load_tuning() / load_controllers() would refuse.
      std::cerr << "teletune check-config: " << tuning_file::stability_message(sc, sc.L, file, true) << "\n";
      return static_cast<int>(ExitCode::kNegativeVerdict);
    }
    return 0;
  }
};

}  // namespace

void register_tuning_commands(CLI::App& root, Registry& reg) {
  {
    auto cmd = std::make_shared<TuneCmd>();
    CLI::App* a = root.add_subcommand("tune", "Maximise the stable band under delay (4.23) and build profiles L and H");
    a->footer("Objective robust (default): the widest envelope band with a gain margin (--margin) on kp kf, the\n"
              "actual curve at that gain kept positive from w = 0 (a constraint). envelope / actual: the thesis's (4.23).\n"
              "Profile L is the optimum; profile H = L with (ms, bs, ks) scaled by the smallest S for which the force\n"
              "fidelity |Kt/kf| (4.31) stays within --tolerance-db over --band, capped by --ks-max, --ms-max,\n"
              "--force-max/--penetration-max and --scale-max. Exit 4 (no file) if L is not absolutely stable from\n"
              "w = 0 at this delay. A fidelity target out of reach within the limits is a WARNING (exit 0): H is then\n"
              "the best factor within them, and profiles.H.target_met is false.\n"
              "Example:\n  teletune tune --kp 1 --kf 0.3 --delay 0.1 --bm-max 4 --ms-min 1 -o tuning.json");
    auto& o = cmd->o;
    a->add_option("--kp", o.kp, "Position scaling kp [-]")->required()->group("Problem");
    a->add_option("--kf", o.kf, "Force scaling kf [-]")->required()->group("Problem");
    a->add_option("--delay", o.d, "Design one-way delay d [s] (> 0)")->group("Problem");
    a->add_option("--bm-max", o.bm_max, "Upper bound on master damping [N s/m] (default 4)")->group("Problem");
    a->add_option("--ms-min", o.ms_min, "Lower bound on slave mass [kg] (default 1)")->group("Problem");
    a->add_option("--bs-max", o.bs_max, "Upper bound on slave damping [N s/m] (default 1e4)")->group("Problem");
    a->add_option("--ks-margin", o.ks_margin, "A: require ks <= A * bound (4.19), 0 < A <= 1 (default 1)")->group("Problem");
    a->add_option("--objective", cmd->objective,
                  "robust (default: envelope band with a gain margin, stable from 0), envelope (4.22) or actual")
        ->group("Problem");
    a->add_option("--margin", o.margin, "robust: gain margin m on kp kf, 0 < m <= 1 (default 0.01)")->group("Problem");
    a->add_option("--method", cmd->method, "constrained (4.23, default) or substitute (4.24)")->group("Problem");
    a->add_option("--alpha", o.alpha, "Substitution fraction of (4.24): ks = alpha * bound (default 0.5)")->group("Problem");
    a->add_option("--global-evals", o.global_evaluations,
                  "GN_ISRES cross-check: largest budget in all (default 20000)")->group("Problem");
    a->add_option("--global-evals-min", o.global_min_evaluations,
                  "GN_ISRES cross-check: first round; larger rounds only while it improves (default 2000)")
        ->group("Problem");
    a->add_option("--seed", o.seed, "Random seed of the global optimiser (default 1)")->group("Problem");
    a->add_option("--mm", o.mm, "Master mass [kg] (default 1; carried into the output)")->group("Master");
    a->add_option("--km", o.km, "Master stiffness [N/m] (default 0; carried into the output)")->group("Master");
    a->add_option("--band", cmd->band, "Transparency band WLO:WHI [rad/s] (default 0.1:10)")->group("Profiles");
    a->add_option("--tolerance-db", cmd->po.tolerance_db, "Allowed |Kt/kf| deviation of profile H [dB] (default 1)")->group("Profiles");
    a->add_option("--fidelity", cmd->fidelity, "Kt model: delayed (e^{-sd} at --delay, default) or delay-free (4.3)")
        ->group("Profiles");
    a->add_option("--ks-max", cmd->po.ks_max, "Largest slave stiffness of H [N/m]")->group("Profiles");
    a->add_option("--ms-max", cmd->po.ms_max, "Largest slave mass of H [kg]")->group("Profiles");
    a->add_option("--force-max", cmd->po.force_max, "Actuator force limit [N] (with --penetration-max: ks <= F/x)")->group("Profiles");
    a->add_option("--penetration-max", cmd->po.penetration_max, "Largest expected penetration [m]")->group("Profiles");
    a->add_option("--be", cmd->po.env.be, "Environment damping [N s/m] (default 100)")->group("Profiles");
    a->add_option("--ke", cmd->po.env.ke, "Environment stiffness [N/m] (default 6e5)")->group("Profiles");
    a->add_option("--scale", cmd->scale, "Profile H = L scaled by exactly this factor (no search)")->group("Profiles");
    a->add_option("--scale-max", cmd->po.scale_max, "Largest factor allowed (default 1e9)")->group("Profiles");
    a->add_option("--switch-energy", cmd->sw.energy_threshold, "Two-state threshold Ebar [J] (default 0.05)")->group("Switching");
    a->add_option("--switch-recover", cmd->sw.recover_fraction, "L -> H when trend >= -f Ebar (default 0.5)")->group("Switching");
    a->add_option("--switch-dwell", cmd->sw.dwell, "Minimum time between switches [s] (default 0.2)")->group("Switching");
    a->add_option("--adapt-dead", cmd->ad.e_dead, "Continuous law: active energy ignored [J] (default 0.01)")->group("Switching");
    a->add_option("--adapt-span", cmd->ad.e_span, "Continuous law: energy selecting L fully [J] (default 0.1)")->group("Switching");
    a->add_option("--adapt-tau-l", cmd->ad.tau_to_l, "Continuous law: time constant towards L [s] (default 0.02)")->group("Switching");
    a->add_option("--adapt-tau-h", cmd->ad.tau_to_h, "Continuous law: time constant back to H [s] (default 1)")->group("Switching");
    a->add_option("--sample-time", cmd->sample_time, "Controller sample time written to the file [s] (default 0.004)")->group("Output");
    add_out_option(a, cmd->out_file, "Write the tuning file (or, with --delays, the table)", "--output")->group("Output");
    a->add_option("--delays", cmd->delays, "START:STOP:COUNT[:log]: tune every delay, write a table")->group("Output");
    a->add_option("--format", cmd->format, "Table format for --delays: csv or jsonl")->group("Output");
    a->add_option("--threads", cmd->threads, "Worker threads for --delays (default: all cores)")->check(CLI::Range(1, 1024))->group("Output");
    a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout")->group("Output");
    a->add_flag("-q,--quiet", cmd->quiet, "No progress on stderr")->group("Output");
    reg.push_back({a, [cmd, a] {
                     if (a->count("--delays") == 0 && a->count("--delay") == 0)
                       throw UsageError("--delay is required (or --delays for a range)");
                     return cmd->run();
                   }});
  }
  {
    auto cmd = std::make_shared<CheckConfigCmd>();
    CLI::App* a = root.add_subcommand("check-config", "Validate a tuning file and re-check its profiles' stability");
    a->footer("Schema errors name the JSON path (exit 3). Exit 4 when profile L is not absolutely stable from w = 0\n"
              "with the sample time counted as extra delay (d_eff = d + T). The \"smc\" section's gains are checked\n"
              "against their sufficient conditions ((3.48), super-twisting, (3.58)): a failed condition is a warning\n"
              "only and never changes the exit code (Observation 3.1: not necessary for stability). Example:\n"
              "  teletune check-config tuning.json");
    a->add_option("FILE", cmd->file, "Tuning file")->required();
    a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
}

}  // namespace teletune::cli
