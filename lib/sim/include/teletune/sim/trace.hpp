#pragma once
// A simulation trace: named columns sampled at the controller rate.
#include <cstddef>
#include <string>
#include <vector>

namespace teletune::sim {

struct Trace {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  ///< columns[c][row]

  /// Index of a column, adding it if absent.
  std::size_t add(const std::string& name);
  /// Column by name; std::out_of_range if absent.
  const std::vector<double>& operator[](const std::string& name) const;
  std::vector<double>& operator[](const std::string& name);
  bool has(const std::string& name) const;
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
};

/// CSV text of one or more traces side by side; with several, columns are named
/// "<label>/<column>" and shorter traces are padded with empty cells.
std::string trace_csv(const std::vector<std::pair<std::string, const Trace*>>& traces);

}  // namespace teletune::sim
