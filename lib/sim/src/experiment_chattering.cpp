#include "experiments_common.hpp"

namespace teletune::sim::detail {

// ------------------------------------------------------------------------------ 1 chattering
namespace {
constexpr double kK = 2.0, kPhi = 0.01, kK1 = 5.0, kK2 = 20.0, kUmax = 10.0, kAlpha = 0.5;

// The master run with one law and its gains: shared by the main runs and the gain grid, so that a
// grid cell with the default gains is the main run bit for bit.
TeleopScenario law_scenario(const TeleopScenario& base, ControllerKind kind, tc::Switching sw, double K, double k1,
                            double k2, double U) {
  TeleopScenario s = base;
  auto& c = s.master.controller;
  c.kind = kind;
  c.law.switching = sw;
  c.law.K = K;
  c.law.phi = kPhi;
  c.law.k1 = k1;
  c.law.k2 = k2;
  c.law.u_max = U;
  c.law.alpha_star = kAlpha;
  return s;
}
}  // namespace

ExperimentResult chattering(const ExperimentOptions& o) {
  ExperimentResult e;
  e.name = "chattering";
  e.title = "Chattering comparison on the Table 3.1 master";
  e.reference = "thesis 3.6, Tables 3.2-3.3, Fig. 3.17-3.19";
  const double dur = 20.0, t_step = 10.0 * o.duration_scale;
  TeleopScenario base = master_alone(o, dur);
  base.op.shape = ForceShape::kStep;
  base.op.amplitude = 5.0;
  base.op.start = t_step;
  base.metrics_start = t_step;
  struct V {
    const char* name;
    ControllerKind kind;
    tc::Switching sw;
    bool chatter;
  };
  const V vs[] = {{"sigmoid_smc", ControllerKind::kSmc, tc::Switching::kSigmoid, false},
                  {"sta", ControllerKind::kSta, tc::Switching::kSign, false},
                  {"suboptimal", ControllerKind::kSuboptimal, tc::Switching::kSign, false},
                  {"sign_smc", ControllerKind::kSmc, tc::Switching::kSign, true}};
  for (const V& v : vs) {
    TeleopScenario s = law_scenario(base, v.kind, v.sw, kK, kK1, kK2, kUmax);
    s.name = v.name;
    e.runs.push_back(teleop_run(v.name, s));
  }
  {  // sampled nominal reference: the impedance law at T = 4 ms on an exactly known plant
    TeleopScenario s = base;
    s.master.controller.kind = ControllerKind::kImpedance;
    s.master.controller.estimate = {s.master.m, s.master.b};
    e.runs.push_back(teleop_run("nominal_reference", s));
  }
  const double tq = 15.0 * o.duration_scale, tend = dur * o.duration_scale;
  std::vector<double> rms(4), sd(4);
  for (std::size_t i = 0; i < 4; ++i) {
    const Trace& tr = e.runs[i].trace;
    rms[i] = rms_window(tr, diff(tr["xm"], e.runs[4].trace["xm"]), t_step, tend);
    sd[i] = std_window(tr, tr["fm"], tq, tend);
    e.runs[i].metrics["rms_error_step"] = rms[i];
    e.runs[i].metrics["rms_error_continuous_ideal"] = rms_window(tr, diff(tr["xm"], tr["x_ideal"]), t_step, tend);
    e.runs[i].metrics["control_std_after_transient"] = sd[i];
  }
  const char* thesis_rms[] = {"1.3534e-4", "6.4577e-5", "4.5434e-4", "(not tabulated; Fig. 3.10 shows chattering)"};
  const char* thesis_std[] = {"4.7595e-5", "0.0151", "0.0282", "(not tabulated)"};
  for (std::size_t i = 0; i < 4; ++i) {
    e.table.push_back({std::string("RMS error [m], ") + vs[i].name, thesis_rms[i], g4(rms[i]), ""});
    e.table.push_back({std::string("control std [N], ") + vs[i].name, thesis_std[i], g4(sd[i]), ""});
  }
  e.claims.push_back({"STA tracks best: RMS(STA) < RMS(sigmoid) < RMS(suboptimal) (Table 3.2)",
                      rms[1] < rms[0] && rms[0] < rms[2],
                      "STA " + g4(rms[1]) + ", sigmoid " + g4(rms[0]) + ", suboptimal " + g4(rms[2]) + " m"});
  e.claims.push_back({"control std: sigmoid < STA < suboptimal (Table 3.3)", sd[0] < sd[1] && sd[1] < sd[2],
                      "sigmoid " + g4(sd[0]) + ", STA " + g4(sd[1]) + ", suboptimal " + g4(sd[2]) + " N"});
  e.claims.push_back({"plain sign SMC at T = 4 ms chatters: its control std exceeds every continuous law's",
                      sd[3] > std::max({sd[0], sd[1], sd[2]}), "sign SMC " + g4(sd[3]) + " N"});
  PlotSpec p1{"position error against the sampled nominal impedance", "t [s]", "m", {}, {}};
  PlotSpec p2{"control force f_m", "t [s]", "N", {}, {}};
  for (std::size_t i = 0; i < 4; ++i) {
    e.runs[i].trace.add("err");
    e.runs[i].trace["err"] = diff(e.runs[i].trace["xm"], e.runs[4].trace["xm"]);
    p1.series.push_back({i, "err", vs[i].name});
    p2.series.push_back({i, "fm", vs[i].name});
  }
  e.plots = {p1, p2};
  {  // the gain bound (3.48) for this step, from the sigmoid run: eta = (bhat - b) x' + (mhat - m) x''
    const DeviceSpec& dv = base.master;
    const Trace& tr = e.runs[0].trace;
    const double db = dv.controller.estimate.b_hat - dv.b, mratio = dv.controller.estimate.m_hat / dv.m;
    const double vmax = max_abs_window(tr, tr["vm"], t_step, tend), veq = max_abs_window(tr, tr["v_m"], t_step, tend);
    const double eta = std::fabs(db) * vmax, bound = (eta + std::fabs(mratio - 1.0) * veq) / mratio;
    e.setup = fmt::format(
        "Master (3.5) with Table 3.1 (m = {} kg, b = {} N s/m; estimates {}, {}; desired {}, {}, {}), T = {} ms, "
        "ISMC on, {} N step of f_h at {} s, {} s. The thesis gives no gains; ours: sigmoid SMC K = {} m/s^2, "
        "phi = {} m/s; STA k1 = {}, k2 = {}; suboptimal U_max = {}, alpha* = {} (Levant order 1 on Sigma); "
        "sign SMC K = {}. K = {} exceeds the bound (3.48) ~ (eta_max + {} v_eq,max)/{} = {} m/s^2 for this step "
        "(sigmoid run: |eta| = {} |x'| <= {}, |v| <= {}). RMS error over {}-{} s against the 'nominal_reference' run: "
        "the desired impedance as the same {} ms impedance controller realises it on an exactly known plant (the "
        "sampling alone puts {} m RMS (sigmoid run) between the continuous ideal and a {} ms loop; reported as "
        "rms_error_continuous_ideal). Control std of f_m over {}-{} s (after the transient).",
        num(dv.m), num(dv.b), num(dv.controller.estimate.m_hat), num(dv.controller.estimate.b_hat), num(dv.controller.target.mbar),
        num(dv.controller.target.bbar), num(dv.controller.target.kbar), num(base.T * 1e3), num(base.op.amplitude), num(t_step),
        num(tend), num(kK), num(kPhi), num(kK1), num(kK2), num(kUmax), num(kAlpha), num(kK), num(kK),
        num(std::fabs(mratio - 1.0)), num(mratio), g4(bound), num(std::fabs(db)), g4(eta), g4(veq), num(t_step),
        num(tend), num(base.T * 1e3), g4(e.runs[0].metrics["rms_error_continuous_ideal"].get<double>()),
        num(base.T * 1e3), num(tq), num(tend));
  }
  {
    const double th_rms[3] = {1.3534e-4, 6.4577e-5, 4.5434e-4}, th_sd[3] = {4.7595e-5, 0.0151, 0.0282};
    double rlo = 1e300, rhi = 0;
    for (int i = 0; i < 3; ++i) {
      rlo = std::min(rlo, rms[static_cast<std::size_t>(i)] / th_rms[i]);
      rhi = std::max(rhi, rms[static_cast<std::size_t>(i)] / th_rms[i]);
    }
    e.deviations = fmt::format(
        "Absolute values differ from Tables 3.2-3.3. The thesis does not give its gains, its reference trajectory or "
        "the window of its RMS, so ours are choices: against the continuous ideal every {} ms loop carries pure "
        "sampling lag (rms_error_continuous_ideal: {} m for the sigmoid run), which is why the error is measured "
        "against the sampled nominal loop. Our RMS values are {}-{}x the thesis's; control std / Table 3.3: "
        "sigmoid {}x, STA {}x, suboptimal {}x (STA's and the suboptimal's ripple scales with k2 and U_max, chosen "
        "here for tracking).",
        num(base.T * 1e3), g4(e.runs[0].metrics["rms_error_continuous_ideal"].get<double>()), g4(rlo), g4(rhi),
        g4(sd[0] / th_sd[0]), g4(sd[1] / th_sd[1]), g4(sd[2] / th_sd[2]));
  }
  if (o.sweeps) {
    // The orderings of Tables 3.2-3.3 depend on the gains. Each law's run does not depend on the
    // other laws' gains, so a grid of gains per law gives every combination of one gain set per law:
    // the fraction of combinations where each ordering holds.
    const double grid_K[] = {1.0, 2.0, 5.0, 10.0};
    const std::pair<double, double> grid_st[] = {{2.0, 5.0}, {5.0, 20.0}, {10.0, 50.0}};
    const double grid_U[] = {5.0, 10.0, 20.0};
    struct Cell {
      double rms, sd;
    };
    auto run_cell = [&](ControllerKind kind, tc::Switching sw, double K, double k1, double k2, double U) {
      const TeleopResult r = simulate_teleop(law_scenario(base, kind, sw, K, k1, k2, U));
      return Cell{rms_window(r.trace, diff(r.trace["xm"], e.runs[4].trace["xm"]), t_step, tend),
                  std_window(r.trace, r.trace["fm"], tq, tend)};
    };
    std::vector<Cell> sig, st, sub;
    for (double K : grid_K) sig.push_back(run_cell(ControllerKind::kSmc, tc::Switching::kSigmoid, K, kK1, kK2, kUmax));
    for (const auto& [k1, k2] : grid_st)
      st.push_back(run_cell(ControllerKind::kSta, tc::Switching::kSign, kK, k1, k2, kUmax));
    for (double U : grid_U) sub.push_back(run_cell(ControllerKind::kSuboptimal, tc::Switching::kSign, kK, kK1, kK2, U));
    int n = 0, rms_order = 0, sd_order = 0, both = 0, sig_beats_sta = 0;
    for (const Cell& a : sig)
      for (const Cell& b : st)
        for (const Cell& c : sub) {
          ++n;
          const bool r = b.rms < a.rms && a.rms < c.rms, d = a.sd < b.sd && b.sd < c.sd;
          rms_order += r;
          sd_order += d;
          both += r && d;
          sig_beats_sta += a.rms < b.rms;
        }
    auto list = [](const auto& v, auto f) {
      std::string out;
      for (const auto& x : v) out += (out.empty() ? "" : ", ") + f(x);
      return out;
    };
    const std::string gains = fmt::format(
        "sigmoid K in {{{}}}, STA (k1, k2) in {{{}}}, suboptimal U_max in {{{}}}", list(grid_K, [](double K) { return num(K); }),
        list(grid_st, [](const std::pair<double, double>& p) { return "(" + num(p.first) + ", " + num(p.second) + ")"; }),
        list(grid_U, [](double U) { return num(U); }));
    e.table.push_back({"gain grid: Table 3.2 ordering (RMS STA < sigmoid < suboptimal) holds", "(one gain set)",
                       fmt::format("{} of {} combinations", rms_order, n), gains});
    e.table.push_back({"gain grid: Table 3.3 ordering (std sigmoid < STA < suboptimal) holds", "(one gain set)",
                       fmt::format("{} of {} combinations", sd_order, n), ""});
    e.table.push_back({"gain grid: both orderings hold", "", fmt::format("{} of {} combinations", both, n), ""});
    e.deviations += fmt::format(
        " The orderings depend on the gains: over a grid of {} gain combinations ({}), the Table 3.2 ordering holds "
        "in {} ({} %), the Table 3.3 ordering in {} ({} %), both in {} ({} %); the sigmoid SMC tracks better than "
        "STA in {} of them.",
        n, gains, rms_order, g4(100.0 * rms_order / n), sd_order, g4(100.0 * sd_order / n), both,
        g4(100.0 * both / n), sig_beats_sta);
  }
  finish(e);
  return e;
}

}  // namespace teletune::sim::detail
