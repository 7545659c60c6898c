#include "teletune/core/joints.hpp"

#include <charconv>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune {
namespace {
int to_int(const std::string& s, const std::string& spec) {
  int v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v < 1 || v > 1000)
    throw UsageError(fmt::format("--joints '{}': '{}' is not a joint number from 1 to 1000 "
                                 "(expected A..B, A,B,C or A)", spec, s));
  return v;
}
}  // namespace

std::vector<int> parse_joint_list(const std::string& spec) {
  std::vector<int> out;
  auto dots = spec.find("..");
  if (dots != std::string::npos) {
    int a = to_int(spec.substr(0, dots), spec);
    int b = to_int(spec.substr(dots + 2), spec);
    if (b < a) throw UsageError(fmt::format("--joints '{}': the range is empty", spec));
    for (int i = a; i <= b; ++i) out.push_back(i);
    return out;
  }
  std::size_t start = 0;
  for (std::size_t i = 0; i <= spec.size(); ++i)
    if (i == spec.size() || spec[i] == ',') {
      out.push_back(to_int(spec.substr(start, i - start), spec));
      start = i + 1;
    }
  return out;
}

std::string expand_joint(const std::string& pattern, int joint) {
  std::string out;
  const std::string j = std::to_string(joint);
  for (std::size_t i = 0; i < pattern.size();) {
    if (pattern.compare(i, 3, "{i}") == 0) {
      out += j;
      i += 3;
    } else {
      out.push_back(pattern[i++]);
    }
  }
  return out;
}

}  // namespace teletune
