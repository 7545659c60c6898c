// teletune stability | transparency | passivity | sweep: network analysis of thesis chapter 4.
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <thread>
#include <tuple>
#include <utility>

#include <fmt/compile.h>
#include <fmt/format.h>

#include "commands.hpp"
#include "system_options.hpp"
#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/grid.hpp"
#include "teletune/network/transparency.hpp"
#include "teletune/plot/plot.hpp"

namespace teletune::cli {
namespace {

using namespace network;

std::string fmt_w(double w) { return std::isfinite(w) ? fmt::format("{:.6g}", w) : std::string("none"); }

// An unknown --plot extension is refused before any output is written, so that a failed run
// leaves no --curve or -o file behind (plot::save would only refuse it after them).

// ------------------------------------------------------------------------------------- stability
struct StabilityCmd {
  SystemOptions sys;
  std::string hybrid_file, curve_file, plot_file;
  GridFlags grid;
  bool json = false;

  int run() {
    check_plot_extension(plot_file);
    // The PF-F band is found analytically; the grid only shapes --curve/--plot, but a reversed
    // range is refused here as in the other commands, with or without them.
    if (grid.wmin > 0 && grid.wmax > 0 && !(grid.wmax > grid.wmin))
      throw UsageError(fmt::format("--wmax ({}) must be greater than --wmin ({})", grid.wmax, grid.wmin));
    if (!hybrid_file.empty()) return run_hybrid();
    PffParams p = sys.resolve();
    // Bounded work: parameters whose curve cannot be handled in double precision are refused
    // before any search (exit 2, naming the options and why).
    if (std::string e = pff_range_check(p); !e.empty()) throw UsageError(e);
    StabilityBand b = analyze_pff(p);
    // The search's own cap (met only near a tangency) is a numerical limit (exit 1); parameters
    // outside the representable range stay a bad command line (exit 2).
    if (b.search_limit) throw ComputationError(pff_search_limit_message(p, b));
    if (b.range_error) throw UsageError(pff_range_message(p, b.range_error));
    if (json) {
      Json j;
      j["model"] = "pff";
      json_echo(j, pff_to_json(p),
                {{"w1", "rad/s"}, {"w2", "rad/s"}, {"w2_envelope", "rad/s"}, {"w_envelope_low", "rad/s"},
                 {"band_width", "rad/s"}, {"w2_uncertainty", "rad/s"}, {"ks_bound", "N/m"}},
                true);
      j["w1"] = json_number(b.w1);
      j["w2"] = json_number(b.w2);
      j["w2_envelope"] = json_number(b.w2_envelope);
      j["w_envelope_low"] = json_number(b.w_envelope_low);
      // An envelope that never reaches 0 certifies no band: conservative or not is undefined (null).
      j["envelope_conservative"] = std::isfinite(b.w2_envelope) ? Json(b.envelope_conservative) : Json(nullptr);
      j["band"] = to_string(b.band);
      j["band_width"] = json_number(b.band_width);
      if (b.w2_uncertainty > 0) j["w2_uncertainty"] = b.w2_uncertainty;
      if (b.band == Band::kBounded && b.band_width < 1e-9 * b.w2)
        j["note"] = fmt::format("the stable band is a sliver of width {:.3g} rad/s around {:.10g} rad/s "
                                "(w1 and w2 differ by less than the printed precision)", b.band_width, b.w2);
      j["ks_bound"] = json_number(b.ks_bound);
      j["early_crossing"] = b.early_crossing;
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("PF-F Llewellyn analysis (thesis 4.2.1), one-way delay d = {} s, kp kf = {:.6g}\n", p.d, p.kp * p.kf);
      if (b.band == Band::kUnbounded)
        fmt::print("  band                 unbounded: absolutely stable at every frequency (no {})\n",
                   p.d == 0 ? "delay" : "force/position coupling");
      else
        fmt::print("  band                 bounded: absolutely stable for w in [{}, {}] rad/s{}\n", fmt_w(b.w1), fmt_w(b.w2),
                   b.band_width < 1e-6 * b.w2 ? fmt::format(" (a sliver of width {:.3g} rad/s)", b.band_width) : "");
      fmt::print("  w1                   {} rad/s{}\n", fmt_w(b.w1), b.early_crossing ? "  (initial unstable region)" : "");
      fmt::print("  w2                   {} rad/s{}\n", b.band == Band::kUnbounded ? "unbounded" : fmt_w(b.w2),
                 b.w2_uncertainty > 0 ? fmt::format("  (+- {:.3g}: the delay's period is below 1e-11 w2, "
                                                    "answered from the envelope)", b.w2_uncertainty)
                                      : "");
      fmt::print("  w2_envelope (4.22)   {} rad/s   envelope conservative: {}\n", fmt_w(b.w2_envelope),
                 !std::isfinite(b.w2_envelope) ? "not applicable (the envelope never reaches 0: it certifies no band)"
                 : b.envelope_conservative     ? "yes"
                                               : "NO (the actual band ends first)");
      fmt::print("  ks_bound (4.19)      {} N/m   (ks = {:.6g} N/m: {})\n", fmt_w(b.ks_bound), p.ks,
                 p.ks <= b.ks_bound ? "within" : "ABOVE the bound");
      fmt::print("  early_crossing       {}\n", b.early_crossing ? "yes: Lambda < 0 just after w = 0" : "no");
    }
    if (!curve_file.empty() || !plot_file.empty()) write_curve_pff(p, b);
    return (b.band == Band::kEmpty || b.early_crossing) ? static_cast<int>(ExitCode::kNegativeVerdict) : 0;
  }

  std::vector<double> default_grid(double d, double w_hi) const {
    const double wmax = grid.wmax > 0 ? grid.wmax : w_hi;
    const double wmin = grid.wmin > 0 ? grid.wmin : wmax * 1e-4;
    int n = 2000;
    if (d > 0 && !grid.linear) {
      // at least 24 samples per period pi/d of the delay term near wmax
      const double per_decade = 24.0 * wmax * d / std::numbers::pi * std::log(10.0);
      n = static_cast<int>(std::min(2e6, std::max(2000.0, per_decade * std::log10(wmax / wmin))));
    }
    return grid.grid(wmin, wmax, n);
  }

