#include "teletune/core/grid.hpp"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune {

std::vector<double> linspace(double a, double b, std::size_t count) {
  std::vector<double> v(count);
  if (count == 1) {
    v[0] = a;
    return v;
  }
  for (std::size_t i = 0; i < count; ++i)
    v[i] = a + (b - a) * static_cast<double>(i) / static_cast<double>(count - 1);
  if (count > 0) v.back() = b;
  return v;
}

std::vector<double> logspace(double a, double b, std::size_t count) {
  std::vector<double> v = linspace(std::log(a), std::log(b), count);
  for (auto& x : v) x = std::exp(x);
  if (!v.empty()) {
    v.front() = a;
    if (count > 1) v.back() = b;
  }
  return v;
}

std::vector<double> RangeSpec::values() const {
  return log ? logspace(start, stop, count) : linspace(start, stop, count);
}

namespace {
bool to_double(const std::string& s, double& v) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && p == e && std::isfinite(v);
}
}  // namespace

RangeSpec parse_range(const std::string& spec, const std::string& what) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= spec.size(); ++i)
    if (i == spec.size() || spec[i] == ':') {
      parts.push_back(spec.substr(start, i - start));
      start = i + 1;
    }
  auto bad = [&](const std::string& why) {
    return UsageError(fmt::format("{}: malformed range '{}': {} (expected START:STOP:COUNT[:log])",
                                  what, spec, why));
  };
  if (parts.size() < 3 || parts.size() > 4) throw bad("needs 3 or 4 fields separated by ':'");
  RangeSpec r;
  if (!to_double(parts[0], r.start)) throw bad("START is not a finite number");
  if (!to_double(parts[1], r.stop)) throw bad("STOP is not a finite number");
  double c;
  if (!to_double(parts[2], c) || c < 1 || c != std::floor(c) || c > 1e9)
    throw bad("COUNT must be an integer from 1 to 1e9");
  r.count = static_cast<std::size_t>(c);
  if (parts.size() == 4) {
    if (parts[3] == "log") r.log = true;
    else if (parts[3] == "lin") r.log = false;
    else throw bad("the 4th field must be 'log' or 'lin'");
  }
  if (r.log && (r.start <= 0 || r.stop <= 0)) throw bad("log spacing needs START and STOP > 0");
  if (r.count == 1 && r.start != r.stop) throw bad("COUNT 1 needs START == STOP");
  return r;
}

}  // namespace teletune
