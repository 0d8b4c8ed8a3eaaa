// The solvers' 3×3 block kernels: bit for bit Eigen's `C.noalias() += A * B` and the scalar
// half-stored symmetric product, so that the multigrid hierarchy, the CG (and every trajectory
// with them) are the same as with the plain forms.
#include "sim/detail/block_product.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "clothmix/core/rng.hpp"

namespace clothmix::sim::detail {
namespace {

// A block with entries over many magnitudes and signs, some exact zeros of either sign.
Mat3 random_block(Rng& rng) {
  Mat3 m;
  for (int e = 0; e < 9; ++e) {
    const double u = rng.uniform();
    m.data()[e] = u < 0.05 ? 0.0 : u < 0.1 ? -0.0 : rng.normal() * std::exp(6 * rng.normal());
  }
  return m;
}

bool same_bits(const Mat3& x, const Mat3& y) {
  return std::memcmp(x.data(), y.data(), sizeof(Mat3)) == 0;
}

TEST(BlockTimes, AddsTheProductBitForBitAsEigen) {
  Rng rng(7);
  for (int trial = 0; trial < 20000; ++trial) {
    const Mat3 b = random_block(rng);
    const BlockTimes times(b);
    // One B over several A, accumulating into C as the products do.
    Mat3 c = trial % 3 == 0 ? Mat3::Zero() : random_block(rng);
    Mat3 expected = c;
    for (int k = 0; k < 4; ++k) {
      const Mat3 a = random_block(rng);
      times.add_to(a, c);
      expected.noalias() += a * b;
      ASSERT_TRUE(same_bits(c, expected)) << "trial " << trial << ", A " << k << ":\n"
                                          << c << "\nvs\n"
                                          << expected;
    }
  }
}

TEST(BlockTimes, IsTheMatrixProduct) {
  Rng rng(8);
  Mat3 a, b, c;
  for (int e = 0; e < 9; ++e) {
    a.data()[e] = rng.normal();
    b.data()[e] = rng.normal();
    c.data()[e] = rng.normal();
  }
  Mat3 sum = c;
  BlockTimes(b).add_to(a, sum);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = c(i, j);
      for (int k = 0; k < 3; ++k) s += a(i, k) * b(k, j);
      EXPECT_NEAR(sum(i, j), s, 1e-14 * (1 + std::abs(s)));
    }
}

// The scalar form of half_stored_multiply (its #else branch).
template <typename T>
Eigen::VectorXd scalar_half_stored(Index nb, const std::vector<double>& d, const std::vector<T>& u,
                                   const std::vector<int>& ustart, const std::vector<int>& rows,
                                   const Eigen::VectorXd& x) {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(3 * nb);
  for (Index j = 0; j < nb; ++j) {
    const double x0 = x(3 * j), x1 = x(3 * j + 1), x2 = x(3 * j + 2);
    const double* m = d.data() + 9 * j;
    double a0 = m[0] * x0 + m[3] * x1 + m[6] * x2;
    double a1 = m[1] * x0 + m[4] * x1 + m[7] * x2;
    double a2 = m[2] * x0 + m[5] * x1 + m[8] * x2;
    for (int q = ustart[static_cast<std::size_t>(j)]; q < ustart[static_cast<std::size_t>(j) + 1];
         ++q) {
      const T* b = u.data() + 9 * static_cast<std::size_t>(q);
      const Index i = rows[static_cast<std::size_t>(q)];
      a0 += b[0] * x(i) + b[1] * x(i + 1) + b[2] * x(i + 2);
      a1 += b[3] * x(i) + b[4] * x(i + 1) + b[5] * x(i + 2);
      a2 += b[6] * x(i) + b[7] * x(i + 1) + b[8] * x(i + 2);
      y(i) += b[0] * x0 + b[3] * x1 + b[6] * x2;
      y(i + 1) += b[1] * x0 + b[4] * x1 + b[7] * x2;
      y(i + 2) += b[2] * x0 + b[5] * x1 + b[8] * x2;
    }
    y(3 * j) += a0;
    y(3 * j + 1) += a1;
    y(3 * j + 2) += a2;
  }
  return y;
}

template <typename T>
void expect_half_stored_bits(std::uint64_t seed) {
  Rng rng(seed);
  const Index nb = 300;
  std::vector<int> ustart{0}, rows;
  for (Index j = 0; j < nb; ++j) {
    for (Index i = std::max<Index>(0, j - 40); i < j; ++i)
      if (rng.uniform() < 0.15) rows.push_back(static_cast<int>(3 * i));
    ustart.push_back(static_cast<int>(rows.size()));
  }
  std::vector<double> d(9 * static_cast<std::size_t>(nb));
  for (auto& v : d) v = rng.normal() * std::exp(4 * rng.normal());
  std::vector<T> u(9 * rows.size());
  for (auto& v : u) v = static_cast<T>(rng.normal() * std::exp(4 * rng.normal()));
  Eigen::VectorXd x(3 * nb);
  for (Index i = 0; i < x.size(); ++i) x(i) = i % 13 == 0 ? 0.0 : rng.normal();
  Eigen::VectorXd y;
  half_stored_multiply(
      nb, [&](Index j) { return d.data() + 9 * j; }, u.data(), ustart.data(), rows.data(), x, y);
  const Eigen::VectorXd expected = scalar_half_stored(nb, d, u, ustart, rows, x);
  ASSERT_EQ(y.size(), expected.size());
  EXPECT_EQ(
      std::memcmp(y.data(), expected.data(), sizeof(double) * static_cast<std::size_t>(y.size())),
      0);
  // And it is the product: against the dense symmetric matrix.
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(3 * nb, 3 * nb);
  for (Index j = 0; j < nb; ++j) {
    dense.block<3, 3>(3 * j, 3 * j) = Eigen::Map<const Mat3>(d.data() + 9 * j);
    for (int q = ustart[static_cast<std::size_t>(j)]; q < ustart[static_cast<std::size_t>(j) + 1];
         ++q) {
      Mat3 b;
      for (int e = 0; e < 9; ++e) b.data()[e] = u[9 * static_cast<std::size_t>(q) + e];
      const Index i = rows[static_cast<std::size_t>(q)];
      dense.block<3, 3>(i, 3 * j) = b;
      dense.block<3, 3>(3 * j, i) = b.transpose();
    }
  }
  EXPECT_LT((dense * x - y).norm(), 1e-9 * (dense.cwiseAbs() * x.cwiseAbs()).norm());
}

TEST(HalfStoredMultiply, MatchesTheScalarFormBitForBitInDouble) {
  expect_half_stored_bits<double>(11);
}

TEST(HalfStoredMultiply, MatchesTheScalarFormBitForBitInFloat) {
  expect_half_stored_bits<float>(12);
}

}  // namespace
}  // namespace clothmix::sim::detail
