#pragma once
// Synthetic ICA problems with known sources and mixing, for the ica tests.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "../../bench/ica_sources.hpp"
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

/// k independent smooth sources over n samples: the benchmark's generator
/// (bench/ica_sources.hpp `independent_sources`, shared): by i % 6 a sine of 15–55 cycles + 0.3
/// noise, tanh(2.5 g), g³, e^{1.2 g}, sparse bursts (g − 1.5)₊², and a weakly non-Gaussian one
/// (g + 0.25 g² or sign(g) |g|^1.4), g = Gaussian noise through a 3-sample moving average twice;
/// then symmetrically decorrelated, so the rows are white (s sᵀ / n = I) and the true unmixing
/// of s is the identity. FastICA has poor optima involving several components on such data.
inline Eigen::MatrixXd hard_sources(Index k, Index n, std::uint64_t seed) {
  Rng rng(seed);
  return bench_sources::independent_sources(k, n, rng);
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
