#pragma once
// The benchmark's source generator (docs/ica.md, "Benchmark", `--data independent`), shared by
// bench/ica_bench.cpp and the ica tests (tests/ica/synthetic.hpp `hard_sources`), so the tests'
// hard problems are the benchmark's data. Header-only; depends on Eigen and clothmix::Rng only.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "clothmix/core/rng.hpp"
#include "clothmix/core/types.hpp"

namespace clothmix::ica::bench_sources {

inline constexpr double kPi = 3.14159265358979323846;

/// Smooth Gaussian noise: white noise through a moving average of `width` frames, twice.
inline Eigen::VectorXd smooth_noise(Index n, Index width, Rng& rng) {
  Eigen::VectorXd v(n + 2 * width);
  for (Index j = 0; j < v.size(); ++j) v(j) = rng.normal();
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(v.size());
    for (Index j = 0; j < v.size(); ++j) {
      const Index lo = std::max<Index>(0, j - width / 2);
      const Index hi = std::min<Index>(v.size() - 1, j + width / 2);
      w(j) = v.segment(lo, hi - lo + 1).mean();
    }
    v = w;
  }
  Eigen::VectorXd out = v.segment(width, n);
  out.array() -= out.mean();
  return out / std::sqrt(out.squaredNorm() / double(n));
}

/// k independent sources over n frames for which a good separation exists but FastICA's fixed
/// point has poor local optima for some starts (docs/ica.md, "Benchmark"):
///   i % 6 == 0: sway, a sine of 15–55 cycles plus 0.3 smooth noise (sub-Gaussian; these five
///               have nearly the same distribution),
///   i % 6 == 1: saturated noise tanh(2.5 g) (sub-Gaussian),
///   i % 6 == 2: cubed noise g³ (super-Gaussian),
///   i % 6 == 3: exponentiated noise e^{1.2 g} (skewed),
///   i % 6 == 4: sparse bursts (g − 1.5)₊² (very super-Gaussian),
///   i % 6 == 5: weakly non-Gaussian, alternately g + 0.25 g² (slightly skewed) and
///               sign(g) |g|^1.4 (slightly super-Gaussian),
/// where g is Gaussian noise through a 3-frame moving average applied twice (smooth, but with
/// enough independent samples in n frames). The rows are then symmetrically decorrelated,
/// s ← (s sᵀ/n)^{-1/2} s, so that the true sources are exactly uncorrelated over the window and
/// the true unmixing is an exact rotation of the whitened data.
inline Eigen::MatrixXd independent_sources(Index k, Index n, Rng& rng) {
  Eigen::MatrixXd s(k, n);
  for (Index i = 0; i < k; ++i) {
    const Eigen::VectorXd g = smooth_noise(n, 3, rng);
    const double f = 15.0 + 40.0 * rng.uniform(), phi = 2 * kPi * rng.uniform();
    const bool skewed = (i / 6) % 2 == 0;
    for (Index j = 0; j < n; ++j) {
      const double t = double(j) / double(n), x = g(j);
      double v = 0;
      switch (i % 6) {
        case 0:
          v = std::sin(2 * kPi * f * t + phi) + 0.3 * x;
          break;
        case 1:
          v = std::tanh(2.5 * x);
          break;
        case 2:
          v = x * x * x;
          break;
        case 3:
          v = std::exp(1.2 * x);
          break;
        case 4:
          v = x > 1.5 ? (x - 1.5) * (x - 1.5) : 0.0;
          break;
        default:
          v = skewed ? x + 0.25 * x * x : (x < 0 ? -1.0 : 1.0) * std::pow(std::abs(x), 1.4);
          break;
      }
      s(i, j) = v;
    }
    s.row(i).array() -= s.row(i).mean();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(s * s.transpose() / double(n));
  return es.eigenvectors() * es.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() *
         es.eigenvectors().transpose() * s;
}

}  // namespace clothmix::ica::bench_sources
