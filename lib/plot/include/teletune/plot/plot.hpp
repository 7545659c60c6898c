#pragma once
// Figures as plain data (Series, Band, Span, Marker -> Panel -> Figure; HeatMap) written to PNG,
// SVG or PDF (chosen by the file extension, format.hpp) with PLplot's cairo driver by the free
// functions save(...). The file is written to a temporary name and renamed, like every teletune
// output. Nothing here keeps state between calls.
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "teletune/plot/format.hpp"

namespace teletune::plot {

/// One curve. Drawn in the order given: put the data first and models after, or the models first
/// (thin) and the data over them as points; whatever comes later is on top.
struct Series {
  std::string label;  ///< legend text; empty: not in the legend
  std::vector<double> x, y;
  bool points = false;  ///< markers instead of a line
  bool dashed = false;
  int color = -1;       ///< colour: 1 black, 2..11 the tab10 palette; -1 = next in the palette
  double width = 2.0;   ///< line width [pt] (lines)
  double marker_size = 1.0;  ///< marker scale (points), 1 = default
};

/// A filled region between lo(x) and hi(x) (a confidence band), drawn under every series.
struct Band {
  std::string label;  ///< legend text; empty: not in the legend
  std::vector<double> x, lo, hi;
  int color = -1;     ///< as Series::color (-1: grey); the fill is this colour lightened
};

/// A shaded vertical strip x0 <= x <= x1 over the panel's full height (e.g. the stable band),
/// drawn under every band and series.
struct Span {
  double x0 = 0, x1 = 0;
  std::string label;  ///< legend text; empty: not in the legend
  int color = 4;      ///< as Series::color (4 = green), lightened
};

/// A labelled point (crossings, -3 dB frequencies). `vline` also draws a dotted vertical line
/// through it over the panel's height.
struct Marker {
  double x = 0, y = 0;
  std::string label;
  bool vline = false;
};

enum class LegendPosition { kTopRight, kTopLeft, kBottomRight, kBottomLeft, kNone };

struct Panel {
  std::string title, xlabel, ylabel;
  bool logx = false, logy = false;  ///< log axes (non-positive values are dropped)
  std::vector<Series> series;
  std::vector<Band> bands;
  std::vector<Span> spans;
  std::vector<double> hlines;       ///< horizontal reference lines (e.g. the stability limit 0)
  std::vector<std::string> hline_labels;  ///< text above hlines[i] at the left (may be shorter)
  std::vector<double> vlines;       ///< vertical reference lines
  std::vector<Marker> markers;      ///< labelled points (e.g. crossings)
  /// Axis limits in data units (a zoom); unset: fitted to everything drawn. Points outside are
  /// clipped.
  std::optional<std::pair<double, double>> xlim, ylim;
  LegendPosition legend = LegendPosition::kTopRight;  ///< always inside the axes
  bool equal_aspect = false;  ///< same scale on x and y (a Nyquist plot); linear axes only
  bool blank = false;  ///< draws nothing: an empty cell that keeps a grid's rows aligned
};

/// Panels laid out on a grid (row-major) under an optional figure title.
struct Figure {
  std::string title;         ///< above every panel (e.g. the verdict and the parameters)
  std::vector<Panel> panels;
  int columns = 1;           ///< >= 1; rows = ceil(panels / columns)
  int width_px = 1000;       ///< whole figure (PDF: 1 px = 1/96 in)
  int panel_height_px = 400;  ///< per row
  /// One legend for the figure: only the first panel draws its legend (the others hide theirs);
  /// for grids whose panels share their series (one panel per joint).
  bool shared_legend = false;
};

/// Saves a figure. UsageError for an unknown extension (before anything is drawn) or no panels;
/// std::invalid_argument for columns < 1 or a non-positive size.
void save(const Figure& figure, const std::string& path);

/// Saves one or more panels stacked vertically.
void save(const std::vector<Panel>& panels, const std::string& path, int width_px = 1000,
          int height_px_per_panel = 450);
inline void save(const Panel& p, const std::string& path) { save(std::vector<Panel>{p}, path); }

/// A heat map of z over a rectangular grid with a colour bar: cell (i, j), centred at (x[i], y[j]),
/// is filled with the colour of z[i * y.size() + j] on a linear scale from the smallest to the
/// largest finite z; a non-finite z leaves its cell blank (white). Cells extend half-way to their
/// neighbours (in log10 coordinates on a log axis), so uneven grids are drawn as they are.
struct HeatMap {
  std::string title, xlabel, ylabel, zlabel;
  std::vector<double> x, y;   ///< cell centres, each strictly monotone (log axes: > 0)
  std::vector<double> z;      ///< x.size() * y.size() values, y fastest
  bool logx = false, logy = false;
  std::vector<Series> overlay;  ///< drawn over the cells, with a legend (e.g. points marking a condition)
  std::vector<Marker> markers;  ///< labelled points over the cells
};

/// Largest number of cells a heat map may have (each cell is one filled polygon in the file).
inline constexpr std::size_t kMaxHeatMapCells = 250000;

/// Saves a heat map. UsageError for an unknown extension or more than kMaxHeatMapCells cells;
/// std::invalid_argument for inconsistent sizes or non-monotone axes.
void save(const HeatMap& h, const std::string& path, int width_px = 1000, int height_px = 700);

}  // namespace teletune::plot
