// Reconstruction (METHOD.md §4.1, §4.3): domains, boundary frames, residual vs plain.
#include "clothmix/synth/reconstruct.hpp"

#include <gtest/gtest.h>

#include "synth/fixtures.hpp"

namespace clothmix::synth {
namespace {

using testing::hand_decomposition;

TEST(Reconstruct, BoundaryFramesAreZeroInVelocityDomain) {
  const Decomposition d = hand_decomposition({7, 5, 6}, Domain::Velocity);
  for (const MotionSpan& span : d.spans) EXPECT_TRUE(d.data.col(span.offset).isZero(0));
  EXPECT_EQ(d.spans[1].offset, 7);
  EXPECT_EQ(d.spans[2].offset, 12);
  EXPECT_EQ(d.column_ref(13).motion, 2);
  EXPECT_EQ(d.column_ref(13).frame, 1);
  EXPECT_FALSE(d.data.col(1).isZero(0));
  const Decomposition p = hand_decomposition({7, 5}, Domain::Position);
  EXPECT_EQ(p.data.leftCols(7), p.motions[0].X);
}

TEST(Reconstruct, VelocityPositionRoundTrip) {
  const Decomposition d = hand_decomposition({9, 9}, Domain::Velocity);
  for (int k = 0; k < 2; ++k) {
    const MotionSpan& span = d.spans[k];
    const Frames x = to_positions(d, d.data.middleCols(span.offset, span.frames), k);
    EXPECT_LE((x - d.motions[k].X).cwiseAbs().maxCoeff(), 1e-13);
  }
}

TEST(Reconstruct, PlainEqualsResidualWithoutTruncation) {
  const Decomposition d = hand_decomposition({8, 8}, Domain::Position);
  Eigen::MatrixXd edited = d.model.sources;
  edited.middleCols(2, 3) *= 0.5;
  const Eigen::MatrixXd res = reconstruct_data(d, edited, 0);
  const Eigen::MatrixXd plain = reconstruct_data(d, edited, 0, {.mode = ReconstructMode::Plain});
  EXPECT_LE((res - plain).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Reconstruct, ResidualKeepsTruncatedDetail) {
  const Decomposition d = hand_decomposition({8, 8}, Domain::Position, /*components=*/3);
  const Eigen::MatrixXd& s = d.model.sources;
  const mesh::Motion res = reconstruct_motion(d, s, 0);
  const mesh::Motion plain = reconstruct_motion(d, s, 0, {.mode = ReconstructMode::Plain});
  EXPECT_EQ(res.X, d.motions[0].X);  // nothing edited: residual is the input exactly
  EXPECT_GT((plain.X - d.motions[0].X).cwiseAbs().maxCoeff(), 1e-6);  // plain loses detail
}

TEST(Reconstruct, ResidualIsLinearInTheEdit) {
  // x'_j − x_j = A (s'_j − s_j) column by column in the position domain.
  const Decomposition d = hand_decomposition({6, 6}, Domain::Position, 4);
  Eigen::MatrixXd edited = d.model.sources;
  edited.col(3) += Eigen::VectorXd::Ones(4);
  const mesh::Motion out = reconstruct_motion(d, edited, 0);
  const Eigen::VectorXd expect = d.motions[0].X.col(3) + d.model.mixing * Eigen::VectorXd::Ones(4);
  EXPECT_LE((out.X.col(3) - expect).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_EQ(out.X.col(4), d.motions[0].X.col(4));
}

TEST(Reconstruct, ScaledResidualTreatsTheTruncatedPartLikeUnselectedComponents) {
  // Weighted α, β = 0 over all components of frames [3, 9): every component is scaled by α, and
  // with ResidualMode::Scaled so is what PCA dropped: x'_j = α x_j + (1 − α) mean exactly, as if
  // nothing had been truncated. Kept leaves the residual r_j at full weight.
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    const Decomposition d = hand_decomposition({12, 10}, domain, /*components=*/4);
    EditSpec e;
    e.target_frames = {3, 9};
    e.sources = {EditSource{1, {}, 1.0}};
    e.alpha = 0.3;
    e.beta = 0.0;
    e.constrain = false;
    const double alpha = 0.3;
    const SynthesisResult scaled = synthesize(d, {e}, {.residual = ResidualMode::Scaled});
    ASSERT_EQ(scaled.plans.size(), 1u);
    EXPECT_DOUBLE_EQ(scaled.plans[0].residual, alpha);
    EXPECT_DOUBLE_EQ(scaled.residual_scale(5), alpha);
    EXPECT_DOUBLE_EQ(scaled.residual_scale(1), 1.0);
    const SynthesisResult kept = synthesize(d, {e}, {.residual = ResidualMode::Kept});
    const Eigen::MatrixXd x = d.data.leftCols(12);
    const Eigen::MatrixXd r = truncation_residual(d, 0, 12);
    ASSERT_GT(r.cwiseAbs().maxCoeff(), 1e-6);  // something was truncated
    const Eigen::MatrixXd xs =
        reconstruct_data(d, scaled.edited_sources, 0, {.residual_scale = scaled.residual_scale});
    const Eigen::MatrixXd xk = reconstruct_data(d, kept.edited_sources, 0);
    for (Index j = 0; j < 12; ++j) {
      const bool edited = j >= 3 && j < 9;
      const Eigen::VectorXd expect_scaled =
          edited ? Eigen::VectorXd(alpha * x.col(j) + (1 - alpha) * d.model.mean)
                 : Eigen::VectorXd(x.col(j));
      EXPECT_LE((xs.col(j) - expect_scaled).cwiseAbs().maxCoeff(), 1e-12) << j;
      const Eigen::VectorXd expect_kept =
          edited ? Eigen::VectorXd(expect_scaled + (1 - alpha) * r.col(j))
                 : Eigen::VectorXd(x.col(j));
      EXPECT_LE((xk.col(j) - expect_kept).cwiseAbs().maxCoeff(), 1e-12) << j;
    }
    // The positions follow from the same data (integrated in the velocity domain).
    const Frames p = to_positions(d, xs, 0);
    EXPECT_LE((scaled.motions[0].X - p).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Reconstruct, ScaledResidualIsOneForSwapAndAdd) {
  const Decomposition d = hand_decomposition({10, 10}, Domain::Velocity, 4);
  for (EditMode mode : {EditMode::Swap, EditMode::Add}) {
    EditSpec e;
    e.mode = mode;
    e.sources = {EditSource{1, {}, 1.0}};
    const SynthesisResult scaled = synthesize(d, {e}, {.residual = ResidualMode::Scaled});
    const SynthesisResult kept = synthesize(d, {e}, {.residual = ResidualMode::Kept});
    EXPECT_DOUBLE_EQ(scaled.plans[0].residual, 1.0);
    EXPECT_EQ(scaled.motions[0].X, kept.motions[0].X) << to_string(mode);
  }
}

TEST(Reconstruct, IdentityEditReproducesTheInputWithScaledResidual) {
  const Decomposition d = hand_decomposition({10, 10}, Domain::Velocity, 4);
  EditSpec e;
  e.sources = {EditSource{1, {}, 1.0}};
  e.alpha = 1.0;
  e.beta = 0.0;
  e.constrain = false;
  const SynthesisResult r = synthesize(d, {e});
  EXPECT_EQ(r.motions[0].X, d.motions[0].X);
}

}  // namespace
}  // namespace clothmix::synth
