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

TitleLayout layout_title(const std::string& title, double char_mm, double width_mm) {
  constexpr double kCharWidth = 0.75, kUse = 0.96, kMinOne = 0.65, kMinTwo = 0.4;
  auto width = [&](std::size_t chars, double scale) { return static_cast<double>(chars) * kCharWidth * char_mm * scale; };
  const double avail = kUse * width_mm;
  TitleLayout t;
  if (!(char_mm > 0) || !(width_mm > 0) || width(title.size(), 1.0) <= avail) {
    t.lines = {title};
    return t;
  }
  const double one = avail / width(title.size(), 1.0);
  std::size_t cut = std::string::npos;
  for (std::size_t i = 0; i < title.size(); ++i)
    if (title[i] == ' ' && (cut == std::string::npos ||
                            std::abs(static_cast<double>(i) - title.size() / 2.0) <
                                std::abs(static_cast<double>(cut) - title.size() / 2.0)))
      cut = i;
  if (one >= kMinOne || cut == std::string::npos) {
    t.lines = {title};
    t.scale = std::max(one, cut == std::string::npos ? kMinTwo : kMinOne);
    return t;
  }
  t.lines = {title.substr(0, cut), title.substr(cut + 1)};
  const std::size_t longer = std::max(t.lines[0].size(), t.lines[1].size());
  t.scale = std::clamp(avail / width(longer, 1.0), kMinTwo, 1.0);
  return t;
}

}  // namespace teletune::plot
