#include "teletune/plot/format.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::plot {

FileFormat format_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".png") return FileFormat::kPng;
  if (ext == ".svg") return FileFormat::kSvg;
  if (ext == ".pdf") return FileFormat::kPdf;
  throw UsageError(fmt::format("--plot {}: unknown plot format '{}' (expected .png, .svg or .pdf)", path, ext));
}

const char* to_string(FileFormat f) {
  switch (f) {
    case FileFormat::kPng: return "png";
    case FileFormat::kSvg: return "svg";
    case FileFormat::kPdf: return "pdf";
  }
  return "?";
}

std::string format_number(double v, int digits) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == 0) return "0";  // also -0
  digits = std::clamp(digits, 1, 17);
  std::string s = fmt::format("{:.{}g}", v, digits);  // %g: trailing zeros already removed
  const auto e = s.find('e');
  if (e == std::string::npos) return s;
  // Compact exponent: "e-05" -> "e-5", "e+06" -> "e6".
  std::string mant = s.substr(0, e), ex = s.substr(e + 1);
  bool neg = false;
  if (!ex.empty() && (ex[0] == '+' || ex[0] == '-')) {
    neg = ex[0] == '-';
    ex.erase(0, 1);
  }
  ex.erase(0, std::min(ex.find_first_not_of('0'), ex.size() - 1));
  return mant + "e" + (neg ? "-" : "") + ex;
}

}  // namespace teletune::plot
