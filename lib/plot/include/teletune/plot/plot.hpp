#pragma once
// Line plots written to PNG or SVG (chosen by the file extension) with PLplot's cairo driver.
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

}  // namespace teletune::plot
