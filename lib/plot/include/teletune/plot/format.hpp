#pragma once
// Plot output formats (by the file's extension) and the number formatter of every plot text
// (titles, labels, tick labels). No PLplot here: the CLI checks a --plot path before any work.
#include <string>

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

}  // namespace teletune::plot