  void write_curve_pff(const PffParams& p, const StabilityBand& b) {
    double hi = 0;
    for (double v : {b.w2, b.w2_envelope, b.w1}) if (std::isfinite(v)) hi = std::max(hi, v);
    if (hi == 0) hi = std::max(1.0, std::sqrt(p.ks / p.ms));
    std::vector<double> w = default_grid(p.d, 3.0 * hi);
    std::vector<double> lam(w.size()), lmin(w.size());
    for (std::size_t i = 0; i < w.size(); ++i) {
      lam[i] = pff_lambda(p, w[i]);
      lmin[i] = pff_lambda_min(p, w[i]);
    }
    if (!curve_file.empty()) {
      AtomicOutputFile f(curve_file, {sys.system_file});
      f.stream() << "w,Lambda,Lambda_min\n";
      for (std::size_t i = 0; i < w.size(); ++i)
        f.stream() << csv_row({csv_number(w[i]), csv_number(lam[i]), csv_number(lmin[i])}) << "\n";
      f.commit();
    }
    if (!plot_file.empty()) {
      using plot::format_number;
      plot::Panel pn;
      pn.title = fmt::format("Llewellyn curve (Fig. 4.4/4.6): bm = {} N s/m, ms = {} kg, bs = {} N s/m, ks = {} N/m, "
                             "kp = {}, kf = {}",
                             format_number(p.bm), format_number(p.ms), format_number(p.bs), format_number(p.ks),
                             format_number(p.kp), format_number(p.kf));
      pn.xlabel = "w [rad/s]";
      pn.ylabel = "Lambda [-]";
      pn.logx = !grid.linear;
      pn.legend = plot::LegendPosition::kBottomLeft;
      // The absolutely stable band [w1, w2] (w1 = 0 without an early crossing), shaded.
      if (b.band != Band::kEmpty) {
        const double lo = b.early_crossing && std::isfinite(b.w1) ? b.w1 : w.front();
        const double hi = b.band == Band::kUnbounded || !std::isfinite(b.w2) ? w.back() : b.w2;
        pn.spans.push_back({lo, hi,
                            b.band == Band::kUnbounded
                                ? std::string("stable band: every w")
                                : fmt::format("stable band [{}, {}] rad/s", format_number(b.early_crossing ? b.w1 : 0, 4),
                                              format_number(b.w2, 4)),
                            4});
      }
      pn.series.push_back({"Lambda_min envelope (4.20)", w, lmin, false, true, 3, 1.2});
      pn.series.push_back({"Lambda (4.15)", w, lam, false, false, 2, 1.5});
      pn.hlines.push_back(0.0);
      if (b.early_crossing) pn.markers.push_back({b.w1, 0.0, fmt::format("w1 = {} rad/s", format_number(b.w1, 4)), true});
      if (std::isfinite(b.w2)) pn.markers.push_back({b.w2, 0.0, fmt::format("w2 = {} rad/s", format_number(b.w2, 4)), true});
      if (std::isfinite(b.w2_envelope))
        pn.markers.push_back({b.w2_envelope, 0.0, fmt::format("w2 env = {} rad/s", format_number(b.w2_envelope, 4))});
      plot::Figure f;
      f.title = fmt::format("stability at d = {} s: {} band{}", format_number(p.d), to_string(b.band),
                            b.band == Band::kEmpty || b.early_crossing ? " (NOT absolutely stable from w = 0)" : "");
      f.panels = {pn};
      f.panel_height_px = 520;
      plot::save(f, plot_file);
    }
  }

  int run_hybrid() {
    HybridMatrix h = load_hybrid_file(hybrid_file);
    GridOptions g;
    g.wmin = grid.wmin;
    g.wmax = grid.wmax;
    HybridStability r = analyze_hybrid(h, g);
    if (json) {
      Json j;
      j["model"] = "hybrid";
      json_echo(j, {{"hybrid", hybrid_file}, {"wmin", grid.wmin > 0 ? Json(grid.wmin) : Json(nullptr)},
                    {"wmax", grid.wmax > 0 ? Json(grid.wmax) : Json(nullptr)}},
                {{"w1", "rad/s"}, {"w2", "rad/s"}, {"w2_envelope", "rad/s"}, {"grid", "rad/s"}, {"wmin", "rad/s"},
                 {"wmax", "rad/s"}},
                false);
      j["pole_conditions"] = r.poles.ok;
      if (!r.poles.ok) j["pole_conditions_reason"] = r.poles.reason;
      j["w1"] = json_number(r.w1);
      j["w2"] = json_number(r.w2);
      j["w2_envelope"] = json_number(r.w2_envelope);
      j["envelope_conservative"] = std::isfinite(r.w2_envelope) ? Json(r.envelope_conservative) : Json(nullptr);
      j["band"] = to_string(r.band);
      j["ks_bound"] = nullptr;
      j["early_crossing"] = nullptr;
      j["grid"] = {{"wmin", r.wmin}, {"wmax", r.wmax}};
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("General Llewellyn analysis (corrected 4.12) of {}\n", hybrid_file);
      fmt::print("  pole conditions      {}\n", r.poles.ok ? "hold" : "FAIL: " + r.poles.reason);
      fmt::print("  band                 {}\n", to_string(r.band));
      fmt::print("  w1                   {} rad/s\n", fmt_w(r.w1));
      fmt::print("  w2                   {} rad/s{}\n", fmt_w(r.w2),
                 r.band == Band::kUnbounded ? fmt::format(" (no crossing up to wmax = {:.6g})", r.wmax) : "");
      fmt::print("  w2_envelope          {} rad/s   envelope conservative: {}\n", fmt_w(r.w2_envelope),
                 !std::isfinite(r.w2_envelope) ? "not applicable (the envelope never reaches 0: it certifies no band)"
                 : r.envelope_conservative     ? "yes"
                                               : "NO");
      fmt::print("  scanned              [{:.6g}, {:.6g}] rad/s\n", r.wmin, r.wmax);
    }
    if (!curve_file.empty() || !plot_file.empty()) {
      double hi = std::isfinite(r.w2) ? 3 * r.w2 : r.wmax;
      std::vector<double> w = default_grid(h.max_delay(), hi);
      std::vector<double> eta(w.size()), env(w.size());
      for (std::size_t i = 0; i < w.size(); ++i) {
        eta[i] = llewellyn_eta(h, w[i]);
        env[i] = llewellyn_envelope(h, w[i]);
      }
      if (!curve_file.empty()) {
        AtomicOutputFile f(curve_file, {hybrid_file});
        f.stream() << "w,Lambda,Lambda_min\n";
        for (std::size_t i = 0; i < w.size(); ++i)
          f.stream() << csv_row({csv_number(w[i]), csv_number(eta[i]), csv_number(env[i])}) << "\n";
        f.commit();
      }
      if (!plot_file.empty()) {
        plot::Panel pn;
        pn.title = "Llewellyn test function eta(w)";
        pn.xlabel = "w [rad/s]";
        pn.ylabel = "eta";
        pn.logx = !grid.linear;
        pn.series.push_back({"eta (4.12)", w, eta});
        pn.series.push_back({"envelope", w, env, false, true});
        pn.hlines.push_back(0.0);
        if (std::isfinite(r.w2)) pn.markers.push_back({r.w2, 0.0, "w2"});
        plot::save(pn, plot_file);
      }
    }
    return r.band == Band::kEmpty || r.w1 > 0 ? static_cast<int>(ExitCode::kNegativeVerdict) : 0;
  }
};

// ---------------------------------------------------------------------------------- transparency
struct TransparencyCmd {
  SystemOptions sys;
  std::string hybrid_file, curve_file, plot_file, frd_file;
  GridFlags grid;
  Environment env;
  bool json = false;

