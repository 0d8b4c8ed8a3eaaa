// Report measures: strain, min height, RMS difference in millimetres.
#include "clothmix/synth/measures.hpp"

#include <gtest/gtest.h>

#include "clothmix/mesh/grid.hpp"

namespace clothmix::synth {
namespace {

mesh::Motion still(const mesh::TriMesh& rest, Index frames) {
  mesh::Motion m;
  m.mesh = rest;
  m.X = rest.V.reshaped().replicate(1, frames);
  return m;
}

TEST(Measures, RestMotionHasNoStrainAndItsHeight) {
  const mesh::TriMesh rest = mesh::make_grid({.nx = 3, .ny = 3, .origin = Vec3(0, 0.5, 0)});
  const MotionMeasures m = measure_motion(still(rest, 4));
  EXPECT_EQ(m.max_strain, 0);
  EXPECT_NEAR(m.min_height, 0.5, 1e-15);
  EXPECT_NEAR(measure_motion(still(rest, 4), {}, {.ground_height = 0.2}).min_height, 0.3, 1e-15);
}

TEST(Measures, StretchAndRmsInMillimetres) {
  const mesh::TriMesh rest = mesh::make_grid({.nx = 3, .ny = 3});
  mesh::Motion a = still(rest, 3);
  mesh::Motion b = still(rest, 5);
  b.X.row(1).array() += 0.002;  // vertex 0 moved up by 2 mm in every frame
  a.X.col(2) *= 1.1;            // the last frame scaled by 10 %
  const MotionMeasures m = measure_motion(a, {&a, &b});
  EXPECT_NEAR(m.max_strain, 0.1, 1e-12);
  EXPECT_NEAR(m.max_stretch, 0.1, 1e-12);
  EXPECT_EQ(m.max_compression, 0);
  ASSERT_EQ(m.rms_to_inputs_mm.size(), 2u);
  EXPECT_EQ(m.rms_to_inputs_frames[1], 3);
  EXPECT_EQ(m.rms_to_inputs_mm[0], 0);
  EXPECT_GT(m.rms_to_inputs_mm[1], 0);
}

TEST(Measures, StretchAndCompressionApart) {
  const mesh::TriMesh rest = mesh::make_grid({.nx = 3, .ny = 3});
  mesh::Motion m = still(rest, 3);
  m.X.col(1) *= 0.8;   // frame 1 shrunk by 20 %
  m.X.col(2) *= 1.05;  // frame 2 stretched by 5 %
  const MotionMeasures r = measure_motion(m);
  EXPECT_NEAR(r.max_strain, 0.2, 1e-12);
  EXPECT_NEAR(r.max_compression, 0.2, 1e-12);
  EXPECT_NEAR(r.max_stretch, 0.05, 1e-12);
}

}  // namespace
}  // namespace clothmix::synth
