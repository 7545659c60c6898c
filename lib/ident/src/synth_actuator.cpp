#include "teletune/ident/synth_actuator.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::ident {
namespace {

/// SplitMix64 (Steele, Lea, Flood 2014): small, fast and fully specified.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t s) : s_(s) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// Uniform in (0, 1).
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53; }
  /// Standard normal by Box-Muller (one of the pair; simple and reproducible).
  double normal() {
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t s_;
};

}  // namespace

ContinuousTf thesis_filter(ThesisFilter f) {
  return f == ThesisFilter::kF1 ? first_order(74.93, 72.9)
                                : second_order(-24.42, 2.486e4, 304.3, 2.486e4);
}

void SynthActuatorOptions::validate() const {
  if (!(sample_time > 0) || !std::isfinite(sample_time))
    throw UsageError(fmt::format("--sample-time {} must be positive", sample_time));
  if (!(duration > 0) || !std::isfinite(duration))
    throw UsageError(fmt::format("--duration {} must be positive", duration));
  if (duration / sample_time > 1e8)
    throw UsageError("--duration / --sample-time exceeds 1e8 samples");
  if (delay < 0 || delay > 1000) throw UsageError(fmt::format("--delay {} must be in 0..1000", delay));
  if (std::isnan(snr_db)) throw UsageError("--snr must be a number (inf for no noise)");
  if (!(amplitude > 0) || !std::isfinite(amplitude))
    throw UsageError(fmt::format("--amplitude {} must be positive", amplitude));
  if (joints.empty()) throw UsageError("--joints: at least one joint");
}

std::size_t SynthActuatorOptions::samples() const {
  return static_cast<std::size_t>(std::floor(duration / sample_time + 1e-9)) + 1;
}

SynthActuatorLog synth_actuator(const SynthActuatorOptions& opt) {
  opt.validate();
  const std::size_t n = opt.samples();
  SynthActuatorLog log;
  log.time.resize(n);
  for (std::size_t k = 0; k < n; ++k)
    log.time[k] = std::round(static_cast<double>(k) * opt.sample_time * 1e9) / 1e9;
  const ContinuousTf F = thesis_filter(opt.filter);
  for (int j : opt.joints) {
    SplitMix64 rng(opt.seed * 0x100000001B3ULL + static_cast<std::uint64_t>(j));
    std::vector<double> u(n);
    for (double& v : u) v = opt.amplitude * rng.normal();
    std::vector<double> y = F.simulate_zoh(u, opt.sample_time, opt.delay);
    if (std::isfinite(opt.snr_db)) {
      double mean = 0, var = 0;
      for (double v : y) mean += v;
      mean /= static_cast<double>(n);
      for (double v : y) var += (v - mean) * (v - mean);
      var /= static_cast<double>(n);
      const double sigma = std::sqrt(var * std::pow(10.0, -opt.snr_db / 10.0));
      for (double& v : y) v += sigma * rng.normal();
    }
    log.input.push_back(std::move(u));
    log.output.push_back(std::move(y));
  }
  return log;
}

}  // namespace teletune::ident