  int run() {
    check_plot_extension(plot_file);
    HybridMatrix h;
    double kp = 1, kf = 1;
    std::vector<std::string> inputs;
    PffParams pff;
    if (!hybrid_file.empty()) {
      h = load_hybrid_file(hybrid_file);
      inputs.push_back(hybrid_file);
    } else {
      PffParams p = sys.resolve({"bm", "ms", "bs", "ks", "kp", "kf"});
      pff = p;
      h = HybridMatrix::from_pff(p);
      kp = p.kp;
      kf = p.kf;
      inputs.push_back(sys.system_file);
    }
    if (!(env.be >= 0) || !(env.ke >= 0) || env.be + env.ke == 0)
      throw UsageError("--be and --ke must be >= 0 and not both zero");
    std::vector<double> w = grid.grid(0.1, 1e3, 2000);
    const double zw = z_width(h, w);
    const TransparencyResponse resp = transparency_response(h, env, w);
    std::vector<double> zt(w.size()), ztp(w.size()), zmax(w.size()), zmin(w.size()), ze(w.size()), kt(w.size()),
        ktp(w.size());
    double dev_zt = 0, dev_kt = 0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const cplx z = resp.zt[i];
      const cplx k = resp.kt[i];
      zt[i] = std::abs(z);
      ztp[i] = std::arg(z) * 180 / std::numbers::pi;
      zmax[i] = std::abs(resp.zt_max[i]);
      zmin[i] = std::abs(resp.zt_min[i]);
      ze[i] = std::abs(resp.ze[i]);
      kt[i] = std::abs(k);
      ktp[i] = std::arg(k) * 180 / std::numbers::pi;
      dev_zt = std::max(dev_zt, std::fabs(20 * std::log10(zt[i] / (kp * kf * ze[i]))));
      dev_kt = std::max(dev_kt, std::fabs(20 * std::log10(kt[i] / kf)));
    }
    // Parameters whose impedances leave the double range give NaN figures: refuse them (exit 2)
    // rather than print NaN (an infinite deviation, e.g. |Kt| = 0 for kf = 0, is a valid answer).
    {
      bool ok = !std::isnan(zw) && !std::isnan(dev_zt) && !std::isnan(dev_kt);
      for (std::size_t i = 0; i < w.size() && ok; ++i)
        ok = !std::isnan(zt[i]) && !std::isnan(ztp[i]) && !std::isnan(zmax[i]) && !std::isnan(zmin[i]) &&
             !std::isnan(kt[i]) && !std::isnan(ktp[i]);
      if (!ok)
        throw UsageError(fmt::format(
            "cannot evaluate the transparency in double precision: |Zt|, |Zt,max|, |Zt,min| or |Kt| over- or "
            "underflows on [{:.3g}, {:.3g}] rad/s for these parameters ({}--be, --ke)",
            w.front(), w.back(), hybrid_file.empty() ? "--bm, --ms, --bs, --ks, --kp, --kf, " : "--hybrid, "));
    }
    if (json) {
      Json j;
      j["model"] = hybrid_file.empty() ? "pff" : "hybrid";
      Json par = hybrid_file.empty() ? pff_to_json(pff) : Json{{"hybrid", hybrid_file}};
      if (hybrid_file.empty()) par.erase("delay");  // Zt and Kt of (4.28), (4.31) are delay-free
      par["be"] = env.be;
      par["ke"] = env.ke;
      par["wmin"] = w.front();
      par["wmax"] = w.back();
      par["points"] = w.size();
      par["linear"] = grid.linear;
      json_echo(j, par,
                {{"be", "N s/m"}, {"ke", "N/m"}, {"wmin", "rad/s"}, {"wmax", "rad/s"}, {"z_width", "decades"},
                 {"zt_deviation_db_max", "dB"}, {"kt_deviation_db_max", "dB"}},
                hybrid_file.empty());
      if (!frd_file.empty()) j["frd"] = frd_file;
      j["z_width"] = zw;
      j["z_width_units"] = "decades (log10 of |Zt,max| / |Zt,min|, averaged over w)";
      j["wmin"] = w.front();
      j["wmax"] = w.back();
      j["environment"] = {{"be", env.be}, {"ke", env.ke}};
      j["zt_deviation_db_max"] = dev_zt;
      j["kt_deviation_db_max"] = dev_kt;
      j["ideal"] = "Zt = kp kf Ze, Kt = kf";
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("Transparency (thesis 4.3) for Ze = {} + {}/s over [{:.6g}, {:.6g}] rad/s\n", env.be, env.ke,
                 w.front(), w.back());
      fmt::print("  Z-width (2.1)                 {:.6g} decades\n", zw);
      fmt::print("  max |Zt / (kp kf Ze)|         {:.4g} dB   (0 dB = ideal transparency)\n", dev_zt);
      fmt::print("  max |Kt / kf|                 {:.4g} dB   (0 dB = ideal force fidelity)\n", dev_kt);
    }
    if (!curve_file.empty()) {
      AtomicOutputFile f(curve_file, inputs);
      f.stream() << "w,Zt_mag,Zt_phase_deg,Zt_max_mag,Zt_min_mag,Ze_mag,Kt_mag,Kt_phase_deg\n";
      for (std::size_t i = 0; i < w.size(); ++i)
        f.stream() << csv_row({csv_number(w[i]), csv_number(zt[i]), csv_number(ztp[i]), csv_number(zmax[i]),
                               csv_number(zmin[i]), csv_number(ze[i]), csv_number(kt[i]), csv_number(ktp[i])})
                   << "\n";
      f.commit();
    }
    // Zt(jw) and the other responses in identify actuator's --frd format (lib/core frd.hpp).
    if (!frd_file.empty()) write_frd_file(frd_file, {to_frd(resp)}, inputs);
    if (!plot_file.empty()) {
      std::vector<double> ideal(w.size()), ktdb(w.size()), kf_db(w.size(), 20 * std::log10(kf));
      for (std::size_t i = 0; i < w.size(); ++i) {
        ideal[i] = kp * kf * ze[i];
        ktdb[i] = 20 * std::log10(kt[i]);
      }
      using plot::format_number;
      const std::string env_text = fmt::format("Ze = {} + {}/s", format_number(env.be), format_number(env.ke));
      plot::Panel a;
      a.title = fmt::format("Transmitted impedance (Fig. 4.12), {}, kp = {}, kf = {}", env_text, format_number(kp),
                            format_number(kf));
      a.xlabel = "w [rad/s]";
      a.ylabel = "|Z| [N s/m]";
      a.logx = a.logy = !grid.linear;
      a.legend = plot::LegendPosition::kTopRight;
      a.series.push_back({"|Zt,max|", w, zmax, false, true, 4, 1.2});
      a.series.push_back({"|Zt,min|", w, zmin, false, true, 5, 1.2});
      a.series.push_back({"ideal kp kf |Ze|", w, ideal, false, true, 1, 1.2});
      a.series.push_back({"|Zt|", w, zt, false, false, 2, 1.8});
      plot::Panel b;
      b.title = fmt::format("Force fidelity (Fig. 4.13), kf = {}", format_number(kf));
      b.xlabel = "w [rad/s]";
      b.ylabel = "|Kt| [dB]";
      b.logx = !grid.linear;
      b.series.push_back({"ideal kf", w, kf_db, false, true, 1, 1.2});
      b.series.push_back({"|Kt|", w, ktdb, false, false, 2, 1.8});
      // Nyquist of Zt(jw): Re against Im over the grid, with the ideal kp kf Ze and decade marks.
      plot::Panel n;
      n.title = fmt::format("Nyquist of Zt(jw), w in [{}, {}] rad/s", format_number(w.front()), format_number(w.back()));
      n.xlabel = "Re Zt [N s/m]";
      n.ylabel = "Im Zt [N s/m]";
      n.legend = plot::LegendPosition::kBottomRight;
      plot::Series re_im{"Zt", {}, {}, false, false, 2, 1.8}, ideal_ri{"ideal kp kf Ze", {}, {}, false, true, 1, 1.2};
      for (std::size_t i = 0; i < w.size(); ++i) {
        const cplx z = transmitted_impedance(h, env, w[i]), zi = kp * kf * env.at(w[i]);
        re_im.x.push_back(z.real());
        re_im.y.push_back(z.imag());
        ideal_ri.x.push_back(zi.real());
        ideal_ri.y.push_back(zi.imag());
      }
      // Limits from Zt alone (the ideal kp kf Ze runs off to -i infinity as w -> 0; it is clipped).
      double xl = 0, xh = 0, yl = 0, yh = 0;
      for (std::size_t i = 0; i < re_im.x.size(); ++i) {
        xl = std::min(xl, re_im.x[i]), xh = std::max(xh, re_im.x[i]);
        yl = std::min(yl, re_im.y[i]), yh = std::max(yh, re_im.y[i]);
      }
      if (xh > xl && yh > yl) {
        n.xlim = std::make_pair(xl - 0.05 * (xh - xl), xh + 0.05 * (xh - xl));
        n.ylim = std::make_pair(yl - 0.05 * (yh - yl), yh + 0.05 * (yh - yl));
      }
      n.equal_aspect = true;
      n.series = {ideal_ri, re_im};
      for (double dec = std::pow(10.0, std::ceil(std::log10(w.front()))); dec <= w.back() * (1 + 1e-12); dec *= 10) {
        const cplx z = transmitted_impedance(h, env, dec);
        n.markers.push_back({z.real(), z.imag(), fmt::format("w = {}", format_number(dec))});
      }
      plot::Figure f;
      f.title = fmt::format("transparency: Z-width {} decades, max |Zt / (kp kf Ze)| = {} dB", format_number(zw, 4),
                            format_number(dev_zt, 3));
      f.panels = {a, b, n};
      f.panel_height_px = 420;
      plot::save(f, plot_file);
    }
    return 0;
  }
};

// ------------------------------------------------------------------------------------ passivity
struct PassivityCmd {
  SystemOptions sys;
  std::string hybrid_file;
  GridFlags grid;
  double b0 = 1.0;
  bool json = false;

