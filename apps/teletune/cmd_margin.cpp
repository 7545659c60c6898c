// teletune margin: the delay margin of the PF-F network for a required band (issue 16).
#include <cmath>
#include <iostream>

#include <fmt/format.h>

#include "commands.hpp"
#include "system_options.hpp"
#include "teletune/core/error.hpp"
#include "teletune/network/margin.hpp"
#include "teletune/plot/plot.hpp"

namespace teletune::cli {
namespace {

using namespace network;

struct MarginCmd {
  SystemOptions sys;  // the same system options as `stability`
  double band = 0.0;
  std::string plot_file;
  bool json = false;

  int run() {
    check_plot_extension(plot_file);
    if (sys.delay)
      throw UsageError("--delay: `margin` computes the delay (the largest one-way delay d* that keeps the band); "
                       "it is not an input");
    MarginOptions o;
    o.band = band;
    if (std::string e = o.validate(); !e.empty()) throw UsageError("--" + e);
    PffParams p = sys.resolve({"bm", "ms", "bs", "ks", "kp", "kf"});
    p.d = 0.0;
    const DelayMargin m = pff_delay_margin(p, o);
    if (m.range_error)
      throw UsageError(fmt::format("cannot compute the delay margin in double precision: {} (options --bm, --ms, --bs, "
                                   "--ks, --kp, --kf, --band)",
                                   m.range_error));
    const bool none = !std::isfinite(m.delay_margin);
    if (json) {
      Json j;
      j["model"] = "pff";
      Json par = pff_to_json(p);
      par.erase("delay");
      par["band"] = band;
      json_echo(j, par,
                {{"delay_margin", "s"}, {"delay_margin_lower_bound", "s"}, {"early_crossing_delay", "s"},
                 {"band", "rad/s"}, {"frequency", "rad/s"}},
                true);
      j["units"].erase("delay");
      j["band"] = band;
      j["delay_margin"] = none ? Json(nullptr) : Json(m.delay_margin);
      j["delay_margin_lower_bound"] = none ? Json(nullptr) : Json(m.lower_bound);
      j["frequency"] = none ? Json(nullptr) : Json(m.frequency);
      j["mechanism"] = none ? Json(nullptr) : Json(to_string(m.mechanism));
      j["early_crossing_delay"] = json_number(m.early_crossing_delay);
      j["evaluations"] = m.evaluations;
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("PF-F delay margin (Llewellyn, 4.2.1) for the band [0, {:.6g}] rad/s, kp kf = {:.6g}\n", band,
                 p.kp * p.kf);
      if (none) {
        fmt::print("  delay margin         none: no delay breaks absolute stability over [0, {:.6g}] rad/s\n", band);
      } else {
        fmt::print("  delay margin d*      {:.10g} s  (certified in [{:.10g}, {:.10g}] s; a supremum: at d* itself "
                   "the curve touches 0)\n",
                   m.delay_margin, m.lower_bound, m.delay_margin);
        if (m.mechanism == MarginMechanism::kEarlyCrossing)
          fmt::print("  lost by              early crossing at w = 0+ (ks reaches the (4.19) bound: d* = "
                     "sqrt(bm bs / (kp kf)) / ks)\n");
        else
          fmt::print("  lost by              band end falling below W: the curve touches 0 at w = {:.6g} rad/s{}\n",
                     m.frequency, m.frequency >= band * (1 - 1e-9) ? " (the band's end)" : " (inside the band)");
      }
      fmt::print("  early-crossing delay {} s  (W = 0 margin)\n",
                 std::isfinite(m.early_crossing_delay) ? fmt::format("{:.10g}", m.early_crossing_delay) : "none");
    }
    if (!plot_file.empty()) write_plot(p, m);
    return 0;
  }

  // Stability map over (w, d): grid points where Lambda(w; d) < 0, the band edges w1(d), w2(d) of
  // the certified search, d* and W.
  void write_plot(const PffParams& p0, const DelayMargin& m) const {
    const double dmax = std::isfinite(m.delay_margin) ? 2.0 * m.delay_margin
                        : std::isfinite(m.early_crossing_delay) ? 2.0 * m.early_crossing_delay
                                                                : 1.0;
    double wmax = std::max(band, std::sqrt(p0.ks / p0.ms)) * 2.0;
    if (!(wmax > 0)) wmax = 10.0;
    const int nw = 160, nd = 120;
    plot::Series unstable{"Lambda < 0 (not absolutely stable)", {}, {}, true, false, 12, 2.0, 0.6};
    plot::Series w1s{"w1(d)", {}, {}, true}, w2s{"w2(d)", {}, {}, true};  // points: w2(d) jumps
    for (int i = 1; i <= nd; ++i) {
      PffParams p = p0;
      p.d = dmax * i / nd;
      for (int k = 1; k <= nw; ++k) {
        const double w = wmax * k / nw;
        if (pff_lambda(p, w) < 0) {
          unstable.x.push_back(w);
          unstable.y.push_back(p.d);
        }
      }
      const StabilityBand b = analyze_pff(p);
      if (b.range_error) continue;
      if (b.w1 > 0 && b.w1 <= wmax) {
        w1s.x.push_back(b.w1);
        w1s.y.push_back(p.d);
      }
      if (std::isfinite(b.w2) && b.w2 <= wmax) {
        w2s.x.push_back(b.w2);
        w2s.y.push_back(p.d);
      }
    }
    plot::Panel pn;
    using plot::format_number;
    pn.title = fmt::format("PF-F stability map: band W = {} rad/s, d* = {}; bm = {} N s/m, ms = {} kg, bs = {} N s/m, "
                           "ks = {} N/m, kp = {}, kf = {}",
                           format_number(band), std::isfinite(m.delay_margin) ? format_number(m.delay_margin) + " s" : "none",
                           format_number(p0.bm), format_number(p0.ms), format_number(p0.bs), format_number(p0.ks),
                           format_number(p0.kp), format_number(p0.kf));
    pn.legend = plot::LegendPosition::kTopRight;
    pn.xlabel = "w [rad/s]";
    pn.ylabel = "one-way delay d [s]";
    pn.series.push_back(unstable);
    pn.series.push_back(w1s);
    pn.series.push_back(w2s);
    if (std::isfinite(m.delay_margin)) {
      pn.hlines.push_back(m.delay_margin);
      pn.markers.push_back({m.frequency, m.delay_margin, fmt::format("d* = {} s", format_number(m.delay_margin))});
      pn.hline_labels.push_back("d*");
    }
    if (band > 0) pn.vlines.push_back(band);
    plot::save(pn, plot_file);
  }
};

}  // namespace

void register_margin_commands(CLI::App& root, Registry& reg) {
  auto cmd = std::make_shared<MarginCmd>();
  CLI::App* a = root.add_subcommand(
      "margin", "Delay margin of the PF-F scheme: the largest delay keeping absolute stability over [0, W] (4.2.1)");
  cmd->sys.add(a);
  a->add_option("--band", cmd->band, "Required band W [rad/s] (default 0: stability from w = 0 only)");
  a->add_option("--plot", cmd->plot_file, "Stability map over (w, d) with w1(d), w2(d) and d* (PNG, SVG or PDF)");
  a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
  reg.push_back({a, [cmd] { return cmd->run(); }});
}

}  // namespace teletune::cli
