#include "clothmix/ica/fastica.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "clothmix/core/error.hpp"
#include "clothmix/core/rng.hpp"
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

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * std::size_t(a.size())) == 0;
}

bool same_model(const IcaModel& a, const IcaModel& b) {
  return same_bits(a.mixing, b.mixing) && same_bits(a.unmixing, b.unmixing) &&
         same_bits(a.sources, b.sources) && same_bits(a.mean, b.mean) &&
         a.report.iterations == b.report.iterations && a.report.restarts == b.report.restarts &&
         a.report.negentropy == b.report.negentropy;
}

// clothmix never enables OpenMP, so Eigen's thread count must not matter; concurrent calls from
// two threads must not either (no shared state). Each whitening route, both storage types.
TEST(Determinism, SameBitsForEigenThreadCountsRepeatsAndConcurrentCalls) {
  const Problem p = mixture(300, 700);
  const int saved = Eigen::nbThreads();
  for (WhitenRoute route : {WhitenRoute::Gram, WhitenRoute::Randomized, WhitenRoute::Dense}) {
    IcaOptions o;
    o.components = 5;
    o.restarts = 2;
    o.seed = 11;
    o.route = route;
    Eigen::setNbThreads(1);
    const IcaModel one = decompose(p.x, o);
    const IcaModel one_again = decompose(p.x, o);
    Eigen::setNbThreads(2);
    const IcaModel two = decompose(p.x, o);
    Eigen::setNbThreads(saved);
    EXPECT_TRUE(same_model(one, one_again)) << int(route);
    EXPECT_TRUE(same_model(one, two)) << int(route);
    IcaModel ta, tb;
    std::thread a([&] { ta = decompose(p.x, o); });
    std::thread b([&] { tb = decompose(p.x, o); });
    a.join();
    b.join();
    EXPECT_TRUE(same_model(one, ta)) << int(route);
    EXPECT_TRUE(same_model(one, tb)) << int(route);
    const Eigen::MatrixXf xf = p.x.cast<float>();
    Eigen::setNbThreads(1);
    const IcaModel f1 = decompose(xf, o);
    Eigen::setNbThreads(2);
    const IcaModel f2 = decompose(xf, o);
    Eigen::setNbThreads(saved);
    EXPECT_TRUE(same_model(f1, f2)) << int(route);
  }
}

TEST(Trust, PerComponentConvergenceIsReportedInOutputOrder) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.restarts = 1;
  o.max_iter = 3;  // too few: some components are still moving
  const IcaModel m = decompose(p.x, o);
  ASSERT_EQ(m.report.component_change.size(), 5u);
  ASSERT_EQ(m.report.component_iterations.size(), 5u);
  EXPECT_FALSE(m.report.converged);
  EXPECT_FALSE(m.report.unconverged_components.empty());
  for (int i = 0; i < 5; ++i) {
    const bool listed = std::count(m.report.unconverged_components.begin(),
                                   m.report.unconverged_components.end(), i) == 1;
    EXPECT_EQ(listed, !(m.report.component_change[std::size_t(i)] < o.tol)) << i;
  }
  EXPECT_DOUBLE_EQ(
      *std::max_element(m.report.component_change.begin(), m.report.component_change.end()),
      m.report.final_change);
  EXPECT_TRUE(m.report.component_agreement.empty());  // one run: nothing to compare
  const std::vector<std::string> w = trust_warnings(m.report);
  ASSERT_FALSE(w.empty());
  EXPECT_NE(w[0].find("did not converge"), std::string::npos) << w[0];
}

