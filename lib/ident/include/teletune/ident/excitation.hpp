#pragma once
// Excitation check of an identification input (Ljung, System Identification, 13.2):
// u is persistently exciting of order n when the n x n Gram matrix of its lagged copies
//   G_ij = sum_{k = n-1}^{N-1} u[k - i] u[k - j],   i, j = 0..n-1
// is non-singular; an n-parameter linear-in-the-input model (an n-tap FIR; a continuous model of
// order m has 2m parameters) is identifiable only if u is persistently exciting of order n.
// The order reported is the numerical rank of G: the eigenvalues above `rank_tolerance` times
// the largest. A sum of s sinusoids has order 2s (plus 1 with a non-zero mean), white noise any
// order. The input is taken as logged (its mean is a DC excitation like any other frequency).
#include <vector>

namespace teletune::ident {

struct ExcitationOptions {
  int order = 6;                 ///< n: the largest order tested (>= the parameter count needed)
  double rank_tolerance = 1e-8;  ///< eigenvalue ratio below which G counts as singular
  void validate() const;
};

struct Excitation {
  int tested = 0;    ///< n
  int pe_order = 0;  ///< numerical rank of G: u is persistently exciting of this order
  std::vector<double> eigenvalue_ratios;  ///< eigenvalues of G / the largest, descending
};

/// Throws InputError if u has fewer than 2 n samples, UsageError for bad options.
Excitation persistence_of_excitation(const std::vector<double>& u, const ExcitationOptions& options = {});

}  // namespace teletune::ident