  int run() {
    HybridMatrix h;
    PffParams pff;
    if (!hybrid_file.empty()) h = load_hybrid_file(hybrid_file);
    else h = HybridMatrix::from_pff(pff = sys.resolve({"bm", "ms", "bs", "ks", "kp", "kf", "delay"}));
    if (!(b0 > 0) || !std::isfinite(b0)) throw UsageError("--b0 must be > 0");
    GridOptions g;
    g.wmin = grid.wmin;
    g.wmax = grid.wmax;
    PassivityResult r = analyze_passivity(h, b0, g);
    if (std::isnan(r.raisbeck_worst_value) || std::isnan(r.scattering_norm) || !std::isfinite(r.raisbeck_worst_w) ||
        !std::isfinite(r.scattering_worst_w))
      throw UsageError(fmt::format("cannot evaluate passivity in double precision for these parameters ({}): the "
                                   "hybrid matrix over- or underflows on the grid",
                                   hybrid_file.empty() ? "--bm, --ms, --bs, --ks, --kp, --kf, --delay" : "--hybrid"));
    if (json) {
      Json j;
      j["model"] = hybrid_file.empty() ? "pff" : "hybrid";
      Json par = hybrid_file.empty() ? pff_to_json(pff) : Json{{"hybrid", hybrid_file}};
      par["b0"] = b0;
      par["wmin"] = grid.wmin > 0 ? Json(grid.wmin) : Json(nullptr);
      par["wmax"] = grid.wmax > 0 ? Json(grid.wmax) : Json(nullptr);
      json_echo(j, par,
                {{"b0", "N s/m"}, {"raisbeck_worst_w", "rad/s"}, {"scattering_worst_w", "rad/s"},
                 {"scattering_norm", "-"}, {"grid", "rad/s"}, {"wmin", "rad/s"}, {"wmax", "rad/s"}},
                hybrid_file.empty());
      j["passive"] = r.passive;
      j["pole_conditions"] = r.poles.ok;
      if (!r.poles.ok) j["pole_conditions_reason"] = r.poles.reason;
      j["raisbeck"] = r.raisbeck_ok;
      j["raisbeck_worst_w"] = r.raisbeck_worst_w;
      j["raisbeck_worst_value"] = r.raisbeck_worst_value;
      j["scattering_norm"] = json_number(r.scattering_norm);
      j["scattering_worst_w"] = r.scattering_worst_w;
      j["b0"] = b0;
      j["grid"] = {{"wmin", r.wmin}, {"wmax", r.wmax}};
      std::cout << j.dump(2) << "\n";
    } else {
      fmt::print("Passivity (Raisbeck, corrected 4.11; scattering 4.13 with b0 = {} N s/m)\n", b0);
      fmt::print("  verdict              {}\n", r.passive ? "passive" : "NOT passive");
      fmt::print("  pole conditions      {}\n", r.poles.ok ? "hold" : "FAIL: " + r.poles.reason);
      fmt::print("  Raisbeck worst       {:.6g} at w = {:.6g} rad/s\n", r.raisbeck_worst_value, r.raisbeck_worst_w);
      fmt::print("  ||S||_inf            {:.6g} at w = {:.6g} rad/s ({} 1)\n", r.scattering_norm, r.scattering_worst_w,
                 r.scattering_norm <= 1 + 1e-9 ? "<=" : ">");
      fmt::print("  scanned              [{:.6g}, {:.6g}] rad/s\n", r.wmin, r.wmax);
    }
    return r.passive ? 0 : static_cast<int>(ExitCode::kNegativeVerdict);
  }
};

// ---------------------------------------------------------------------------------------- sweep
// --shard auto: the shard of this task of a Slurm job array (sbatch --array=A-B[:S], docs/slurm.md).
// Task ids run A, A + S, ..., B (SLURM_ARRAY_TASK_MIN/_MAX/_STEP, any A: ids need not start at 0 or
// 1); the task with id A + (K - 1) S computes shard K of N = SLURM_ARRAY_TASK_COUNT. An array given
// as a list (--array=1,5,9) has no such order: refused, as is a task id outside the range.
std::pair<std::size_t, std::size_t> slurm_shard() {
  auto var = [](const char* name, bool required) -> long long {
    const char* v = std::getenv(name);
    if (!v || !*v) {
      if (!required) return -1;
      throw UsageError(fmt::format("--shard auto: {} is not set (run inside a Slurm job array: "
                                   "sbatch --array=1-N, docs/slurm.md; elsewhere give --shard K/N)", name));
    }
    char* end = nullptr;
    errno = 0;
    const long long x = std::strtoll(v, &end, 10);
    if (errno || end == v || *end || x < 0)
      throw UsageError(fmt::format("--shard auto: {}='{}' is not a non-negative integer", name, v));
    return x;
  };
  const long long id = var("SLURM_ARRAY_TASK_ID", true), count = var("SLURM_ARRAY_TASK_COUNT", true);
  const long long min = var("SLURM_ARRAY_TASK_MIN", true), max = var("SLURM_ARRAY_TASK_MAX", false);
  long long step = var("SLURM_ARRAY_TASK_STEP", false);
  if (step <= 0) step = 1;
  if (count == 0) throw UsageError("--shard auto: SLURM_ARRAY_TASK_COUNT is 0");
  if (max >= 0 && max != min + (count - 1) * step)
    throw UsageError(fmt::format("--shard auto: the job array is not a range (SLURM_ARRAY_TASK_MIN={}, _MAX={}, _STEP={}, "
                                 "_COUNT={}): give it as --array=A-B or A-B:S, or use --shard K/N",
                                 min, max, step, count));
  if (id < min || (id - min) % step != 0 || (id - min) / step >= count)
    throw UsageError(fmt::format("--shard auto: SLURM_ARRAY_TASK_ID={} is not one of the array's {} tasks {}, {}, ... "
                                 "(SLURM_ARRAY_TASK_MIN={}, _STEP={})",
                                 id, count, min, min + step, min, step));
  return {static_cast<std::size_t>((id - min) / step + 1), static_cast<std::size_t>(count)};
}

struct SweepCmd {
  SystemOptions sys;
  std::vector<std::string> vary;
  std::string out_file, format, shard = "1/1", plot_file;
  int threads = 0;
  bool quiet = false;