TEST(Trust, DeflationReportsIterationsPerComponent) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.algorithm = Algorithm::Deflation;
  o.restarts = 1;
  const IcaModel ok = decompose(p.x, o);
  EXPECT_TRUE(ok.report.converged);
  EXPECT_TRUE(ok.report.unconverged_components.empty());
  EXPECT_EQ(*std::max_element(ok.report.component_iterations.begin(),
                              ok.report.component_iterations.end()),
            ok.report.iterations);
  for (int its : ok.report.component_iterations) EXPECT_GE(its, 1);
  EXPECT_TRUE(trust_warnings(ok.report).empty());
  o.max_iter = 2;
  const IcaModel cut = decompose(p.x, o);
  EXPECT_FALSE(cut.report.converged);
  EXPECT_FALSE(cut.report.unconverged_components.empty());
  for (int i : cut.report.unconverged_components)
    EXPECT_EQ(cut.report.component_iterations[std::size_t(i)], 2);
}

TEST(Trust, UnreproducedComponentsTriggerExtraRunsAndAreNamed) {
  const Problem p = mixture();
  IcaOptions o;
  o.components = 5;
  o.restarts = 2;
  o.max_restarts = 5;
  o.max_iter = 1;  // every run stays near its own random start
  const IcaModel m = decompose(p.x, o);
  EXPECT_EQ(m.report.restarts, 5);
  EXPECT_EQ(m.report.runs.size(), 5u);
  EXPECT_TRUE(m.report.restarts_disagree);
  ASSERT_EQ(m.report.component_agreement.size(), 5u);
  EXPECT_FALSE(m.report.unstable_components.empty());
  for (int i : m.report.unstable_components)
    EXPECT_LT(m.report.component_agreement[std::size_t(i)], 1.0 - o.restart_tolerance);
  bool named = false;
  for (const std::string& w : trust_warnings(m.report))
    named = named || w.find("restarts disagree") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(Trust, WellPosedProblemNeedsNoExtraRunsAndAllComponentsAgree) {
  const Problem p = mixture();
  IcaOptions o;  // library defaults, with 3 restarts
  o.components = 5;
  o.restarts = 3;
  const IcaModel m = decompose(p.x, o);
  EXPECT_EQ(m.report.restarts, 3);
  EXPECT_EQ(m.report.refine.pairs_rotated, 0);  // nothing to improve on a well-posed problem
  EXPECT_TRUE(m.report.converged);
  EXPECT_TRUE(m.report.unstable_components.empty());
  for (double c : m.report.component_agreement) EXPECT_GT(c, 0.999);
  for (const IcaRun& r : m.report.runs) EXPECT_EQ(r.reproduced, 5);
  EXPECT_TRUE(trust_warnings(m.report).empty());
}

// Two exactly Gaussian sources among five: their plane has no preferred rotation, so the pair
// must be flagged (not converged, or not reproduced by the restarts) and nothing else.
TEST(Trust, GaussianPairIsFlaggedNotHidden) {
  const Index n = 3000;
  Eigen::MatrixXd s = five_sources(n, 21).topRows(3);
  s.conservativeResize(5, n);
  s.bottomRows(2) = gaussian(2, n, 1.0, 22);
  const Eigen::MatrixXd a_true = random_mixing(20, 5, 23);
  const Eigen::MatrixXd x = a_true * s;
  IcaOptions o;
  o.components = 5;
  const IcaModel m = decompose(x, o);
  std::vector<int> flagged = m.report.unconverged_components;
  flagged.insert(flagged.end(), m.report.unstable_components.begin(),
                 m.report.unstable_components.end());
  flagged.insert(flagged.end(), m.report.gaussian_components.begin(),
                 m.report.gaussian_components.end());
  std::sort(flagged.begin(), flagged.end());
  flagged.erase(std::unique(flagged.begin(), flagged.end()), flagged.end());
  std::string neg;
  for (double v : m.report.jarque_bera) neg += std::to_string(v) + " ";
  ASSERT_FALSE(flagged.empty()) << neg;
  EXPECT_EQ(flagged.size(), 2u) << neg;
  EXPECT_FALSE(trust_warnings(m.report).empty());
  // Each flagged component is mostly made of the Gaussian sources 3 and 4.
  const Eigen::MatrixXd pm = m.unmixing * a_true;
  for (int i : flagged) {
    const Eigen::RowVectorXd row = pm.row(i).cwiseAbs2();
    EXPECT_GT(row.tail(2).sum() / row.sum(), 0.9) << i;
  }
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

namespace clothmix::ica {
namespace {

// A saddle of FastICA's fixed point, built exactly: two sources with the same distribution whose
// sample is symmetric under exchanging them (s0 = [u, v], s1 = [v, u]) plus three sources
// repeated in both halves (so the exchange symmetry survives the decorrelation). The start
// rotates the pair by 45°: by the symmetry, that mixture is a fixed point of the parallel
// iteration, which therefore "converges" at once with the pair unseparated (as scikit-learn does
// from such a start).
struct Saddle {
  Eigen::MatrixXd z;       // 5 × 2n, white (z zᵀ / N = I), the true sources themselves
  Eigen::MatrixXd w_init;  // the 45° start
};

Saddle exchange_symmetric_saddle(Index n, double degrees) {
  Rng rng(31);
  Eigen::MatrixXd s(5, 2 * n);
  for (Index j = 0; j < n; ++j) {
    const double u = 2.0 * rng.uniform() - 1.0, v = 2.0 * rng.uniform() - 1.0;
    s(0, j) = u, s(0, n + j) = v;
    s(1, j) = v, s(1, n + j) = u;
    const double e = rng.uniform() - 0.5;
    const double lap = (e < 0 ? 1.0 : -1.0) * std::log(1.0 - 2.0 * std::abs(e));
    const double sine = std::sin(0.0123 * double(j * 7 % 1000));
    const double burst = rng.uniform() < 0.05 ? 3.0 * rng.normal() : 0.0;
    s(2, j) = s(2, n + j) = lap;
    s(3, j) = s(3, n + j) = sine;
    s(4, j) = s(4, n + j) = burst;
  }
  s.colwise() -= s.rowwise().mean();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(s * s.transpose() / double(2 * n));
  Saddle out;
  out.z = es.eigenvectors() * es.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() *
          es.eigenvectors().transpose() * s;
  const double t = degrees * 3.14159265358979323846 / 180.0;
  out.w_init = Eigen::MatrixXd::Identity(5, 5);
  out.w_init(0, 0) = std::cos(t), out.w_init(0, 1) = std::sin(t);
  out.w_init(1, 0) = -std::sin(t), out.w_init(1, 1) = std::cos(t);
  return out;
}

IcaOptions saddle_options(const Saddle& sd, bool refine) {
  IcaOptions o;
  o.restarts = 1;
  o.init = InitMode::Given;
  o.w_init = sd.w_init;
  o.screen_starts = 0;  // one run from the saddle (screened random starts would avoid it)
  o.refine = refine;
  return o;
}

TEST(Refine, PairwiseSearchLeavesAnExactSaddleThatPlainFastIcaConvergesTo) {
  const Saddle sd = exchange_symmetric_saddle(1000, 45.0);
  IcaReport plain_report, refined_report;
  const Eigen::MatrixXd plain = fastica_rotation(sd.z, saddle_options(sd, false), plain_report);
  const Eigen::MatrixXd refined = fastica_rotation(sd.z, saddle_options(sd, true), refined_report);
  // The true mixing in z is the identity, so W_r itself is scored.
  const double before = amari_index(plain), after = amari_index(refined);
  EXPECT_TRUE(plain_report.converged);
  EXPECT_GT(before, 0.08) << "plain FastICA left the saddle: " << before;
  EXPECT_LT(std::abs(plain(0, 0)), 0.8);  // the pair is still mixed (|cos| ≈ 0.71)
  EXPECT_EQ(plain_report.refine.pairs_rotated, 0);
  EXPECT_TRUE(refined_report.converged);
  EXPECT_LT(after, 0.01) << before;
  EXPECT_GE(refined_report.refine.pairs_rotated, 1);
  EXPECT_GE(refined_report.refine.sweeps, 2);  // the last sweep finds nothing more to improve
  EXPECT_GT(refined_report.refine.gain, 0.0);
  double neg_plain = 0, neg_refined = 0;
  for (double v : plain_report.negentropy) neg_plain += v;
  for (double v : refined_report.negentropy) neg_refined += v;
  EXPECT_NEAR(neg_refined - neg_plain, refined_report.refine.gain, 1e-9 + 1e-6 * neg_refined);
}

TEST(Refine, IsDeterministicAndOffByOption) {
  const Saddle sd = exchange_symmetric_saddle(600, 45.0);
  IcaReport r1, r2;
  const Eigen::MatrixXd w1 = fastica_rotation(sd.z, saddle_options(sd, true), r1);
  const Eigen::MatrixXd w2 = fastica_rotation(sd.z, saddle_options(sd, true), r2);
  ASSERT_EQ(w1.size(), w2.size());
  EXPECT_EQ(std::memcmp(w1.data(), w2.data(), sizeof(double) * std::size_t(w1.size())), 0);
  EXPECT_EQ(r1.refine.pairs_rotated, r2.refine.pairs_rotated);
  EXPECT_EQ(r1.refine.gain, r2.refine.gain);
  IcaOptions none = saddle_options(sd, true);
  none.refine_sweeps = 0;
  IcaReport r0;
  fastica_rotation(sd.z, none, r0);
  EXPECT_EQ(r0.refine.sweeps, 0);
  EXPECT_EQ(r0.refine.pairs_rotated, 0);
  IcaOptions bad = none;
  bad.refine_angles = 1;
  EXPECT_THROW(fastica_rotation(sd.z, bad, r0), UsageError);
}

}  // namespace
}  // namespace clothmix::ica

namespace clothmix::ica {
namespace {

// Screened restarts (docs/ica.md): the starts are ranked by their total negentropy after the
// screening iterations and the best `restarts` continue; the kept run is the best of those.
TEST(Screen, ContinuesTheStartsWithTheHighestNegentropy) {
  const Eigen::MatrixXd z = testing::hard_sources(12, 800, 5);
  IcaOptions o;
  o.screen_starts = 6;
  o.screen_iterations = 5;  // short, so the starts still differ
  o.restarts = 2;
  o.refine = false;
  IcaReport r;
  const Eigen::MatrixXd w = fastica_rotation(z, o, r);
  ASSERT_EQ(r.screen_negentropy.size(), 6u);
  ASSERT_EQ(r.screen_kept.size(), 2u);
  EXPECT_EQ(r.screen_iterations, 5);
  std::vector<int> order(6);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int i, int j) {
    return r.screen_negentropy[std::size_t(i)] > r.screen_negentropy[std::size_t(j)];
  });
  EXPECT_EQ(r.screen_kept[0], order[0]);
  EXPECT_EQ(r.screen_kept[1], order[1]);
  EXPECT_GT(r.screen_negentropy[std::size_t(order[1])],
            r.screen_negentropy[std::size_t(order[2])]);  // a real ranking, not a tie
  ASSERT_EQ(r.runs.size(), 2u);
  EXPECT_EQ(r.runs[0].start, order[0]);
  EXPECT_EQ(r.runs[1].start, order[1]);
  const IcaRun& kept = r.runs[std::size_t(r.kept_restart)];
  const IcaRun& other = r.runs[std::size_t(1 - r.kept_restart)];
  EXPECT_GE(kept.total_negentropy, other.total_negentropy);
  EXPECT_GT(kept.iterations, 5);  // continued past the screen
  // The kept run's total negentropy is that of the returned rotation.
  double total = 0;
  for (double v : r.negentropy) total += v;
  EXPECT_NEAR(total, kept.total_negentropy, 1e-12 * total);
  EXPECT_EQ(w.rows(), 12);
  // Off: screen_starts ≤ restarts runs every start to the end, as before.
  o.screen_starts = 2;
  IcaReport off;
  fastica_rotation(z, o, off);
  EXPECT_TRUE(off.screen_negentropy.empty());
  EXPECT_EQ(off.runs[0].start, 0);
  EXPECT_EQ(off.runs[1].start, 1);
}

// A single start lands in a poor optimum that involves several components — the pairwise
// refinement (on in both) cannot leave it — for 3 of 20 seeds of this 24-source problem; the
// default (screened restarts) recovers every source from the same seeds.
TEST(Screen, DefaultRecoversAPoorMultiComponentOptimumOfASingleStart) {
  const Eigen::MatrixXd z = testing::hard_sources(24, 1000, 7);  // true unmixing: identity
  for (std::uint64_t seed : {8u, 18u, 19u}) {
    IcaOptions single;
    single.seed = seed;
    single.screen_starts = 0;
    IcaReport rs;
    const Eigen::MatrixXd ws = fastica_rotation(z, single, rs);
    EXPECT_LT(worst_match(ws), 0.7) << "seed " << seed;
    EXPECT_GT(amari_index(ws), 0.028) << "seed " << seed;
    IcaOptions def;
    def.seed = seed;
    IcaReport rd;
    const Eigen::MatrixXd wd = fastica_rotation(z, def, rd);
    EXPECT_GT(worst_match(wd), 0.9) << "seed " << seed;
    EXPECT_LT(amari_index(wd), 0.024) << "seed " << seed;
    EXPECT_EQ(rd.screen_negentropy.size(), 8u);
    EXPECT_GT(rd.runs[0].total_negentropy, rs.runs[0].total_negentropy) << "seed " << seed;
  }
}

// Two-cycle stop (docs/ica.md): a run whose near-flat pair flips back and forth between two
// states stops when W repeats W two iterations back (cycle_tol) instead of iterating to max_iter;
// it is still reported as not converged, names the same rotating components, and leaves every
// settled component where max_iter leaves it.
TEST(Cycle, StopsATwoCycleEarlyAndStillReportsItUnconverged) {
  // 30 sources seen through 300 noisy mixtures, whitened: seed 1 ends in a two-cycle (at
  // iteration 132 with the defaults), the others converge.
  const Eigen::MatrixXd x =
      testing::random_mixing(300, 30, 102) * testing::hard_sources(30, 1200, 2) +
      testing::gaussian(300, 1200, 0.01, 202);
  WhitenOptions wo;
  wo.components = 30;
  const Eigen::MatrixXd z = whiten(x, wo).z;
  int cycling = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    IcaOptions o;
    o.seed = seed;
    o.refine = false;
    IcaReport stop;
    const Eigen::MatrixXd ws = fastica_rotation(z, o, stop);
    const IcaRun& run = stop.runs[std::size_t(stop.kept_restart)];
    if (!run.cycle) {
      EXPECT_TRUE(stop.converged || stop.iterations == o.max_iter) << "seed " << seed;
      continue;
    }
    ++cycling;
    EXPECT_FALSE(stop.converged) << "seed " << seed;
    EXPECT_LT(stop.iterations, o.max_iter) << "seed " << seed;
    EXPECT_EQ((o.max_iter - stop.iterations) % 2, 0) << "seed " << seed;
    ASSERT_FALSE(stop.unconverged_components.empty()) << "seed " << seed;
    EXPECT_GE(stop.final_change, o.tol);
    o.stop_on_cycle = false;
    IcaReport full;
    const Eigen::MatrixXd wf = fastica_rotation(z, o, full);
    EXPECT_FALSE(full.converged) << "seed " << seed;
    EXPECT_EQ(full.iterations, o.max_iter) << "seed " << seed;
    EXPECT_FALSE(full.runs[0].cycle);
    // Every component that has settled in both runs is the same (up to sign).
    for (Index i = 0; i < ws.rows(); ++i) {
      auto listed = [&](const IcaReport& r) {
        return std::count(r.unconverged_components.begin(), r.unconverged_components.end(),
                          int(i)) > 0;
      };
      if (listed(stop) || listed(full)) continue;
      EXPECT_GT(std::abs(ws.row(i).dot(wf.row(i))), 0.999) << "seed " << seed << " row " << i;
    }
  }
  EXPECT_GT(cycling, 0);  // the data must exercise the stop
}

}  // namespace
}  // namespace clothmix::ica
