#pragma once
// Plot output formats (by the file's extension) and the number formatter of every plot text
// (titles, labels, tick labels). No PLplot here: the CLI checks a --plot path before any work.
#include <string>
#include <vector>

namespace teletune::plot {

enum class FileFormat { kPng, kSvg, kPdf };

/// The format of `path` from its extension (.png, .svg, .pdf; any case). Throws UsageError
/// "--plot PATH: unknown plot format '.ext' (expected .png, .svg or .pdf)" otherwise.
FileFormat format_of(const std::string& path);

/// "png", "svg", "pdf".
const char* to_string(FileFormat f);

/// v in at most `digits` significant digits without float noise: the %g form with trailing
/// zeros removed and a compact exponent (0.30000000000000004 -> "0.3", 1e-05 -> "1e-5",
/// 2000000 -> "2e6", 1234.5 -> "1234.5", -0 -> "0", inf -> "inf", nan -> "nan").
/// digits is clamped to [1, 17].
std::string format_number(double v, int digits = 6);

/// How a figure title fits a page `width_mm` wide at a character height `char_mm` (any length unit,
/// the same for both; the plots call it in pixels). A character is taken as 0.75 heights wide
/// (measured 0.68 on the cairo driver's DejaVu Sans, with a margin). One line at scale 1 if it
/// fits, else one line scaled down to fit (at least 0.65), else two lines split at the space
/// nearest the middle, scaled to fit the longer (at least 0.4; a longer title is clipped at the
/// page edges rather than drawn unreadably small).
struct TitleLayout {
  std::vector<std::string> lines;
  double scale = 1.0;
};
TitleLayout layout_title(const std::string& title, double char_mm, double width_mm);

}  // namespace teletune::plot
