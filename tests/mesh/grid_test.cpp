#include "clothmix/mesh/grid.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "clothmix/mesh/measures.hpp"

namespace clothmix::mesh {
namespace {

TEST(Grid, SizesAndUv) {
  const TriMesh m = make_grid({.nx = 3, .ny = 5, .width = 2.0, .height = 4.0});
  EXPECT_EQ(m.vertex_count(), 15);
  EXPECT_EQ(m.triangle_count(), 2 * 2 * 4);
  ASSERT_TRUE(m.has_uv());
  EXPECT_DOUBLE_EQ(m.uv(0, 14), 2.0);
  EXPECT_DOUBLE_EQ(m.uv(1, 14), 4.0);
  EXPECT_NEAR(triangle_areas(m.V, m.F).sum(), 8.0, 1e-12);
  EXPECT_NO_THROW(validate(m, "grid"));
}

TEST(Grid, HorizontalNormalsPointUpVerticalTowardPlusZ) {
  const TriMesh h = make_grid({.nx = 4, .ny = 4, .plane = GridPlane::XZ});
  const Points nh = triangle_normals(h.V, h.F);
  for (Index t = 0; t < nh.cols(); ++t) EXPECT_NEAR(nh(1, t), 1.0, 1e-12);
  const TriMesh v = make_grid({.nx = 4, .ny = 4, .plane = GridPlane::XY});
  const Points nv = triangle_normals(v.V, v.F);
  for (Index t = 0; t < nv.cols(); ++t) EXPECT_NEAR(nv(2, t), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(v.V.col(15).y(), -2.0);
}

TEST(Grid, RejectsDegenerateOptions) {
  EXPECT_THROW(make_grid({.nx = 1, .ny = 4}), UsageError);
  EXPECT_THROW(make_grid({.nx = 4, .ny = 4, .width = 0}), UsageError);
}

TEST(Validate, NamesBadTriangle) {
  TriMesh m = make_grid({.nx = 2, .ny = 2});
  m.F(1, 1) = 7;
  try {
    validate(m, "sheet.obj");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sheet.obj"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("triangle 1"), std::string::npos);
  }
}

}  // namespace
}  // namespace clothmix::mesh
