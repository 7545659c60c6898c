#pragma once
// Seeded test signals shared by the identification tests.
#include <cstdint>
#include <random>
#include <vector>

namespace teletune::ident::test {

/// n samples of seeded zero-mean, unit-variance white Gaussian noise.
inline std::vector<double> white(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  std::vector<double> v(n);
  for (double& x : v) x = n01(rng);
  return v;
}

}  // namespace teletune::ident::test