  int run() {
    check_plot_extension(plot_file);
    if (vary.empty()) throw UsageError("--vary NAME=START:STOP:COUNT[:log] is required (repeatable)");
    const std::vector<std::string> names{"mm", "bm", "km", "ms", "bs", "ks", "kp", "kf", "delay"};
    struct Axis {
      int index;
      std::vector<double> values;
      bool log;
    };
    std::vector<Axis> axes;
    std::vector<std::string> varied;
    for (const auto& v : vary) {
      auto eq = v.find('=');
      if (eq == std::string::npos) throw UsageError(fmt::format("--vary '{}': expected NAME=START:STOP:COUNT[:log]", v));
      std::string name = v.substr(0, eq);
      auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end())
        throw UsageError(fmt::format("--vary '{}': unknown parameter '{}' (one of mm bm km ms bs ks kp kf delay)", v, name));
      if (std::find(varied.begin(), varied.end(), name) != varied.end())
        throw UsageError(fmt::format("--vary: parameter '{}' given twice", name));
      varied.push_back(name);
      RangeSpec r = parse_range(v.substr(eq + 1), "--vary " + name);
      axes.push_back({static_cast<int>(it - names.begin()), r.values(), r.log});
    }
    std::map<std::string, double> fill;
    for (std::size_t i = 0; i < axes.size(); ++i) fill[varied[i]] = axes[i].values.front();
    network::PffParams base = sys.resolve(
        [&] {
          std::vector<std::string> req;
          for (const char* k : {"bm", "ms", "bs", "ks", "kp", "kf", "delay"})
            if (std::find(varied.begin(), varied.end(), k) == varied.end()) req.push_back(k);
          return req;
        }(),
        fill);
    auto set = [](network::PffParams& p, int idx, double v) {
      double* f[9] = {&p.mm, &p.bm, &p.km, &p.ms, &p.bs, &p.ks, &p.kp, &p.kf, &p.d};
      *f[idx] = v;
    };
    // Validate the ranges' end points (the constraints are intervals, so the end points suffice).
    for (const auto& a : axes)
      for (double v : {a.values.front(), a.values.back()}) {
        network::PffParams p = base;
        set(p, a.index, v);
        if (std::string e = p.validate(); !e.empty()) throw UsageError("--vary: " + e);
      }
    // Bounded work: every corner of the swept box must be analysable in double precision (the
    // curve's scales are monomials in the parameters, so their extremes lie at the corners).
    for (std::size_t corner = 0; corner < (std::size_t{1} << axes.size()); ++corner) {
      network::PffParams p = base;
      for (std::size_t k = 0; k < axes.size(); ++k)
        set(p, axes[k].index, (corner >> k) & 1 ? axes[k].values.back() : axes[k].values.front());
      if (std::string e = network::pff_range_check(p); !e.empty()) throw UsageError("--vary: " + e);
    }
    std::size_t total = 1;
    for (const auto& a : axes) {
      if (total > 10'000'000'000ull / a.values.size()) throw UsageError("--vary: more than 1e10 points");
      total *= a.values.size();
    }
    // --shard K/N, or auto: K/N of a Slurm job array's task
    std::size_t K = 1, N = 1;
    if (shard == "auto") {
      std::tie(K, N) = slurm_shard();
    } else if (char end = 0; std::sscanf(shard.c_str(), "%zu/%zu%c", &K, &N, &end) != 2 || N == 0 || K == 0 || K > N) {
      throw UsageError(fmt::format("--shard '{}': expected K/N with 1 <= K <= N, or auto", shard));
    }
    const std::size_t first = (K - 1) * total / N, last = K * total / N;
    // --plot: a heat map of w2 over the two parameters that take more than one value.
    std::vector<std::size_t> map_axes;
    for (std::size_t k = 0; k < axes.size(); ++k)
      if (axes[k].values.size() > 1) map_axes.push_back(k);
    if (!plot_file.empty()) {
      if (map_axes.size() != 2)
        throw UsageError(fmt::format("--plot: a heat map needs exactly two varied parameters (--vary with COUNT > 1), "
                                     "this sweep varies {}", map_axes.size()));
      if (N != 1) throw UsageError("--plot needs the whole sweep: it cannot be combined with --shard");
      if (total > plot::kMaxHeatMapCells)
        throw UsageError(fmt::format("--plot: {} points, a heat map draws at most {}", total, plot::kMaxHeatMapCells));
    }
    std::vector<double> map_w2(plot_file.empty() ? 0 : total);
    std::vector<char> map_stable(plot_file.empty() ? 0 : total);
    std::string fmtname = format;
    if (fmtname.empty())
      fmtname = (out_file.size() >= 6 && out_file.substr(out_file.size() - 6) == ".jsonl") ? "jsonl" : "csv";
    if (fmtname != "csv" && fmtname != "jsonl") throw UsageError("--format must be csv or jsonl");

    std::unique_ptr<AtomicOutputFile> file;
    std::ostream* os = &std::cout;
    if (!out_file.empty()) {
      // Refuse up front a sweep whose output cannot fit on the disk (a row is about 180 bytes in
      // CSV, 360 in JSON lines), rather than failing hours later with a full file system.
      const double row_bytes = fmtname == "csv" ? 180.0 : 360.0;
      const double need = row_bytes * static_cast<double>(last - first);
      std::error_code ec;
      const std::filesystem::path dir = std::filesystem::absolute(out_file).parent_path();
      const auto space = std::filesystem::space(dir, ec);
      if (!ec && need > static_cast<double>(space.available))
        throw UsageError(fmt::format("{} points need about {:.3g} GB for {}, but {} has {:.3g} GB free "
                                     "(split it with --shard K/N or narrow --vary)",
                                     last - first, need / 1e9, out_file, dir.string(),
                                     static_cast<double>(space.available) / 1e9));
      file = std::make_unique<AtomicOutputFile>(out_file, std::vector<std::string>{sys.system_file});
      os = &file->stream();
    }
    if (fmtname == "csv" && K == 1)
      *os << "mm,bm,km,ms,bs,ks,kp,kf,delay,w1,w2,w2_envelope,ks_bound,early_crossing,envelope_conservative,band,"
             "stable_from_zero\n";

    // A CSV number: shortest round-trip double, infinite = empty cell.
    auto num = [](std::string& buf, double v) {
      if (std::isfinite(v)) {
        char tmp[40];
        buf.append(tmp, fmt::format_to(tmp, FMT_COMPILE("{}"), v));
      }
      buf += ',';
    };
    // The parameters' CSV cells, formatted once (a row's nine parameter cells are the fixed values
    // and values of the axes): cell[i][j], j the axis value's index for a varied parameter, else 0.
    std::array<std::vector<std::string>, 9> cell;
    std::array<int, 9> axis_of;
    axis_of.fill(-1);
    if (fmtname == "csv") {
      const double fixed[9] = {base.mm, base.bm, base.km, base.ms, base.bs, base.ks, base.kp, base.kf, base.d};
      for (std::size_t k = 0; k < axes.size(); ++k) axis_of[static_cast<std::size_t>(axes[k].index)] = static_cast<int>(k);
      for (std::size_t i = 0; i < 9; ++i) {
        if (axis_of[i] < 0) {
          cell[i].emplace_back();
          num(cell[i].back(), fixed[i]);
        } else {
          for (double v : axes[static_cast<std::size_t>(axis_of[i])].values) {
            cell[i].emplace_back();
            num(cell[i].back(), v);
          }
        }
      }
    }
    const unsigned nt = threads > 0 ? static_cast<unsigned>(threads) : std::max(1u, std::thread::hardware_concurrency());
    constexpr std::size_t kBlock = 1 << 14;
    std::vector<std::string> chunks(nt);
    std::vector<std::string> range_errors(nt);  // first point per thread that cannot be analysed
    const auto t0 = std::chrono::steady_clock::now();
    auto last_report = t0;
    const bool show = !quiet && ::isatty(2);
    for (std::size_t start = first; start < last; start += kBlock * nt) {
      check_interrupted();
      std::vector<std::thread> pool;
      for (unsigned t = 0; t < nt; ++t) {
        const std::size_t lo = start + t * kBlock;
        const std::size_t hi = std::min(last, lo + kBlock);
        chunks[t].clear();
        if (lo >= hi) continue;
        pool.emplace_back([&, lo, hi, t] {
          std::string& buf = chunks[t];
          buf.reserve((hi - lo) * 160);
          std::array<std::size_t, 9> at{};  // the point's index along each axis
          for (std::size_t idx = lo; idx < hi; ++idx) {
            network::PffParams p = base;
            std::size_t rem = idx;
            for (std::size_t k = axes.size(); k-- > 0;) {
              const std::size_t n = axes[k].values.size();
              at[k] = rem % n;
              set(p, axes[k].index, axes[k].values[at[k]]);
              rem /= n;
            }
            const network::StabilityBand b = network::analyze_pff(p);
            if (b.range_error) {
              if (range_errors[t].empty()) range_errors[t] = network::pff_range_message(p, b.range_error);
              return;
            }
            const bool from_zero = stable_from_zero(b);
            if (!map_w2.empty()) {
              map_w2[idx] = b.w2;
              map_stable[idx] = from_zero;
            }
            if (fmtname == "csv") {
              // Direct formatting, the parameters' cells formatted once: the sweep's inner loop
              // must not be dominated by output.
              for (std::size_t i = 0; i < 9; ++i)
                buf += cell[i][axis_of[i] < 0 ? 0 : at[static_cast<std::size_t>(axis_of[i])]];
              for (double v : {b.w1, b.w2, b.w2_envelope, b.ks_bound}) num(buf, v);
              // Booleans as in the JSON lines: true/false, not applicable = empty cell (JSON null).
              buf += b.early_crossing ? "true," : "false,";
              buf += !std::isfinite(b.w2_envelope) ? "," : b.envelope_conservative ? "true," : "false,";
              buf += network::to_string(b.band);
              buf += from_zero ? ",true" : ",false";
            } else {
              Json j = pff_to_json(p);
              j["w1"] = json_number(b.w1);
              j["w2"] = json_number(b.w2);
              j["w2_envelope"] = json_number(b.w2_envelope);
              j["ks_bound"] = json_number(b.ks_bound);
              j["early_crossing"] = b.early_crossing;
              j["envelope_conservative"] =
                  std::isfinite(b.w2_envelope) ? Json(b.envelope_conservative) : Json(nullptr);
              j["band"] = network::to_string(b.band);
              j["stable_from_zero"] = from_zero;
              buf += j.dump();
            }
            buf += '\n';
          }
        });
      }
      for (auto& th : pool) th.join();
      for (const auto& e : range_errors)
        if (!e.empty()) throw UsageError("--vary: a point of the sweep: " + e);
      for (const auto& c : chunks) *os << c;
      const auto now = std::chrono::steady_clock::now();
      if (show && now - last_report > std::chrono::milliseconds(200)) {
        const double frac = double(std::min(last, start + kBlock * nt) - first) / double(last - first);
        const int bar = static_cast<int>(frac * 40);
        std::cerr << fmt::format("\r[{:<40}] {:5.1f}%", std::string(static_cast<std::size_t>(bar), '#'), 100 * frac)
                  << std::flush;
        last_report = now;
      }
    }
    if (show) std::cerr << "\r" << std::string(60, ' ') << "\r";
    os->flush();
    if (file) file->commit();
    if (!plot_file.empty()) {
      // The title names every parameter held fixed (not on the map's two axes), with its unit
      // (mm and km only when not 0).
      const double* f[9] = {&base.mm, &base.bm, &base.km, &base.ms, &base.bs, &base.ks, &base.kp, &base.kf, &base.d};
      static const char* const units[9] = {"kg", "N s/m", "N/m", "kg", "N s/m", "N/m", "", "", "s"};
      std::string fixed;
      for (int i = 0; i < 9; ++i) {
        if (i == axes[map_axes[0]].index || i == axes[map_axes[1]].index) continue;
        double v = *f[i];
        for (const auto& ax : axes)
          if (ax.index == i) v = ax.values.front();  // a --vary axis of one value
        if (v == 0.0 && (i == 0 || i == 2)) continue;  // mm, km = 0: not in the model (their default)
        fixed += fmt::format("{}{} = {}{}{}", fixed.empty() ? "" : ", ", names[static_cast<std::size_t>(i)],
                             plot::format_number(v), *units[i] ? " " : "", units[i]);
      }
      write_heat_map(axes[map_axes[0]], axes[map_axes[1]], names, map_w2, map_stable, fixed);
    }
    if (!quiet) {
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cerr << fmt::format("sweep: {} points (shard {}/{} of {}), {} threads, {:.3g} s\n", last - first, K, N,
                               total, nt, secs);
    }
    return 0;
  }

