// Edits, all one formula (METHOD.md §4.3), and §5's identity / full-swap claims, on hand-made
// models.
#include "clothmix/synth/edit.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "clothmix/synth/reconstruct.hpp"
#include "synth/fixtures.hpp"

namespace clothmix::synth {
namespace {

using testing::hand_decomposition;

EditSpec weighted(int target, FrameRange t, int source, FrameRange s) {
  EditSpec e;
  e.target = target;
  e.target_frames = t;
  e.sources = {EditSource{source, s, 1.0}};
  e.mode = EditMode::Weighted;
  return e;
}

TEST(Edit, AlphaOneBetaZeroReproducesInput) {
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    const Decomposition d = hand_decomposition({10, 10}, domain, /*components=*/5);  // truncated
    EditSpec e = weighted(0, {}, 1, {});
    e.alpha = 1;
    e.beta = 0;
    e.constrain = false;
    const SynthesisResult r = synthesize(d, {e});
    ASSERT_EQ(r.motions.size(), 1u);
    EXPECT_EQ(r.edited_sources, d.model.sources);
    EXPECT_LE((r.motions[0].X - d.motions[0].X).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Edit, AlphaOneBetaZeroReproducesInputPlainUntruncated) {
  const Decomposition d = hand_decomposition({10, 10}, Domain::Velocity);
  EditSpec e = weighted(0, {}, 1, {});
  e.alpha = 1;
  e.beta = 0;
  e.constrain = false;
  const SynthesisResult r = synthesize(d, {e}, {.reconstruct = ReconstructMode::Plain});
  EXPECT_LE((r.motions[0].X - d.motions[0].X).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Edit, FullSwapTurnsVelocitiesOfMotion1IntoMotion2) {
  for (ReconstructMode mode : {ReconstructMode::Residual, ReconstructMode::Plain}) {
    const Decomposition d = hand_decomposition({12, 12}, Domain::Velocity);
    EditSpec e = weighted(0, {}, 1, {});
    e.mode = EditMode::Swap;
    const SynthesisResult r = synthesize(d, {e}, {.reconstruct = mode});
    const Frames v_out = mesh::to_velocities(r.motions[0].X);
    const Frames v_src = mesh::to_velocities(d.motions[1].X);
    EXPECT_LE((v_out - v_src).cwiseAbs().maxCoeff(), 1e-9) << to_string(mode);
    EXPECT_EQ(r.motions[0].X.col(0), d.motions[0].X.col(0));  // integrated from the target's p_0
  }
}

TEST(Edit, WeightedEqualsAlphaBetaFormulaWithSelection) {
  const Decomposition d = hand_decomposition({10, 14}, Domain::Velocity);
  EditSpec e = weighted(0, {2, 8}, 1, {5, 11});
  e.alpha = 0.3;
  e.selection = {.mode = SelectionMode::PerFrame, .p = 0.8};
  const EditPlan plan = build_plan(d, e);
  const double beta = (1 - 0.3) / 0.8;  // (14)
  EXPECT_NEAR(plan.weights.beta, beta, 1e-15);
  Eigen::MatrixXd edited = d.model.sources;
  apply_plan(plan, d.model.sources, edited);
  const Eigen::MatrixXd& s = d.model.sources;
  for (Index k = 0; k < 6; ++k) {
    const Index j = d.column(0, 2 + k);
    const Index jp = d.column(1, 5 + k);
    const Eigen::VectorXd q = select_top(s.col(jp).cwiseAbs(), 0.8);  // ranked on the source
    EXPECT_EQ(plan.q[0].col(k), q);
    const Eigen::VectorXd expect = 0.3 * s.col(j) + beta * q.cwiseProduct(s.col(jp));  // (13)
    EXPECT_LE((edited.col(j) - expect).cwiseAbs().maxCoeff(), 1e-14) << "frame " << k;
  }
}

TEST(Edit, AlphaPlusPBetaIsOne) {
  EditSpec e;
  e.selection = {.mode = SelectionMode::PerInterval, .p = 0.75};
  for (double alpha : {0.0, 0.25, 0.6, 1.0}) {
    e.alpha = alpha;
    e.beta.reset();
    const Weights w = resolve_weights(e);
    EXPECT_NEAR(w.alpha + 0.75 * w.beta, 1.0, 1e-15);
  }
  e.alpha.reset();
  e.beta = 0.8;
  const Weights w = resolve_weights(e);
  EXPECT_NEAR(w.alpha + 0.75 * w.beta, 1.0, 1e-15);
  EXPECT_EQ(w.beta, 0.8);
  // (12): with all components mixed, α + β = 1.
  e.selection = {};
  e.beta.reset();
  e.alpha = 0.4;
  EXPECT_NEAR(resolve_weights(e).beta, 0.6, 1e-15);
}

TEST(Edit, BothWeightsNeedConstraintOff) {
  EditSpec e;
  e.alpha = 0.5;
  e.beta = 0.9;
  EXPECT_THROW(resolve_weights(e), UsageError);
  e.constrain = false;
  const Weights w = resolve_weights(e);
  EXPECT_EQ(w.alpha, 0.5);
  EXPECT_EQ(w.beta, 0.9);
}

TEST(Edit, AdditionEq5) {
  const Decomposition d = hand_decomposition({8, 8}, Domain::Velocity);
  EditSpec e = weighted(0, {}, 1, {});
  e.mode = EditMode::Add;
  const EditPlan plan = build_plan(d, e);
  Eigen::MatrixXd edited = d.model.sources;
  apply_plan(plan, d.model.sources, edited);
  const Eigen::MatrixXd expect = d.model.sources.leftCols(8) + d.model.sources.rightCols(8);
  EXPECT_LE((edited.leftCols(8) - expect).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Edit, SwapOfChosenComponentsOnly) {
  const Decomposition d = hand_decomposition({8, 8}, Domain::Velocity);
  EditSpec e = weighted(0, {}, 1, {});
  e.mode = EditMode::Swap;
  e.selection = {.mode = SelectionMode::Components, .components = {1, 3}};
  const SynthesisResult r = synthesize(d, {e});
  const Eigen::MatrixXd& s = d.model.sources;
  for (Index i = 0; i < d.component_count(); ++i) {
    const bool chosen = i == 1 || i == 3;
    const Eigen::RowVectorXd expect = chosen ? s.row(i).rightCols(8) : s.row(i).leftCols(8);
    EXPECT_EQ(r.edited_sources.row(i).leftCols(8), expect) << "component " << i;
  }
}

TEST(Edit, SymmetricSwapExchangesBothMotions) {
  const Decomposition d = hand_decomposition({9, 9}, Domain::Velocity);
  EditSpec e = weighted(0, {}, 1, {});
  e.mode = EditMode::Swap;
  e.symmetric = true;
  const SynthesisResult r = synthesize(d, {e});
  ASSERT_EQ(r.edited_motions, (std::vector<int>{0, 1}));
  ASSERT_EQ(r.plans.size(), 2u);
  const auto v = [](const Frames& x) { return mesh::to_velocities(x); };
  EXPECT_LE((v(r.motions[0].X) - v(d.motions[1].X)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((v(r.motions[1].X) - v(d.motions[0].X)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Edit, SeveralSourcesAtOnce) {
  const Decomposition d = hand_decomposition({10, 10, 10}, Domain::Velocity);
  EditSpec e;
  e.target = 0;
  e.target_frames = {2, 7};
  e.sources = {EditSource{1, {0, 5}, 1.0}, EditSource{2, {4, 9}, 3.0}};
  e.alpha = 0.2;  // β = 0.8, shared 1 : 3
  const SynthesisResult r = synthesize(d, {e});
  const Eigen::MatrixXd& s = d.model.sources;
  for (Index k = 0; k < 5; ++k) {
    const Eigen::VectorXd expect = 0.2 * s.col(d.column(0, 2 + k)) +
                                   0.8 * 0.25 * s.col(d.column(1, k)) +
                                   0.8 * 0.75 * s.col(d.column(2, 4 + k));
    EXPECT_LE((r.edited_sources.col(d.column(0, 2 + k)) - expect).cwiseAbs().maxCoeff(), 1e-14);
  }
  EXPECT_EQ(r.edited_motions, (std::vector<int>{0}));
}

TEST(Edit, FramesOutsideEditedRangesAreUntouched) {
  const Decomposition d = hand_decomposition({12, 12}, Domain::Velocity, 6);
  EditSpec e = weighted(0, {4, 8}, 1, {0, 4});
  e.alpha = 0.1;
  const SynthesisResult r = synthesize(d, {e});
  const Eigen::MatrixXd& s = d.model.sources;
  EXPECT_EQ(r.edited_sources.leftCols(4), s.leftCols(4));
  EXPECT_EQ(r.edited_sources.middleCols(8, 16), s.middleCols(8, 16));
  EXPECT_NE(r.edited_sources.col(5), s.col(5));
  const Frames& out = r.motions[0].X;
  EXPECT_EQ(out.leftCols(4), d.motions[0].X.leftCols(4));  // positions before: exactly
  const Frames v_out = mesh::to_velocities(out);
  const Frames v_in = mesh::to_velocities(d.motions[0].X);
  EXPECT_LE((v_out.rightCols(4) - v_in.rightCols(4)).cwiseAbs().maxCoeff(), 1e-12);  // after
  EXPECT_GT((v_out.middleCols(4, 4) - v_in.middleCols(4, 4)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Edit, RankOnTargetUsesTargetFrames) {
  const Decomposition d = hand_decomposition({8, 8}, Domain::Velocity);
  EditSpec e = weighted(0, {}, 1, {});
  e.selection = {.mode = SelectionMode::PerFrame, .p = 0.6, .rank_on = RankOn::Target};
  const EditPlan plan = build_plan(d, e);
  EXPECT_EQ(plan.q[0], select_per_frame(d.model.sources.leftCols(8), 0.6));
  e.selection.rank_on = RankOn::Source;
  EXPECT_EQ(build_plan(d, e).q[0], select_per_frame(d.model.sources.rightCols(8), 0.6));
}

TEST(Edit, RangeMappingClampLoopResample) {
  const Decomposition d = hand_decomposition({10, 10}, Domain::Velocity);
  const EditSource src{1, {2, 5}, 1.0};  // 3 source frames for 6 target frames
  const auto clamp = map_frames(d, 0, {0, 6}, src, RangeMapping::Clamp);
  const auto loop = map_frames(d, 0, {0, 6}, src, RangeMapping::Loop);
  const auto resample = map_frames(d, 0, {0, 6}, src, RangeMapping::Resample);
  const std::vector<Index> clamp_frames{2, 3, 4, 4, 4, 4};
  const std::vector<Index> loop_frames{2, 3, 4, 2, 3, 4};
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(clamp[k].col0, d.column(1, clamp_frames[k]));
    EXPECT_EQ(clamp[k].t, 0.0);
    EXPECT_EQ(loop[k].col0, d.column(1, loop_frames[k]));
  }
  // Resample: position k · 2/5 → frames 2, 2.4, 2.8, 3.2, 3.6, 4.
  EXPECT_EQ(resample[0].col0, d.column(1, 2));
  EXPECT_EQ(resample[1].col0, d.column(1, 2));
  EXPECT_NEAR(resample[1].t, 0.4, 1e-12);
  EXPECT_EQ(resample[1].col1, d.column(1, 3));
  EXPECT_EQ(resample[3].col0, d.column(1, 3));
  EXPECT_NEAR(resample[3].t, 0.2, 1e-12);
  EXPECT_EQ(resample[5].col0, d.column(1, 4));
  EXPECT_EQ(resample[5].t, 0.0);
}

TEST(Edit, OverlappingEditsComposeInOrder) {
  const Decomposition d = hand_decomposition({6, 6}, Domain::Velocity);
  EditSpec e = weighted(0, {}, 1, {});
  e.alpha = 0.5;
  const SynthesisResult r = synthesize(d, {e, e});
  const Eigen::MatrixXd& s = d.model.sources;
  const Eigen::MatrixXd once = 0.5 * s.leftCols(6) + 0.5 * s.rightCols(6);
  const Eigen::MatrixXd twice = 0.5 * once + 0.5 * s.rightCols(6);
  EXPECT_LE((r.edited_sources.leftCols(6) - twice).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Edit, CheckNamesTheBadPart) {
  const Decomposition d = hand_decomposition({10, 10}, Domain::Velocity);
  EditSpec e = weighted(0, {}, 1, {5, 12});
  try {
    check_edit(d, e);
    FAIL() << "expected UsageError";
  } catch (const UsageError& err) {
    EXPECT_NE(std::string(err.what()).find("sources[0].frames"), std::string::npos) << err.what();
  }
  e = weighted(0, {}, 0, {});
  EXPECT_THROW(check_edit(d, e), UsageError);  // source = target
  e = weighted(0, {6, 6}, 1, {});
  EXPECT_THROW(check_edit(d, e), UsageError);  // empty range
  e = weighted(0, {}, 1, {});
  e.symmetric = true;
  EXPECT_THROW(check_edit(d, e), UsageError);  // symmetric needs swap
}

TEST(Edit, MismatchedMeshesAreRejectedNamingTheMotion) {
  std::vector<mesh::Motion> motions{
      testing::random_motion(testing::small_mesh(), 5, 1, "flag"),
      testing::random_motion(mesh::make_grid({.nx = 3, .ny = 2}), 5, 2, "drape")};
  try {
    check_compatible(motions);
    FAIL() << "expected InputError";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("drape"), std::string::npos) << err.what();
  }
  // Same vertex count, different faces.
  mesh::TriMesh other = testing::small_mesh();
  other.F.col(0).reverseInPlace();
  motions[1] = testing::random_motion(other, 5, 2, "flipped");
  EXPECT_THROW(check_compatible(motions), InputError);
}

}  // namespace
}  // namespace clothmix::synth
