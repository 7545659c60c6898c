#pragma once
// Multi-joint logs: "--joints 1..7" (or "1,3,5" or "2") and "{i}" expansion in column names.
#include <string>
#include <vector>

namespace teletune {

/// Parses "A..B", "A,B,C" or "A" (positive integers). UsageError naming --joints otherwise.
std::vector<int> parse_joint_list(const std::string& spec);
/// Replaces every "{i}" in `pattern` by `joint`.
std::string expand_joint(const std::string& pattern, int joint);

}  // namespace teletune
