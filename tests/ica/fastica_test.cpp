#include "clothmix/ica/fastica.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cstring>
#include <string>
#include <tuple>

#include "clothmix/core/error.hpp"
#include "clothmix/ica/metrics.hpp"
#include "ica/synthetic.hpp"

namespace clothmix::ica {
namespace {

using testing::five_sources;
using testing::gaussian;
using testing::random_mixing;

struct Problem {
  Eigen::MatrixXd a_true;  // m × 5
  Eigen::MatrixXd x;       // m × n
};

Problem mixture(Index m = 24, Index n = 2000, std::uint64_t seed = 7) {
  Problem p;
  p.a_true = random_mixing(m, 5, seed);
  p.x = p.a_true * five_sources(n, seed + 1);
  p.x.colwise() += Eigen::VectorXd::LinSpaced(m, 1.0, 2.0);
  return p;
}

constexpr double kAmariGood = 0.05;

std::string fun_name(Nonlinearity f) {
  return f == Nonlinearity::LogCosh ? "LogCosh" : f == Nonlinearity::Exp ? "Exp" : "Cube";
}

class Separation : public ::testing::TestWithParam<std::tuple<Algorithm, Nonlinearity>> {};

TEST_P(Separation, RecoversKnownMixing) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.algorithm = std::get<0>(GetParam());
  o.fun = std::get<1>(GetParam());
  o.restarts = 3;
  o.max_iter = 400;
  const IcaModel m = decompose(p.x, o);
  EXPECT_TRUE(m.report.converged);
  EXPECT_LT(amari_index(m.unmixing, p.a_true), kAmariGood);
  EXPECT_EQ(m.report.negentropy.size(), 5u);
  EXPECT_EQ(m.report.runs.size(), 3u);
  EXPECT_GT(m.report.iterations, 0);
}

INSTANTIATE_TEST_SUITE_P(
    AlgorithmsAndNonlinearities, Separation,
    ::testing::Combine(::testing::Values(Algorithm::Parallel, Algorithm::Deflation),
                       ::testing::Values(Nonlinearity::LogCosh, Nonlinearity::Exp,
                                         Nonlinearity::Cube)),
    [](const auto& param_info) {
      return std::string(std::get<0>(param_info.param) == Algorithm::Parallel ? "Parallel"
                                                                              : "Deflation") +
             fun_name(std::get<1>(param_info.param));
    });

TEST(Decompose, ShapesAndUnitVarianceSources) {
  const Problem p = mixture(30, 600);
  IcaOptions o;
  o.components = 5;
  const IcaModel m = decompose(p.x, o);
  EXPECT_EQ(m.mixing.rows(), 30);
  EXPECT_EQ(m.mixing.cols(), 5);
  EXPECT_EQ(m.unmixing.rows(), 5);
  EXPECT_EQ(m.unmixing.cols(), 30);
  EXPECT_EQ(m.sources.rows(), 5);
  EXPECT_EQ(m.sources.cols(), 600);
  EXPECT_EQ(m.mean.size(), 30);
  const Eigen::MatrixXd cov = m.sources * m.sources.transpose() / 600.0;
  EXPECT_LT((cov - Eigen::MatrixXd::Identity(5, 5)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((m.unmixing * m.mixing - Eigen::MatrixXd::Identity(5, 5)).cwiseAbs().maxCoeff(), 1e-9);
  // s = W (x − mean).
  const Eigen::MatrixXd s = m.unmixing * (p.x.colwise() - m.mean);
  EXPECT_LT((s - m.sources).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Decompose, ReconstructionEqualsRankAPcaReconstruction) {
  Problem p = mixture(40, 500);
  p.x += gaussian(40, 500, 0.05, 99);  // full rank, so truncation matters
  IcaOptions o;
  o.components = 5;
  const IcaModel m = decompose(p.x, o);
  const Eigen::MatrixXd xc = p.x.colwise() - p.x.rowwise().mean();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(xc, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::MatrixXd pca = svd.matrixU().leftCols(5) *
                              svd.singularValues().head(5).asDiagonal() *
                              svd.matrixV().leftCols(5).transpose();
  const Eigen::MatrixXd ica = m.mixing * m.sources;
  EXPECT_LT((ica - pca).cwiseAbs().maxCoeff(), 1e-9 * pca.cwiseAbs().maxCoeff());
}

TEST(Decompose, OrderIsByVarianceAndSignRuleHolds) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  const IcaModel m = decompose(p.x, o);
  for (Index i = 0; i < 5; ++i) {
    if (i > 0) {
      EXPECT_GE(m.mixing.col(i - 1).squaredNorm(), m.mixing.col(i).squaredNorm());
      EXPECT_GE(m.report.component_variance[std::size_t(i - 1)],
                m.report.component_variance[std::size_t(i)]);
    }
    Index arg = 0;
    m.mixing.col(i).cwiseAbs().maxCoeff(&arg);
    EXPECT_GT(m.mixing(arg, i), 0.0);
  }
  double sum = 0;
  for (double v : m.report.component_variance) sum += v;
  EXPECT_NEAR(sum, m.report.explained_variance, 1e-12);
}

TEST(Decompose, SameSeedGivesSameBits) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.restarts = 2;
  o.seed = 42;
  const IcaModel m1 = decompose(p.x, o);
  const IcaModel m2 = decompose(p.x, o);
  ASSERT_EQ(m1.sources.size(), m2.sources.size());
  EXPECT_EQ(std::memcmp(m1.sources.data(), m2.sources.data(),
                        sizeof(double) * std::size_t(m1.sources.size())),
            0);
  EXPECT_EQ(std::memcmp(m1.mixing.data(), m2.mixing.data(),
                        sizeof(double) * std::size_t(m1.mixing.size())),
            0);
}

TEST(Decompose, RandomizedRouteIsDeterministicAndSeparates) {
  const Problem p = mixture(600, 400);
  IcaOptions o;
  o.components = 5;
  o.route = WhitenRoute::Randomized;
  const IcaModel m1 = decompose(p.x, o);
  const IcaModel m2 = decompose(p.x, o);
  EXPECT_EQ(m1.report.whitening_route, "randomized");
  EXPECT_EQ(std::memcmp(m1.unmixing.data(), m2.unmixing.data(),
                        sizeof(double) * std::size_t(m1.unmixing.size())),
            0);
  EXPECT_LT(amari_index(m1.unmixing, p.a_true), kAmariGood);
}

TEST(Decompose, Float32StorageSeparatesLikeDouble) {
  const Problem p = mixture(60, 1500);
  IcaOptions o;
  o.components = 5;
  const IcaModel md = decompose(p.x, o);
  const IcaModel mf = decompose(Eigen::MatrixXf(p.x.cast<float>()), o);
  EXPECT_LT(amari_index(mf.unmixing, p.a_true), kAmariGood);
  EXPECT_LT((mf.sources - md.sources).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Decompose, RankDeficientInputChoosesRankByVariance) {
  const Problem p = mixture(30, 800);  // rank 5
  IcaOptions o;
  o.variance = 1.0;
  const IcaModel m = decompose(p.x, o);
  EXPECT_EQ(m.report.components, 5);
  EXPECT_EQ(m.report.rank, 5);
  EXPECT_LT(amari_index(m.unmixing, p.a_true), kAmariGood);
}

TEST(Decompose, RejectsMoreComponentsThanRank) {
  const Problem p = mixture(30, 800);
  IcaOptions o;
  o.components = 7;
  EXPECT_THROW(decompose(p.x, o), UsageError);
}

TEST(Decompose, RejectsNanInfAndTinyInputs) {
  Problem p = mixture(10, 100);
  p.x(2, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(decompose(p.x), UsageError);
  EXPECT_THROW(decompose(Eigen::MatrixXd(gaussian(1, 100, 1.0, 3))), UsageError);
}

TEST(Decompose, RejectsBadOptions) {
  const Problem p = mixture(10, 100);
  IcaOptions o;
  o.components = 3;
  o.restarts = 0;
  EXPECT_THROW(decompose(p.x, o), UsageError);
  o.restarts = 1;
  o.init = InitMode::Given;
  o.w_init = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_THROW(decompose(p.x, o), UsageError);
  o.init = InitMode::Random;
  o.logcosh_alpha = 3.0;
  EXPECT_THROW(decompose(p.x, o), UsageError);
}

TEST(Decompose, IdentityAndGivenStartsAreUsed) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.init = InitMode::Identity;
  const IcaModel mi = decompose(p.x, o);
  o.init = InitMode::Given;
  o.w_init = Eigen::MatrixXd::Identity(5, 5);
  const IcaModel mg = decompose(p.x, o);
  EXPECT_EQ(std::memcmp(mi.sources.data(), mg.sources.data(),
                        sizeof(double) * std::size_t(mi.sources.size())),
            0);
  EXPECT_LT(amari_index(mi.unmixing, p.a_true), kAmariGood);
}

TEST(Decompose, RestartsAgreeOnAWellPosedProblem) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.restarts = 4;
  const IcaModel m = decompose(p.x, o);
  EXPECT_FALSE(m.report.restarts_disagree) << m.report.restart_max_amari;
  EXPECT_EQ(m.report.runs[std::size_t(m.report.kept_restart)].amari_to_kept, 0.0);
  for (const IcaRun& r : m.report.runs)
    EXPECT_LE(r.total_negentropy,
              m.report.runs[std::size_t(m.report.kept_restart)].total_negentropy);
}

TEST(Decompose, ReportsDisagreementWhenRunsStopEarly) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.restarts = 3;
  o.max_iter = 1;  // no run converges: the rotations stay near their different starts
  const IcaModel m = decompose(p.x, o);
  EXPECT_FALSE(m.report.converged);
  EXPECT_TRUE(m.report.restarts_disagree);
  EXPECT_GT(m.report.restart_max_amari, 0.05);
}

TEST(Decompose, ReportsProgressAndCancels) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  int events = 0;
  o.progress = [&](const ProgressEvent&) {
    ++events;
    return true;
  };
  decompose(p.x, o);
  EXPECT_GT(events, 0);
  o.progress = [](const ProgressEvent& e) { return e.stage != "fastica"; };
  EXPECT_THROW(decompose(p.x, o), Cancelled);
}

}  // namespace
}  // namespace clothmix::ica
