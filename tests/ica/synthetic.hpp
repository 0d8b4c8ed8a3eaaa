#pragma once
// Synthetic ICA problems with known sources and mixing, for the ica tests.
#include <cmath>

#include "clothmix/core/rng.hpp"
#include "clothmix/core/types.hpp"

namespace clothmix::ica::testing {

/// Five sources (5 × n): sine, square, sawtooth (sub-Gaussian), Laplacian, sparse bursts
/// (super-Gaussian); each zero-mean, unit-variance.
inline Eigen::MatrixXd five_sources(Index n, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd s(5, n);
  for (Index j = 0; j < n; ++j) {
    const double t = double(j) / double(n);
    s(0, j) = std::sin(2 * 3.14159265358979 * 7.0 * t);
    s(1, j) = std::sin(2 * 3.14159265358979 * 3.0 * t + 0.4) >= 0 ? 1.0 : -1.0;
    s(2, j) = 2.0 * (11.0 * t - std::floor(11.0 * t)) - 1.0;
    const double u = rng.uniform() - 0.5;
    s(3, j) = (u < 0 ? 1.0 : -1.0) * std::log(1.0 - 2.0 * std::abs(u));
    s(4, j) = rng.uniform() < 0.05 ? rng.normal() * 5.0 : 0.0;
  }
  for (Index i = 0; i < s.rows(); ++i) {
    s.row(i).array() -= s.row(i).mean();
    s.row(i) /= std::sqrt(s.row(i).squaredNorm() / double(n));
  }
  return s;
}

/// An m × k Gaussian mixing matrix.
inline Eigen::MatrixXd random_mixing(Index m, Index k, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd a(m, k);
  for (Index j = 0; j < k; ++j)
    for (Index i = 0; i < m; ++i) a(i, j) = rng.normal();
  return a;
}

/// An m × n Gaussian matrix scaled by `sigma`.
inline Eigen::MatrixXd gaussian(Index m, Index n, double sigma, std::uint64_t seed) {
  return random_mixing(m, n, seed) * sigma;
}

}  // namespace clothmix::ica::testing
