#include "teletune/sim/trace.hpp"

#include <stdexcept>

#include "teletune/core/csv.hpp"

namespace teletune::sim {

std::size_t Trace::add(const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return i;
  names.push_back(name);
  columns.emplace_back();
  return names.size() - 1;
}
bool Trace::has(const std::string& name) const {
  for (const auto& n : names)
    if (n == name) return true;
  return false;
}
const std::vector<double>& Trace::operator[](const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return columns[i];
  throw std::out_of_range("trace has no column '" + name + "'");
}
std::vector<double>& Trace::operator[](const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return columns[i];
  throw std::out_of_range("trace has no column '" + name + "'");
}

std::string trace_csv(const std::vector<std::pair<std::string, const Trace*>>& traces) {
  std::vector<std::string> header;
  std::size_t rows = 0;
  const bool prefix = traces.size() > 1;
  for (const auto& [label, tr] : traces) {
    for (const auto& n : tr->names) header.push_back(prefix ? label + "/" + n : n);
    rows = std::max(rows, tr->rows());
  }
  std::string out = csv_row(header) + "\n";
  std::vector<std::string> cells;
  for (std::size_t r = 0; r < rows; ++r) {
    cells.clear();
    for (const auto& [label, tr] : traces)
      for (const auto& c : tr->columns) cells.push_back(r < c.size() ? csv_number(c[r]) : std::string());
    out += csv_row(cells);
    out += '\n';
  }
  return out;
}

}  // namespace teletune::sim
