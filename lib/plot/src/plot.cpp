#include "teletune/plot/plot.hpp"

#include <plplot.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"

namespace teletune::plot {
namespace {

// cmap0: 0 background (white), 1 foreground (black), 2.. palette (matplotlib's tab10).
constexpr int kPalette[][3] = {{31, 119, 180}, {214, 39, 40},  {44, 160, 44},  {255, 127, 14},
                               {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127},
                               {188, 189, 34},  {23, 190, 207}};
constexpr int kNPalette = 10;

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
};

double tx(double v, bool log) { return log ? (v > 0 ? std::log10(v) : std::nan("")) : v; }

// Legend on the right of the plot area.
// Default: outside the viewport, right of its top; `inside`: inside its top left corner.
void draw_legend(const std::vector<Series>& series, const std::vector<int>& colors, bool inside = false) {
  if (!series.empty()) {
    const int n = static_cast<int>(series.size());
    std::vector<PLINT> opt(n), tcol(n, 1), lcol(n), lsty(n), mcol(n), msc(n, 1), bcol(n, 0), bpat(n, 0);
    std::vector<PLFLT> lwid(n, 2.0), mscale(n, 1.0), bscale(n, 0.0), bwid(n, 0.0);
    std::vector<const char*> text(n), sym(n);
    std::vector<std::string> labels(n);
    for (int i = 0; i < n; ++i) {
      const auto& s = series[static_cast<std::size_t>(i)];
      opt[i] = s.points ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE;
      lcol[i] = mcol[i] = colors[static_cast<std::size_t>(i)];
      lsty[i] = s.dashed ? 3 : 1;
      labels[i] = s.label;
      text[i] = labels[i].c_str();
      sym[i] = "#(728)";
    }
    PLFLT lw, lh;
    pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             inside ? PL_POSITION_LEFT | PL_POSITION_INSIDE | PL_POSITION_TOP
                    : PL_POSITION_RIGHT | PL_POSITION_OUTSIDE | PL_POSITION_TOP,
             0.02, inside ? 0.02 : -0.25, 0.1, 0, 1, 1, 0, 0, n, opt.data(), 1.0, 0.7, 1.5, 0.0, tcol.data(), text.data(),
             bcol.data(), bpat.data(), bscale.data(), bwid.data(), lcol.data(), lsty.data(), lwid.data(),
             mcol.data(), mscale.data(), msc.data(), sym.data());
  }
}

void draw_panel(const Panel& p) {
  pladv(0);
  plvpor(0.09, 0.68, 0.14, 0.88);
  Range xr, yr;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      double x = tx(s.x[i], p.logx), y = tx(s.y[i], p.logy);
      if (std::isfinite(x) && std::isfinite(y)) {
        xr.add(x);
        yr.add(y);
      }
    }
  for (double h : p.hlines) yr.add(tx(h, p.logy));
  for (double v : p.vlines) xr.add(tx(v, p.logx));
  for (const auto& m : p.markers) {
    xr.add(tx(m.x, p.logx));
    yr.add(tx(m.y, p.logy));
  }
  if (!xr.valid()) xr = {0, 1};
  if (!yr.valid()) yr = {0, 1};
  if (xr.hi - xr.lo <= 0) { xr.lo -= 0.5; xr.hi += 0.5; }
  if (yr.hi - yr.lo <= 0) { yr.lo -= 0.5; yr.hi += 0.5; }
  double ypad = 0.05 * (yr.hi - yr.lo);
  plwind(xr.lo, xr.hi, yr.lo - ypad, yr.hi + ypad);
  plcol0(1);
  plschr(0, 0.8);
  std::string xopt = p.logx ? "bcnstlg" : "bcnstg";
  std::string yopt = p.logy ? "bcnstlvg" : "bcnstvg";
  plbox(xopt.c_str(), 0.0, 0, yopt.c_str(), 0.0, 0);
  pllab(p.xlabel.c_str(), p.ylabel.c_str(), p.title.c_str());

  plwidth(1.0);
  pllsty(2);
  for (double h : p.hlines) {
    double y = tx(h, p.logy);
    if (!std::isfinite(y)) continue;
    PLFLT xs[2] = {xr.lo, xr.hi}, ys[2] = {y, y};
    plcol0(1);
    plline(2, xs, ys);
  }
  for (double v : p.vlines) {
    double x = tx(v, p.logx);
    if (!std::isfinite(x)) continue;
    PLFLT xs[2] = {x, x}, ys[2] = {yr.lo - ypad, yr.hi + ypad};
    plcol0(1);
    plline(2, xs, ys);
  }
  pllsty(1);

  std::vector<int> colors;
  int next = 0;
  for (const auto& s : p.series) {
    int c = s.color >= 0 ? s.color : 2 + (next++ % kNPalette);
    colors.push_back(c);
    std::vector<PLFLT> xs, ys;
    auto flush = [&] {
      if (xs.empty()) return;
      plcol0(c);
      if (s.points) {
        plpoin(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), 17);
      } else {
        pllsty(s.dashed ? 3 : 1);
        plwidth(2.0);
        plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
        pllsty(1);
        plwidth(1.0);
      }
      xs.clear();
      ys.clear();
    };
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      double x = tx(s.x[i], p.logx), y = tx(s.y[i], p.logy);
      if (std::isfinite(x) && std::isfinite(y)) {
        xs.push_back(x);
        ys.push_back(y);
      } else {
        flush();  // a gap for undefined points
      }
    }
    flush();
  }
  for (const auto& m : p.markers) {
    double x = tx(m.x, p.logx), y = tx(m.y, p.logy);
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    plcol0(1);
    PLFLT xs[1] = {x}, ys[1] = {y};
    plssym(0, 1.5);
    plpoin(1, xs, ys, 4);
    plschr(0, 0.7);
    plptex(x, y + (0.04 + 0.05 * static_cast<double>(&m - p.markers.data())) * (yr.hi - yr.lo), 0, 0, 0.5, m.label.c_str());
    plschr(0, 0.8);
  }

  draw_legend(p.series, colors);
}