  // Stable from w = 0: no early crossing (4.18), the first band starts at w1 = 0 and is not empty
  // (unbounded for d = 0 counts).
  static bool stable_from_zero(const network::StabilityBand& b) {
    return !b.early_crossing && b.w1 == 0.0 && b.band != network::Band::kEmpty;
  }

  template <class Axis>
  void write_heat_map(const Axis& ax, const Axis& ay, const std::vector<std::string>& names,
                      const std::vector<double>& w2, const std::vector<char>& stable, const std::string& fixed) const {
    static const std::map<std::string, std::string> unit{{"mm", "kg"},     {"bm", "N s/m"}, {"km", "N/m"},
                                                         {"ms", "kg"},     {"bs", "N s/m"}, {"ks", "N/m"},
                                                         {"kp", "-"},      {"kf", "-"},     {"delay", "s"}};
    const std::string nx = names[static_cast<std::size_t>(ax.index)], ny = names[static_cast<std::size_t>(ay.index)];
    plot::HeatMap h;
    h.x = ax.values;
    h.y = ay.values;
    h.logx = ax.log;
    h.logy = ay.log;
    h.xlabel = fmt::format("{} [{}]", nx, unit.at(nx));
    h.ylabel = fmt::format("{} [{}]", ny, unit.at(ny));
    h.zlabel = "w2 [rad/s]";
    h.title = fmt::format("w2, white: unbounded; {}", fixed);  // short: the title must fit over the map
    h.z = w2;  // the only varied axes, first slowest: index i * ny + j
    plot::Series marked{"not stable from w = 0", {}, {}, true};
    marked.color = 1;
    for (std::size_t i = 0; i < h.x.size(); ++i)
      for (std::size_t j = 0; j < h.y.size(); ++j)
        if (!stable[i * h.y.size() + j]) {
          marked.x.push_back(h.x[i]);
          marked.y.push_back(h.y[j]);
        }
    if (!marked.x.empty()) h.overlay.push_back(marked);
    plot::save(h, plot_file);
  }
};

}  // namespace

