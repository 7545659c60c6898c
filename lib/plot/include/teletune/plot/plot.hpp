#pragma once
// Line plots and heat maps written to PNG or SVG (chosen by the file extension) with PLplot's cairo driver.
// The file is written to a temporary name and renamed, like every teletune output.
#include <string>
#include <vector>

namespace teletune::plot {

struct Series {
  std::string label;
  std::vector<double> x, y;
  bool points = false;  ///< markers instead of a line
  bool dashed = false;
  int color = -1;       ///< PLplot cmap0 index; -1 = next in the palette
};

struct Marker {
  double x = 0, y = 0;
  std::string label;
};

struct Panel {
  std::string title, xlabel, ylabel;
  bool logx = false, logy = false;  ///< log axes (non-positive values are dropped)
  std::vector<Series> series;
  std::vector<double> hlines;       ///< horizontal reference lines (e.g. the stability limit 0)
  std::vector<double> vlines;       ///< vertical reference lines
  std::vector<Marker> markers;      ///< labelled points (e.g. crossings)
};

/// Saves one or more panels stacked vertically. UsageError for an unknown extension.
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
};

/// Largest number of cells a heat map may have (each cell is one filled polygon in the file).
inline constexpr std::size_t kMaxHeatMapCells = 250000;

/// Saves a heat map. UsageError for an unknown extension or more than kMaxHeatMapCells cells;
/// std::invalid_argument for inconsistent sizes or non-monotone axes.
void save(const HeatMap& h, const std::string& path, int width_px = 1000, int height_px = 700);

}  // namespace teletune::plot
