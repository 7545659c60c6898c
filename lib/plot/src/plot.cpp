#include "teletune/plot/plot.hpp"

#include <plplot.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"

namespace teletune::plot {
namespace {

// cmap0: 0 background (white), 1 foreground (black), 2..11 palette (matplotlib's tab10),
// 12..21 the palette lightened (fills of bands and spans), 22 light grey (default band).
constexpr int kPalette[][3] = {{31, 119, 180}, {214, 39, 40},  {44, 160, 44},  {255, 127, 14},
                               {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127},
                               {188, 189, 34},  {23, 190, 207}};
constexpr int kNPalette = 10;
constexpr int kLight = 10;  // offset of the lightened palette
constexpr int kGreyFill = 22;
constexpr double kCharScale = 0.8;
constexpr double kCharPx = 16.0;  // default character height [px], whatever the page size
// The default character height in mm on the open stream (PLplot scales its own with the page size,
// which made the text of a tall figure large); set by open_stream, used by every plschr.
double g_char_mm = 0;
double g_sym_mm = 0;  // the same for plpoin's markers (half the character height)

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

int fill_colour(int c) { return c >= 2 && c < 2 + kNPalette ? c + kLight : kGreyFill; }

// Tick labels of linear axes through the shared number formatter (no float noise, compact
// exponents); a tick within 1e-9 of the axis span from 0 is 0.
struct TickContext {
  double xspan = 1, yspan = 1;
};
void tick_label(PLINT axis, PLFLT value, char* label, PLINT length, PLPointer data) {
  const auto* t = static_cast<const TickContext*>(data);
  const double span = axis == PL_Y_AXIS ? t->yspan : t->xspan;
  if (std::abs(value) < 1e-9 * span) value = 0;
  const std::string s = format_number(value, 6);
  std::snprintf(label, static_cast<std::size_t>(length), "%s", s.c_str());
}

// A legend entry: a line, a marker or a filled box.
struct LegendEntry {
  std::string text;
  int kind = 0;  // 0 line, 1 symbol, 2 box
  int color = 1;
  bool dashed = false;
};

void draw_legend(const std::vector<LegendEntry>& entries, LegendPosition where) {
  if (entries.empty() || where == LegendPosition::kNone) return;
  const int n = static_cast<int>(entries.size());
  std::vector<PLINT> opt(n), tcol(n, 1), lcol(n), lsty(n), mcol(n), msc(n, 1), bcol(n), bpat(n, 0);
  std::vector<PLFLT> lwid(n, 2.0), mscale(n, 1.0), bscale(n, 0.6), bwid(n, 1.0);
  std::vector<const char*> text(n), sym(n);
  for (int i = 0; i < n; ++i) {
    const auto& e = entries[static_cast<std::size_t>(i)];
    opt[i] = e.kind == 0 ? PL_LEGEND_LINE : e.kind == 1 ? PL_LEGEND_SYMBOL : PL_LEGEND_COLOR_BOX;
    lcol[i] = mcol[i] = e.color;
    bcol[i] = e.kind == 2 ? fill_colour(e.color) : 0;
    lsty[i] = e.dashed ? 3 : 1;
    text[i] = e.text.c_str();
    sym[i] = "#(850)";  // the filled circle of plpoin code 17
  }
  PLINT pos = PL_POSITION_INSIDE;
  switch (where) {
    case LegendPosition::kTopRight: pos |= PL_POSITION_TOP | PL_POSITION_RIGHT; break;
    case LegendPosition::kTopLeft: pos |= PL_POSITION_TOP | PL_POSITION_LEFT; break;
    case LegendPosition::kBottomRight: pos |= PL_POSITION_BOTTOM | PL_POSITION_RIGHT; break;
    case LegendPosition::kBottomLeft: pos |= PL_POSITION_BOTTOM | PL_POSITION_LEFT; break;
    case LegendPosition::kNone: return;
  }
  PLFLT lw, lh;
  pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, pos, 0.01, 0.01, 0.06, 0, 1, 1, 0, 0, n,
           opt.data(), 0.8, 0.6, 1.2, 0.0, tcol.data(), text.data(), bcol.data(), bpat.data(), bscale.data(),
           bwid.data(), lcol.data(), lsty.data(), lwid.data(), mcol.data(), mscale.data(), msc.data(), sym.data());
}

// Viewport of one panel in normalised device coordinates and its size in pixels.
struct Viewport {
  double x0, x1, y0, y1;
  double width_px, height_px;
};

void draw_panel(const Panel& p, const Viewport& vp, bool legend) {
  if (p.blank) return;
  Range xr, yr;
  for (const auto& s : p.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double x = tx(s.x[i], p.logx), y = tx(s.y[i], p.logy);
      if (std::isfinite(x) && std::isfinite(y)) {
        xr.add(x);
        yr.add(y);
      }
    }
  for (const auto& b : p.bands)
    for (std::size_t i = 0; i < b.x.size() && i < b.lo.size() && i < b.hi.size(); ++i) {
      const double x = tx(b.x[i], p.logx);
      if (!std::isfinite(x)) continue;
      xr.add(x);
      yr.add(tx(b.lo[i], p.logy));
      yr.add(tx(b.hi[i], p.logy));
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
  double xlo = xr.lo, xhi = xr.hi, ylo = yr.lo - ypad, yhi = yr.hi + ypad;
  if (p.xlim) {
    xlo = tx(p.xlim->first, p.logx);
    xhi = tx(p.xlim->second, p.logx);
  }
  if (p.ylim) {
    ylo = tx(p.ylim->first, p.logy);
    yhi = tx(p.ylim->second, p.logy);
  }
  if (p.equal_aspect && !p.logx && !p.logy) {  // widen the tighter axis about its centre
    const double sx = (xhi - xlo) / vp.width_px, sy = (yhi - ylo) / vp.height_px;
    if (sx > sy) {
      const double c = 0.5 * (ylo + yhi), h = 0.5 * sx * vp.height_px;
      ylo = c - h;
      yhi = c + h;
    } else {
      const double c = 0.5 * (xlo + xhi), h = 0.5 * sy * vp.width_px;
      xlo = c - h;
      xhi = c + h;
    }
  }
  plvpor(vp.x0, vp.x1, vp.y0, vp.y1);
  plwind(xlo, xhi, ylo, yhi);

  // Under everything: spans, then bands.
  for (const auto& s : p.spans) {
    double a = tx(s.x0, p.logx), b = tx(s.x1, p.logx);
    if (p.logx && s.x0 <= 0) a = xlo;
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    a = std::max(a, xlo);
    b = std::min(b, xhi);
    if (b <= a) continue;
    PLFLT xs[4] = {a, b, b, a}, ys[4] = {ylo, ylo, yhi, yhi};
    plcol0(fill_colour(s.color));
    plfill(4, xs, ys);
  }
  for (const auto& b : p.bands) {
    std::vector<PLFLT> xs, ys;  // polygon: along lo, back along hi
    std::vector<std::pair<double, std::pair<double, double>>> pts;
    for (std::size_t i = 0; i < b.x.size() && i < b.lo.size() && i < b.hi.size(); ++i) {
      const double x = tx(b.x[i], p.logx), lo = tx(b.lo[i], p.logy), hi = tx(b.hi[i], p.logy);
      if (std::isfinite(x) && std::isfinite(lo) && std::isfinite(hi)) pts.push_back({x, {lo, hi}});
    }
    if (pts.size() < 2) continue;
    for (const auto& q : pts) {
      xs.push_back(q.first);
      ys.push_back(std::clamp(q.second.first, ylo, yhi));
    }
    for (auto it = pts.rbegin(); it != pts.rend(); ++it) {
      xs.push_back(it->first);
      ys.push_back(std::clamp(it->second.second, ylo, yhi));
    }
    plcol0(fill_colour(b.color));
    plfill(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
  }

  TickContext ticks{xhi - xlo, yhi - ylo};
  plslabelfunc(tick_label, &ticks);
  plcol0(1);
  plschr(g_char_mm, kCharScale);
  plwidth(0.5);
  const std::string xopt = p.logx ? "bcnstlg" : "bcnstgo";
  const std::string yopt = p.logy ? "bcnstlvg" : "bcnstvgo";
  plbox(xopt.c_str(), 0.0, 0, yopt.c_str(), 0.0, 0);
  plslabelfunc(nullptr, nullptr);
  pllab(p.xlabel.c_str(), "", p.title.c_str());
  plmtex("l", 6.4, 0.5, 0.5, p.ylabel.c_str());  // clear of tick labels up to ~7 characters

  plwidth(1.0);
  pllsty(2);
  for (std::size_t i = 0; i < p.hlines.size(); ++i) {
    const double y = tx(p.hlines[i], p.logy);
    if (!std::isfinite(y)) continue;
    PLFLT xs[2] = {xlo, xhi}, ys[2] = {y, y};
    plcol0(1);
    plline(2, xs, ys);
    if (i < p.hline_labels.size() && !p.hline_labels[i].empty()) {
      plschr(g_char_mm, 0.7);
      plptex(xlo + 0.01 * (xhi - xlo), y + 0.02 * (yhi - ylo), 1, 0, 0, p.hline_labels[i].c_str());
      plschr(g_char_mm, kCharScale);
    }
  }
  for (double v : p.vlines) {
    const double x = tx(v, p.logx);
    if (!std::isfinite(x)) continue;
    PLFLT xs[2] = {x, x}, ys[2] = {ylo, yhi};
    plcol0(1);
    plline(2, xs, ys);
  }
  pllsty(1);

  std::vector<LegendEntry> legend_entries;
  for (const auto& s : p.spans)
    if (!s.label.empty()) legend_entries.push_back({s.label, 2, s.color, false});
  for (const auto& b : p.bands)
    if (!b.label.empty()) legend_entries.push_back({b.label, 2, b.color, false});
  int next = 0;
  for (const auto& s : p.series) {
    const int c = s.color >= 0 ? s.color : 2 + (next++ % kNPalette);
    if (!s.label.empty()) legend_entries.push_back({s.label, s.points ? 1 : 0, c, s.dashed});
    std::vector<PLFLT> xs, ys;
    auto flush = [&] {
      if (xs.empty()) return;
      plcol0(c);
      if (s.points) {
        plssym(g_sym_mm, s.marker_size);
        plpoin(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), 17);
        plssym(g_sym_mm, 1.0);
      } else {
        pllsty(s.dashed ? 3 : 1);
        plwidth(s.width);
        plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
        pllsty(1);
        plwidth(1.0);
      }
      xs.clear();
      ys.clear();
    };
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double x = tx(s.x[i], p.logx), y = tx(s.y[i], p.logy);
      if (std::isfinite(x) && std::isfinite(y)) {
        xs.push_back(x);
        ys.push_back(y);
      } else {
        flush();  // a gap for undefined points
      }
    }
    flush();
  }
  int k = 0;
  for (const auto& m : p.markers) {
    const double x = tx(m.x, p.logx), y = tx(m.y, p.logy);
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    plcol0(1);
    if (m.vline) {
      pllsty(2);
      PLFLT xs[2] = {x, x}, ys[2] = {ylo, yhi};
      plline(2, xs, ys);
      pllsty(1);
    }
    PLFLT xs[1] = {x}, ys[1] = {y};
    plssym(g_sym_mm, 1.6);
    plpoin(1, xs, ys, 4);
    plssym(g_sym_mm, 1.0);
    plschr(g_char_mm, 0.7);
    if (m.vline) {  // beside its line near the top, one row lower per marker; left of it near the right edge
      const bool left = x > xlo + 0.55 * (xhi - xlo);
      const double gap = 0.008 * (xhi - xlo);
      plptex(left ? x - gap : x + gap, yhi - (0.06 + 0.06 * k) * (yhi - ylo), 1, 0, left ? 1.0 : 0.0, m.label.c_str());
    } else {
      // Labels alternate above and below the point, stepping away so that neighbours do not collide.
      const double dy = (0.04 + 0.045 * (k / 2)) * (yhi - ylo) * (k % 2 ? -1 : 1);
      const double just = x > xlo + 0.85 * (xhi - xlo) ? 1.0 : x < xlo + 0.15 * (xhi - xlo) ? 0.0 : 0.5;
      plptex(x, std::clamp(y + dy, ylo + 0.03 * (yhi - ylo), yhi - 0.05 * (yhi - ylo)), 0, 0, just, m.label.c_str());
    }
    plschr(g_char_mm, kCharScale);
    ++k;
  }
  if (legend) draw_legend(legend_entries, p.legend);
}

// Opens a cairo stream on a temporary file next to `path` (the device from its extension) and
// returns the temporary's name; finish() publishes it under `path`.
std::string open_stream(const std::string& path, int width_px, int height_px) {
  const FileFormat f = format_of(path);
  const char* dev = f == FileFormat::kPng ? "pngcairo" : f == FileFormat::kSvg ? "svgcairo" : "pdfcairo";
  const std::string ext = std::filesystem::path(path).extension().string();
  std::string tmp = fmt::format("{}.tmp-{}{}", path, static_cast<long>(::getpid()), ext);
  create_temporary_output(tmp);  // removed by the CLI's interrupt watchdog if it ends the process
  plsstrm(0);
  plsdev(dev);
  plsfnam(tmp.c_str());
  const std::string geom = fmt::format("{}x{}", width_px, height_px);
  plsetopt("geometry", geom.c_str());
  plscolbg(255, 255, 255);
  plscol0(1, 0, 0, 0);
  plscmap0n(kGreyFill + 1);
  for (int i = 0; i < kNPalette; ++i) {
    plscol0(2 + i, kPalette[i][0], kPalette[i][1], kPalette[i][2]);
    auto light = [](int v) { return static_cast<PLINT>(v + (255 - v) * 0.72); };
    plscol0(2 + kLight + i, light(kPalette[i][0]), light(kPalette[i][1]), light(kPalette[i][2]));
  }
  plscol0(kGreyFill, 215, 215, 215);
  plstar(1, 1);
  plfontld(1);
  pladv(0);
  PLFLT x0, x1, y0, y1;
  plgspa(&x0, &x1, &y0, &y1);  // the page in mm
  g_char_mm = kCharPx * (x1 - x0) / width_px;
  g_sym_mm = 0.5 * g_char_mm;
  plschr(g_char_mm, 1.0);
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

// Limits checked before the stream is opened (no half-written file on a bad figure).
void check_limits(const Panel& p) {
  auto ok = [](const std::optional<std::pair<double, double>>& l, bool log) {
    return !l || (std::isfinite(tx(l->first, log)) && std::isfinite(tx(l->second, log)) && l->second > l->first);
  };
  if (!ok(p.xlim, p.logx)) throw std::invalid_argument(fmt::format("plot '{}': bad x limits", p.title));
  if (!ok(p.ylim, p.logy)) throw std::invalid_argument(fmt::format("plot '{}': bad y limits", p.title));
}

}  // namespace

void save(const Figure& fig, const std::string& path) {
  format_of(path);  // an unknown extension is refused before anything else
  if (fig.panels.empty()) throw UsageError("nothing to plot");
  if (fig.columns < 1) throw std::invalid_argument("plot: columns < 1");
  if (fig.width_px <= 0 || fig.panel_height_px <= 0) throw std::invalid_argument("plot: non-positive size");
  for (const auto& p : fig.panels) check_limits(p);
  const int n = static_cast<int>(fig.panels.size());
  const int cols = std::min(fig.columns, n), rows = (n + cols - 1) / cols;
  // A title wider than the page is drawn smaller, or in two lines in a taller band (a verdict
  // plus the scenario's description ran off both edges); characters are kCharPx high on every page.
  const TitleLayout tl = layout_title(fig.title, kCharPx, fig.width_px);
  const double title_px = fig.title.empty() ? 0.0 : tl.lines.size() == 1 ? 36.0 : 62.0;
  const double W = fig.width_px, H = fig.panel_height_px * rows + title_px;
  const std::string tmp = open_stream(path, fig.width_px, static_cast<int>(H));
  // Margins around each panel's axes, in pixels: tick labels and the axis label on the left and
  // below, the panel title above.
  constexpr double kLeft = 120, kRight = 22, kBottom = 64, kTop = 40;
  const double cw = W / cols, ch = fig.panel_height_px;
  for (int i = 0; i < n; ++i) {
    const int r = i / cols, c = i % cols;
    const double left = c * cw + kLeft, right = (c + 1) * cw - kRight;
    const double top = title_px + r * ch + kTop, bottom = title_px + (r + 1) * ch - kBottom;
    const Viewport vp{left / W, right / W, 1.0 - bottom / H, 1.0 - top / H, right - left, bottom - top};
    draw_panel(fig.panels[static_cast<std::size_t>(i)], vp, !fig.shared_legend || i == 0);
  }
  if (!fig.title.empty()) {
    plvpor(0, 1, 1.0 - title_px / H, 1.0);
    plwind(0, 1, 0, 1);
    plcol0(1);
    plschr(g_char_mm, tl.scale);
    if (tl.lines.size() == 1) {
      plptex(0.5, 0.35, 0, 0, 0.5, tl.lines[0].c_str());
    } else {
      plptex(0.5, 0.62, 0, 0, 0.5, tl.lines[0].c_str());
      plptex(0.5, 0.2, 0, 0, 0.5, tl.lines[1].c_str());
    }
  }
  finish(tmp, path);
}

void save(const std::vector<Panel>& panels, const std::string& path, int width_px, int height_px_per_panel) {
  Figure f;
  f.panels = panels;
  f.width_px = width_px;
  f.panel_height_px = height_px_per_panel;
  save(f, path);
}

void save(const HeatMap& h, const std::string& path, int width_px, int height_px) {
  format_of(path);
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

  const std::string tmp = open_stream(path, width_px, height_px);
  set_heat_colours();
  plvpor(0.09, 0.80, 0.12, 0.90);
  plwind(xlo, xhi, ylo, yhi);
  for (std::size_t i = 0; i < h.x.size(); ++i)
    for (std::size_t j = 0; j < h.y.size(); ++j) {
      const double v = h.z[i * h.y.size() + j];
      if (!std::isfinite(v)) continue;
      plcol1(zr.hi > zr.lo ? (v - zlo) / (zhi - zlo) : 0.5);
      fill_rect(ex[i], ex[i + 1], ey[j], ey[j + 1]);
    }
  TickContext ticks{xhi - xlo, yhi - ylo};
  plslabelfunc(tick_label, &ticks);
  plcol0(1);
  plschr(g_char_mm, kCharScale);
  plbox(h.logx ? "bcnstl" : "bcnsto", 0.0, 0, h.logy ? "bcnstlv" : "bcnstvo", 0.0, 0);
  pllab(h.xlabel.c_str(), h.ylabel.c_str(), h.title.c_str());
  std::vector<LegendEntry> entries;
  int next = 0;
  for (const auto& s : h.overlay) {
    const int c = s.color >= 0 ? s.color : 2 + (next++ % kNPalette);
    if (!s.label.empty()) entries.push_back({s.label, s.points ? 1 : 0, c, s.dashed});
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
      plssym(g_sym_mm, 1.3 * s.marker_size);
      plpoin(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), 17);
      plssym(g_sym_mm, 1.0);
    } else {
      pllsty(s.dashed ? 3 : 1);
      plwidth(s.width);
      plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
      plwidth(1.0);
      pllsty(1);
    }
  }
  for (const auto& m : h.markers) {
    const double x = tx(m.x, h.logx), y = tx(m.y, h.logy);
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    plcol0(1);
    PLFLT xs[1] = {x}, ys[1] = {y};
    plssym(g_sym_mm, 1.5);
    plpoin(1, xs, ys, 4);
    plssym(g_sym_mm, 1.0);
    plptex(x, y + 0.04 * (yhi - ylo), 0, 0, 0.5, m.label.c_str());
  }
  draw_legend(entries, LegendPosition::kTopLeft);
  // Colour bar right of the map.
  plvpor(0.84, 0.87, 0.12, 0.90);
  plwind(0, 1, zlo, zhi);
  constexpr int kSteps = 128;
  for (int k = 0; k < kSteps; ++k) {
    plcol1((k + 0.5) / kSteps);
    fill_rect(0, 1, zlo + (zhi - zlo) * k / kSteps, zlo + (zhi - zlo) * (k + 1) / kSteps);
  }
  plcol0(1);
  TickContext zt{1, zhi - zlo};
  plslabelfunc(tick_label, &zt);
  plbox("bc", 0.0, 0, "bcmstvo", 0.0, 0);
  plslabelfunc(nullptr, nullptr);
  plmtex("r", 5.0, 0.5, 0.5, h.zlabel.c_str());
  finish(tmp, path);
}

}  // namespace teletune::plot
