#pragma once
// Range specifications "START:STOP:COUNT[:log]" and frequency grids.
#include <cstddef>
#include <string>
#include <vector>

namespace teletune {

struct RangeSpec {
  double start = 0.0;
  double stop = 0.0;
  std::size_t count = 1;
  bool log = false;  ///< logarithmic spacing (start, stop > 0)
  std::vector<double> values() const;
};

/// Parses "START:STOP:COUNT[:log|:lin]". Throws UsageError naming `what` on a malformed spec.
RangeSpec parse_range(const std::string& spec, const std::string& what);

/// count points from a to b inclusive (count == 1 gives {a}).
std::vector<double> linspace(double a, double b, std::size_t count);
/// count points log-spaced from a to b inclusive (a, b > 0).
std::vector<double> logspace(double a, double b, std::size_t count);

}  // namespace teletune