// Opens a cairo stream on a temporary file next to `path` (the device from its extension) and
// returns the temporary's name; finish() publishes it under `path`.
std::string open_stream(const std::string& path, int width_px, int height_px, int npanels) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const char* dev = nullptr;
  if (ext == ".png") dev = "pngcairo";
  else if (ext == ".svg") dev = "svgcairo";
  else throw UsageError(fmt::format("--plot {}: unknown plot format '{}' (expected .png or .svg)", path, ext));
  std::string tmp = fmt::format("{}.tmp-{}{}", path, static_cast<long>(::getpid()), ext);
  create_temporary_output(tmp);  // removed by the CLI's interrupt watchdog if it ends the process
  plsstrm(0);
  plsdev(dev);
  plsfnam(tmp.c_str());
  std::string geom = fmt::format("{}x{}", width_px, height_px);
  plsetopt("geometry", geom.c_str());
  plscolbg(255, 255, 255);
  plscol0(1, 0, 0, 0);
  for (int i = 0; i < kNPalette; ++i) plscol0(2 + i, kPalette[i][0], kPalette[i][1], kPalette[i][2]);
  plstar(1, npanels);
  plfontld(1);
  return tmp;
}

void finish(const std::string& tmp, const std::string& path) {
  plend();
  std::error_code ec;
  if (!std::filesystem::exists(tmp, ec) || std::filesystem::file_size(tmp, ec) == 0) {
    std::remove(tmp.c_str());
    forget_temporary_output(tmp);
    throw Error(ExitCode::kComputationFailure, fmt::format("plotting failed: {} was not written", path));
  }
  bool renamed = false;
  publish_temporary_output(tmp, [&] { renamed = std::rename(tmp.c_str(), path.c_str()) == 0; });
  if (!renamed) {
    std::remove(tmp.c_str());
    throw Error(ExitCode::kComputationFailure, fmt::format("cannot write plot {}", path));
  }
}

// Cell edges of strictly monotone centres c (already in plot coordinates): half-way between
// neighbours, the end cells reaching as far past their centre as their inner edge lies before it;
// a single centre gets +-0.5.
std::vector<double> cell_edges(const std::vector<double>& c) {
  std::vector<double> e(c.size() + 1);
  if (c.size() == 1) {
    e[0] = c[0] - 0.5;
    e[1] = c[0] + 0.5;
    return e;
  }
  for (std::size_t i = 1; i < c.size(); ++i) e[i] = 0.5 * (c[i - 1] + c[i]);
  e.front() = c.front() - (e[1] - c.front());
  e.back() = c.back() + (c.back() - e[c.size() - 1]);
  return e;
}

std::vector<double> axis_coords(const std::vector<double>& v, bool log, const char* name) {
  if (v.empty()) throw std::invalid_argument(fmt::format("heat map: no {} values", name));
  std::vector<double> t(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    t[i] = tx(v[i], log);
    if (!std::isfinite(t[i]))
      throw std::invalid_argument(fmt::format("heat map: {}[{}] = {} cannot be plotted", name, i, v[i]));
  }
  for (std::size_t i = 1; i < t.size(); ++i)
    if ((t[i] - t[i - 1]) * (t[1] - t[0]) <= 0)
      throw std::invalid_argument(fmt::format("heat map: {} is not strictly monotone", name));
  return t;
}

