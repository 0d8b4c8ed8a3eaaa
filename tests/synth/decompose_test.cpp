// decompose_motions with the real FastICA (METHOD.md §4.1, §5): one model over concatenated
// motions, the column map, and the untruncated full swap.
#include "clothmix/synth/decompose.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "clothmix/synth/reconstruct.hpp"
#include "synth/fixtures.hpp"

namespace clothmix::synth {
namespace {

std::vector<mesh::Motion> two_motions() {
  const mesh::TriMesh mesh = testing::small_mesh();
  return {testing::random_motion(mesh, 40, 3, "sim"), testing::random_motion(mesh, 30, 4, "art")};
}

TEST(DecomposeMotions, ConcatenatesWithColumnMap) {
  DecomposeOptions options;
  options.ica.components = 6;
  const Decomposition d = decompose_motions(two_motions(), options);
  EXPECT_EQ(d.component_count(), 6);
  EXPECT_EQ(d.column_count(), 70);
  EXPECT_EQ(d.spans[1].offset, 40);
  EXPECT_EQ(d.model.sources.cols(), 70);
  EXPECT_EQ(d.model.mixing.rows(), 12);
  EXPECT_TRUE(d.data.col(0).isZero(0));
  EXPECT_TRUE(d.data.col(40).isZero(0));
  EXPECT_EQ(d.find_motion("art"), 1);
}

TEST(DecomposeMotions, FullSwapWithoutTruncationGivesSourceVelocities) {
  std::vector<mesh::Motion> motions = two_motions();
  motions[1] = testing::random_motion(testing::small_mesh(), 40, 4, "art");
  DecomposeOptions options;
  options.ica.components = 12;  // m: nothing truncated
  const Decomposition d = decompose_motions(motions, options);
  EditSpec e;
  e.mode = EditMode::Swap;
  e.sources = {EditSource{1, {}, 1.0}};
  for (ReconstructMode mode : {ReconstructMode::Residual, ReconstructMode::Plain}) {
    const SynthesisResult r = synthesize(d, {e}, {.reconstruct = mode});
    const Frames v = mesh::to_velocities(r.motions[0].X);
    const Frames v2 = mesh::to_velocities(d.motions[1].X);
    EXPECT_LE((v - v2).cwiseAbs().maxCoeff(), 1e-8) << to_string(mode);
  }
}

TEST(DecomposeMotions, CapsTheVarianceCountAtOneComponentPerFramesPerComponent) {
  // 70 frames of a 12-coordinate random walk: 99.99 % of the variance needs (nearly) all 12
  // components, but one per 10 frames allows 7.
  EXPECT_EQ(component_cap(70, 10), 7);
  EXPECT_EQ(component_cap(5, 10), 1);
  EXPECT_GT(component_cap(70, 0), 1000);
  DecomposeOptions options;
  options.ica.variance = 0.9999;
  const Decomposition d = decompose_motions(two_motions(), options);
  EXPECT_EQ(d.component_count(), 7);
  ASSERT_EQ(d.notes.size(), 1u);
  EXPECT_NE(d.notes[0].find("at most 7"), std::string::npos) << d.notes[0];
  EXPECT_NE(d.notes[0].find("70 frames"), std::string::npos) << d.notes[0];
  EXPECT_TRUE(d.warnings.empty());
  options.frames_per_component = 0;  // off: the variance decides alone
  const Decomposition all = decompose_motions(two_motions(), options);
  EXPECT_GT(all.component_count(), 7);
  EXPECT_TRUE(all.notes.empty());
}

TEST(DecomposeMotions, WarnsButKeepsAnExplicitCountAboveTheCap) {
  DecomposeOptions options;
  options.ica.components = 9;
  options.frames_per_component = 10;  // 70 frames: at most 7
  const Decomposition d = decompose_motions(two_motions(), options);
  EXPECT_EQ(d.component_count(), 9);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].find("9 components requested for 70 frames"), std::string::npos)
      << d.warnings[0];
  EXPECT_NE(d.warnings[0].find("at most 7"), std::string::npos) << d.warnings[0];
  options.ica.components = 7;
  EXPECT_TRUE(decompose_motions(two_motions(), options).warnings.empty());
}

TEST(DecomposeMotions, RejectsMismatchedVertexCount) {
  std::vector<mesh::Motion> motions = two_motions();
  motions[1] = testing::random_motion(mesh::make_grid({.nx = 3, .ny = 2}), 20, 5, "other");
  EXPECT_THROW(decompose_motions(motions), InputError);
}

}  // namespace
}  // namespace clothmix::synth
