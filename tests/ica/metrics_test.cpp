#include "clothmix/ica/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "clothmix/core/error.hpp"

namespace clothmix::ica {
namespace {

TEST(AmariIndex, IsZeroForScaledPermutation) {
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(3, 3);
  p(0, 2) = 2.0;
  p(1, 0) = -0.5;
  p(2, 1) = 7.0;
  EXPECT_DOUBLE_EQ(amari_index(p), 0.0);
}

TEST(AmariIndex, IsOneForUniformMatrix) {
  EXPECT_DOUBLE_EQ(amari_index(Eigen::MatrixXd::Ones(4, 4)), 1.0);
}

TEST(AmariIndex, GrowsWithCrossTalk) {
  Eigen::MatrixXd p = Eigen::MatrixXd::Identity(2, 2);
  p(0, 1) = 0.1;
  const double small = amari_index(p);
  p(0, 1) = 0.5;
  EXPECT_GT(amari_index(p), small);
  EXPECT_NEAR(small, 2 * 0.1 / 4.0, 1e-15);  // row 0 and column 1 each contribute 0.1
}

TEST(AmariIndex, OfProductMatchesOfMatrix) {
  Eigen::MatrixXd a(3, 2);
  a << 1, 0, 0, 1, 1, 1;
  Eigen::MatrixXd w(2, 3);
  w << 1, 0, 0, 0, 1, 0;
  EXPECT_DOUBLE_EQ(amari_index(w, a), 0.0);
}

TEST(AmariIndex, RejectsNonSquareAndShapeMismatch) {
  EXPECT_THROW(amari_index(Eigen::MatrixXd::Ones(2, 3)), UsageError);
  EXPECT_THROW(amari_index(Eigen::MatrixXd::Ones(2, 3), Eigen::MatrixXd::Ones(2, 2)), UsageError);
}

TEST(WorstMatch, IsOneForAScaledPermutationAndAboutCos45ForAMixedPair) {
  Eigen::MatrixXd p(3, 3);
  p << 0, -2, 0, 0.5, 0, 0, 0, 0, 3;
  EXPECT_DOUBLE_EQ(worst_match(p), 1.0);
  const double c = std::sqrt(0.5);
  Eigen::MatrixXd q(3, 3);
  q << c, c, 0, -c, c, 0, 0, 0, 1;  // sources 0 and 1 left mixed at 45°
  EXPECT_NEAR(worst_match(q), c, 1e-15);
  q.row(0).setZero();  // a zero estimate recovers nothing
  EXPECT_NEAR(worst_match(q), c, 1e-15);
}

}  // namespace
}  // namespace clothmix::ica
