#include "clothmix/io/axes.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"

namespace clothmix::io {
namespace {

Vec3 imported(const AxisOptions& axes, const Vec3& p) {
  Eigen::Matrix3Xd m = p;
  apply(import_map(axes), m);
  return m.col(0);
}

TEST(Axes, y_up_right_handed_is_identity) {
  EXPECT_TRUE(import_map({}).identity());
  EXPECT_EQ(imported({}, Vec3(1, 2, 3)), Vec3(1, 2, 3));
}

TEST(Axes, z_up_maps_blender_coordinates_to_y_up) {
  // Blender's up (+Z) becomes +Y; Blender's forward (+Y, into the screen) becomes -Z.
  EXPECT_EQ(imported({.up = UpAxis::Z}, Vec3(1, 2, 3)), Vec3(1, 3, -2));
  EXPECT_FALSE(import_map({.up = UpAxis::Z}).mirrors());
}

TEST(Axes, left_handed_mirrors_depth) {
  EXPECT_EQ(imported({.handedness = Handedness::Left}, Vec3(1, 2, 3)), Vec3(1, 2, -3));
  EXPECT_EQ(imported({.up = UpAxis::Z, .handedness = Handedness::Left}, Vec3(1, 2, 3)),
            Vec3(1, 3, 2));
  EXPECT_TRUE(import_map({.handedness = Handedness::Left}).mirrors());
  EXPECT_TRUE(import_map({.up = UpAxis::Z, .handedness = Handedness::Left}).mirrors());
}

TEST(Axes, export_inverts_import_exactly) {
  for (auto up : {UpAxis::Y, UpAxis::Z}) {
    for (auto hand : {Handedness::Right, Handedness::Left}) {
      const AxisOptions axes{.up = up, .handedness = hand};
      Eigen::Matrix3Xd p(3, 2);
      p << 0.1, -0.0, 0.3, 1e-30, -7.5, 2.25;
      Eigen::Matrix3Xd q = p;
      apply(import_map(axes), q);
      apply(export_map(axes), q);
      for (Index i = 0; i < p.size(); ++i)
        EXPECT_EQ(std::signbit(p.data()[i]), std::signbit(q.data()[i]));
      EXPECT_EQ(p, q);
    }
  }
}

TEST(Axes, scale_multiplies_on_import) {
  EXPECT_EQ(imported({.scale = 0.5}, Vec3(2, 4, 6)), Vec3(1, 2, 3));
}

TEST(Axes, parse_rejects_unknown_names) {
  EXPECT_EQ(parse_up_axis("Z"), UpAxis::Z);
  EXPECT_EQ(parse_handedness("left"), Handedness::Left);
  EXPECT_THROW(parse_up_axis("x"), UsageError);
  EXPECT_THROW(parse_handedness("up"), UsageError);
}

}  // namespace
}  // namespace clothmix::io