// A perceptually ordered colour scale on cmap1 (viridis sampled at 0, 1/4, 1/2, 3/4, 1).
void set_heat_colours() {
  PLFLT pos[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
  PLFLT r[5] = {68 / 255.0, 59 / 255.0, 33 / 255.0, 94 / 255.0, 253 / 255.0};
  PLFLT g[5] = {1 / 255.0, 82 / 255.0, 145 / 255.0, 201 / 255.0, 231 / 255.0};
  PLFLT b[5] = {84 / 255.0, 139 / 255.0, 140 / 255.0, 98 / 255.0, 37 / 255.0};
  plscmap1n(256);
  plscmap1l(1, 5, pos, r, g, b, nullptr);
}

void fill_rect(double x0, double x1, double y0, double y1) {
  PLFLT xs[4] = {x0, x1, x1, x0}, ys[4] = {y0, y0, y1, y1};
  plfill(4, xs, ys);
}

}  // namespace

void save(const std::vector<Panel>& panels, const std::string& path, int width_px, int height_px_per_panel) {
  if (panels.empty()) throw UsageError("nothing to plot");
  const int n = static_cast<int>(panels.size());
  const std::string tmp = open_stream(path, width_px, height_px_per_panel * n, n);
  for (const auto& p : panels) draw_panel(p);
  finish(tmp, path);
}

void save(const HeatMap& h, const std::string& path, int width_px, int height_px) {
  const std::vector<double> cx = axis_coords(h.x, h.logx, "x"), cy = axis_coords(h.y, h.logy, "y");
  if (h.z.size() != h.x.size() * h.y.size())
    throw std::invalid_argument(
        fmt::format("heat map: {} z values for a {} x {} grid", h.z.size(), h.x.size(), h.y.size()));
  if (h.z.size() > kMaxHeatMapCells)
    throw UsageError(fmt::format("--plot {}: a heat map of {} x {} = {} cells, at most {} can be drawn", path,
                                 h.x.size(), h.y.size(), h.z.size(), kMaxHeatMapCells));
  Range zr;
  for (double v : h.z) zr.add(v);
  const double zlo = zr.valid() ? zr.lo : 0.0, zhi = zr.valid() && zr.hi > zr.lo ? zr.hi : zlo + 1.0;
  const std::vector<double> ex = cell_edges(cx), ey = cell_edges(cy);
  const double xlo = std::min(ex.front(), ex.back()), xhi = std::max(ex.front(), ex.back());
  const double ylo = std::min(ey.front(), ey.back()), yhi = std::max(ey.front(), ey.back());

  const std::string tmp = open_stream(path, width_px, height_px, 1);
  set_heat_colours();
  pladv(0);
  plvpor(0.09, 0.68, 0.12, 0.90);
  plwind(xlo, xhi, ylo, yhi);
  for (std::size_t i = 0; i < h.x.size(); ++i)
    for (std::size_t j = 0; j < h.y.size(); ++j) {
      const double v = h.z[i * h.y.size() + j];
      if (!std::isfinite(v)) continue;
      plcol1(zr.hi > zr.lo ? (v - zlo) / (zhi - zlo) : 0.5);
      fill_rect(ex[i], ex[i + 1], ey[j], ey[j + 1]);
    }
  plcol0(1);
  plschr(0, 0.8);
  plbox(h.logx ? "bcnstl" : "bcnst", 0.0, 0, h.logy ? "bcnstlv" : "bcnstv", 0.0, 0);
  pllab(h.xlabel.c_str(), h.ylabel.c_str(), h.title.c_str());
  std::vector<int> colors;
  int next = 0;
  for (const auto& s : h.overlay) {
    const int c = s.color >= 0 ? s.color : 2 + (next++ % kNPalette);
    colors.push_back(c);
    std::vector<PLFLT> xs, ys;
    for (std::size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
      const double x = tx(s.x[k], h.logx), y = tx(s.y[k], h.logy);
      if (std::isfinite(x) && std::isfinite(y)) {
        xs.push_back(x);
        ys.push_back(y);
      }
    }
    if (xs.empty()) continue;
    plcol0(c);
    if (s.points) {
      plssym(0, 1.3);
      plpoin(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), 17);
      plssym(0, 1.0);
    } else {
      plwidth(2.0);
      plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
      plwidth(1.0);
    }
  }
  draw_legend(h.overlay, colors, true);
  // Colour bar right of the map.
  plvpor(0.71, 0.74, 0.12, 0.90);
  plwind(0, 1, zlo, zhi);
  constexpr int kSteps = 128;
  for (int k = 0; k < kSteps; ++k) {
    plcol1((k + 0.5) / kSteps);
    fill_rect(0, 1, zlo + (zhi - zlo) * k / kSteps, zlo + (zhi - zlo) * (k + 1) / kSteps);
  }
  plcol0(1);
  plbox("bc", 0.0, 0, "bcmstv", 0.0, 0);
  plmtex("r", 5.0, 0.5, 0.5, h.zlabel.c_str());
  finish(tmp, path);
}

}  // namespace teletune::plot
