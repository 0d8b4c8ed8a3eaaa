#include "clothmix/ica/whiten.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <string>

#include "clothmix/core/error.hpp"
#include "ica/synthetic.hpp"

namespace clothmix::ica {
namespace {

using testing::gaussian;
using testing::random_mixing;

/// m × n data of rank `k` with singular values spread over [10, 100] plus Gaussian noise.
Eigen::MatrixXd low_rank_plus_noise(Index m, Index n, Index k, double noise, std::uint64_t seed) {
  const Eigen::MatrixXd u =
      Eigen::HouseholderQR<Eigen::MatrixXd>(random_mixing(m, k, seed)).householderQ() *
      Eigen::MatrixXd::Identity(m, k);
  const Eigen::MatrixXd v =
      Eigen::HouseholderQR<Eigen::MatrixXd>(random_mixing(n, k, seed + 1)).householderQ() *
      Eigen::MatrixXd::Identity(n, k);
  Eigen::VectorXd d(k);
  for (Index i = 0; i < k; ++i) d(i) = 100.0 - 90.0 * double(i) / double(k - 1);
  Eigen::MatrixXd x = u * d.asDiagonal() * v.transpose() + gaussian(m, n, noise, seed + 2);
  x.colwise() += Eigen::VectorXd::LinSpaced(m, -3.0, 5.0);  // row offsets to be removed
  return x;
}

WhitenOptions with_route(WhitenRoute route, int k) {
  WhitenOptions o;
  o.components = k;
  o.route = route;
  o.power_iterations = 3;
  return o;
}

double projector_gap(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a * a.transpose() - b * b.transpose()).cwiseAbs().maxCoeff();
}

class WhitenRoutes : public ::testing::TestWithParam<WhitenRoute> {};

TEST_P(WhitenRoutes, AgreesWithDenseSvdOnTopSubspace) {
  const Eigen::MatrixXd x = low_rank_plus_noise(300, 120, 8, 1e-2, 11);
  const Whitening dense = whiten(x, with_route(WhitenRoute::Dense, 8));
  const Whitening w = whiten(x, with_route(GetParam(), 8));
  ASSERT_EQ(w.z.rows(), 8);
  EXPECT_LT(projector_gap(w.basis, dense.basis), 1e-8);
  EXPECT_LT(
      projector_gap(w.z.transpose() / std::sqrt(120.0), dense.z.transpose() / std::sqrt(120.0)),
      1e-8);
  EXPECT_LT((w.singular - dense.singular).cwiseAbs().maxCoeff(), 1e-8 * dense.singular(0));
  EXPECT_NEAR(w.total_ss, dense.total_ss, 1e-9 * dense.total_ss);
  EXPECT_NEAR(w.explained, dense.explained, 1e-10);
}

// The randomized route centres double data by a rank-1 correction instead of subtracting the
// mean from a copy: with offsets 10⁴ times the spread of the rows (vertex positions far from the
// origin) it must still agree with the dense SVD of the explicitly centred data.
TEST(Whiten, RandomizedRankOneCentringHandlesLargeOffsets) {
  Eigen::MatrixXd x = low_rank_plus_noise(300, 120, 8, 1e-2, 12);
  x.colwise() += Eigen::VectorXd::LinSpaced(300, 1e4, 3e4);
  const Whitening dense = whiten(x, with_route(WhitenRoute::Dense, 8));
  const Whitening w = whiten(x, with_route(WhitenRoute::Randomized, 8));
  EXPECT_LT(projector_gap(w.basis, dense.basis), 1e-8);
  EXPECT_LT((w.singular - dense.singular).cwiseAbs().maxCoeff(), 1e-8 * dense.singular(0));
  EXPECT_NEAR(w.total_ss, dense.total_ss, 1e-9 * dense.total_ss);
  EXPECT_LT((w.mean - dense.mean).cwiseAbs().maxCoeff(), 1e-9);
}

TEST_P(WhitenRoutes, GivesUnitCovarianceAndOrthonormalBasis) {
  const Eigen::MatrixXd x = low_rank_plus_noise(200, 90, 6, 1e-2, 5);
  const Whitening w = whiten(x, with_route(GetParam(), 6));
  const Eigen::MatrixXd cov = w.z * w.z.transpose() / 90.0;
  EXPECT_LT((cov - Eigen::MatrixXd::Identity(6, 6)).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((w.basis.transpose() * w.basis - Eigen::MatrixXd::Identity(6, 6)).cwiseAbs().maxCoeff(),
            1e-10);
  EXPECT_LT((w.mean - x.rowwise().mean()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(std::abs(w.z.row(0).mean()), 1e-10);
}

TEST_P(WhitenRoutes, RejectsMoreComponentsThanRank) {
  const Eigen::MatrixXd x = random_mixing(40, 4, 3) * random_mixing(4, 100, 4);
  try {
    whiten(x, with_route(GetParam(), 6));
    FAIL() << "expected UsageError";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("rank 4"), std::string::npos) << e.what();
  }
  const Whitening w = whiten(x, with_route(GetParam(), 4));
  EXPECT_EQ(w.rank, 4);
  EXPECT_NEAR(w.explained, 1.0, 1e-12);
}

TEST_P(WhitenRoutes, ChoosesComponentsByVarianceCappedAtRank) {
  const Eigen::MatrixXd x = random_mixing(40, 4, 3) * random_mixing(4, 100, 4);
  WhitenOptions o = with_route(GetParam(), 0);
  o.variance = 1.0;
  const Whitening w = whiten(x, o);
  EXPECT_EQ(w.z.rows(), 4);
}

INSTANTIATE_TEST_SUITE_P(AllRoutes, WhitenRoutes,
                         ::testing::Values(WhitenRoute::Gram, WhitenRoute::Randomized,
                                           WhitenRoute::Dense),
                         [](const auto& param_info) {
                           switch (param_info.param) {
                             case WhitenRoute::Gram:
                               return std::string("Gram");
                             case WhitenRoute::Randomized:
                               return std::string("Randomized");
                             default:
                               return std::string("Dense");
                           }
                         });

TEST(Whiten, ByVarianceKeepsTheSmallestCountReachingTheTarget) {
  const Eigen::MatrixXd x = low_rank_plus_noise(150, 80, 5, 1e-3, 9);
  WhitenOptions o;
  o.variance = 0.999;
  const Whitening w = whiten(x, o);
  ASSERT_GE(w.explained, 0.999);
  // One component fewer would not reach the target.
  const double without_last =
      (w.singular.squaredNorm() - w.singular.tail(1).squaredNorm()) / w.total_ss;
  EXPECT_LT(without_last, 0.999);
  EXPECT_EQ(w.z.rows(), 5);
}

TEST(Whiten, MaxComponentsCapsACountByVarianceOnEveryRoute) {
  const Eigen::MatrixXd x = low_rank_plus_noise(150, 80, 5, 1e-3, 9);
  for (WhitenRoute route : {WhitenRoute::Gram, WhitenRoute::Dense, WhitenRoute::Randomized}) {
    WhitenOptions o;
    o.variance = 0.999;
    o.route = route;
    o.max_components = 3;
    const Whitening w = whiten(x, o);
    EXPECT_EQ(w.z.rows(), 3) << w.route;
    EXPECT_LT(w.explained, 0.999) << w.route;
    // The count the target asked for (the randomized basis, cap + oversampling, holds it too).
    EXPECT_EQ(w.variance_components, 5) << w.route;
    o.max_components = 8;  // above what the target needs: no effect
    EXPECT_EQ(whiten(x, o).z.rows(), 5) << w.route;
  }
}

TEST(Whiten, Float32StorageMatchesDouble) {
  const Eigen::MatrixXd x = low_rank_plus_noise(300, 120, 8, 1e-2, 21);
  const Eigen::MatrixXf xf = x.cast<float>();
  for (WhitenRoute r : {WhitenRoute::Gram, WhitenRoute::Randomized}) {
    const Whitening wd = whiten(Eigen::MatrixXd(xf.cast<double>()), with_route(r, 8));
    const Whitening wf = whiten(xf, with_route(r, 8));
    EXPECT_LT(projector_gap(wf.basis, wd.basis), 1e-12);
    EXPECT_LT((wf.singular - wd.singular).cwiseAbs().maxCoeff(), 1e-12 * wd.singular(0));
  }
}

TEST(Whiten, AutoRouteFollowsShape) {
  EXPECT_EQ(choose_route(12675, 1200, 30, 10, 2), WhitenRoute::Randomized);
  EXPECT_EQ(choose_route(49923, 2000, 40, 10, 2), WhitenRoute::Randomized);
  EXPECT_EQ(choose_route(1200, 500, 0, 10, 2), WhitenRoute::Gram);
  EXPECT_EQ(choose_route(1200, 500, 300, 10, 2), WhitenRoute::Gram);
  EXPECT_EQ(choose_route(30, 200, 3, 10, 2), WhitenRoute::Dense);
}

TEST(Whiten, RejectsNonFiniteInput) {
  Eigen::MatrixXd x = gaussian(10, 20, 1.0, 1);
  x(3, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(whiten(x), UsageError);
  x(3, 4) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(whiten(x), UsageError);
}

TEST(Whiten, RejectsSingleRowOrColumn) {
  EXPECT_THROW(whiten(gaussian(1, 50, 1.0, 1)), UsageError);
  EXPECT_THROW(whiten(gaussian(50, 1, 1.0, 1)), UsageError);
}

TEST(Whiten, RejectsBadVarianceFraction) {
  WhitenOptions o;
  o.variance = 1.5;
  EXPECT_THROW(whiten(gaussian(10, 20, 1.0, 1), o), UsageError);
}

TEST(Whiten, CancelsWhenProgressSaysStop) {
  WhitenOptions o = with_route(WhitenRoute::Gram, 3);
  o.progress = [](const ProgressEvent&) { return false; };
  EXPECT_THROW(whiten(gaussian(3000, 40, 1.0, 1), o), Cancelled);
}

}  // namespace
}  // namespace clothmix::ica
