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

}  // namespace
}  // namespace clothmix::synth