void register_network_commands(CLI::App& root, Registry& reg) {
  {
    auto cmd = std::make_shared<StabilityCmd>();
    CLI::App* a = root.add_subcommand("stability", "Absolute stability band of the PF-F scheme under delay (Llewellyn, 4.2)");
    a->footer("Prints w1, w2 (first stable band, rad/s), the envelope crossing w2_envelope (4.22), ks_bound (4.19)\n"
              "and early_crossing. Exit 4 when the network is not absolutely stable from w = 0 (early crossing\n"
              "or empty band). Example:\n"
              "  teletune stability --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 0.1 --json");
    cmd->sys.add(a);
    a->add_option("--hybrid", cmd->hybrid_file, "General hybrid matrix JSON {H11..H22: {num, den, delay}} instead of PF-F");
    a->add_option("--curve", cmd->curve_file, "Write w, Lambda, Lambda_min to this CSV");
    a->add_option("--plot", cmd->plot_file, "Plot the curve with the crossings (PNG, SVG or PDF)");
    a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
    cmd->grid.add(a, "curve/scan");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
  {
    auto cmd = std::make_shared<TransparencyCmd>();
    CLI::App* a = root.add_subcommand("transparency", "Transmitted impedance, force fidelity and Z-width (4.3, 2.1)");
    a->footer("Example:\n  teletune transparency --system data/systems/thesis_sensitivity.json --be 100 --ke 6e5 --plot zt.png");
    cmd->sys.add(a);
    a->add_option("--hybrid", cmd->hybrid_file, "General hybrid matrix JSON instead of PF-F");
    a->add_option("--be", cmd->env.be, "Environment damping be [N s/m] (default 100)");
    a->add_option("--ke", cmd->env.ke, "Environment stiffness ke [N/m] (default 6e5)");
    a->add_option("--curve", cmd->curve_file, "Write |Zt|, phase, |Zt,max|, |Zt,min|, |Ze|, |Kt| against w to this CSV");
    a->add_option("--frd", cmd->frd_file,
                  "Write Zt(jw) (primary response) and Kt, Zt_max, Zt_min, Ze (named responses) for MATLAB frd / "
                  "python-control: .mat (MAT5) or CSV by the extension, the format of identify actuator --frd");
    a->add_option("--plot", cmd->plot_file, "Plot |Zt| and |Kt| and the Nyquist plot of Zt (PNG, SVG or PDF)");
    a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
    cmd->grid.add(a, "analysis (default 0.1 to 1000 rad/s, 2000 points)");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
  {
    auto cmd = std::make_shared<PassivityCmd>();
    CLI::App* a = root.add_subcommand("passivity", "Raisbeck passivity and scattering norm (4.11, 4.13)");
    a->footer("Exit 4 when the two-port is not passive. Example:\n"
              "  teletune passivity --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 1 --delay 0");
    cmd->sys.add(a);
    a->add_option("--hybrid", cmd->hybrid_file, "General hybrid matrix JSON instead of PF-F");
    a->add_option("--b0", cmd->b0, "Scattering normalisation b0 [N s/m] (default 1)");
    a->add_flag("--json", cmd->json, "Write the result as one JSON object on stdout");
    cmd->grid.add(a, "scan");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
  {
    auto cmd = std::make_shared<SweepCmd>();
    CLI::App* a = root.add_subcommand("sweep", "Batch sensitivity sweep of the stable band (Fig. 4.7-4.10)");
    a->footer("Evaluates the cartesian product of the --vary ranges (first --vary slowest) and writes one row per\n"
              "point: all parameters, w1, w2, w2_envelope, ks_bound, early_crossing, envelope_conservative, band,\n"
              "stable_from_zero (no early crossing, w1 = 0, band not empty). Infinite numbers are empty cells (JSON\n"
              "null); booleans are true/false in CSV and JSON alike, an envelope_conservative that does not apply\n"
              "(the envelope never reaches 0) is an empty cell (JSON null). --plot FILE draws w2 as a heat map\n"
              "over the two varied parameters (exactly two --vary with COUNT > 1; not with --shard).\n"
              "--shard K/N writes the K-th of N contiguous parts (only shard 1 writes the CSV header), so\n"
              "`cat shard1.csv shard2.csv ...` is the full sweep. --shard auto takes K/N from a Slurm job array\n"
              "(sbatch --array=A-B[:S]: task SLURM_ARRAY_TASK_ID = A + (K - 1) S of SLURM_ARRAY_TASK_COUNT = N;\n"
              "docs/slurm.md). Example:\n"
              "  teletune sweep --system data/systems/thesis_sensitivity.json --vary bs=1:100:50:log --vary delay=0.01:1:20 -o sweep.csv");
    cmd->sys.add(a);
    a->add_option("--vary", cmd->vary, "NAME=START:STOP:COUNT[:log], repeatable (NAME: mm bm km ms bs ks kp kf delay)");
    add_out_option(a, cmd->out_file, "Output file (default stdout); .jsonl selects JSON lines", "--output");
    a->add_option("--format", cmd->format, "csv or jsonl (default from the extension, else csv)");
    a->add_option("--plot", cmd->plot_file, "Heat map of w2 over the two varied parameters (PNG, SVG or PDF)");
    a->add_option("--threads", cmd->threads, "Worker threads (default: all cores)")->check(CLI::Range(1, 1024));
    a->add_option("--shard", cmd->shard, "K/N: compute only the K-th of N parts (default 1/1); auto: from Slurm's job array");
    a->add_flag("-q,--quiet", cmd->quiet, "No progress or summary on stderr");
    reg.push_back({a, [cmd] { return cmd->run(); }});
  }
}

}  // namespace teletune::cli
