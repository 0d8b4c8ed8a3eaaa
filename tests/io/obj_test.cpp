#include "clothmix/io/obj.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "io_test_util.hpp"

namespace clothmix::io {
namespace {

using test::ScratchDir;
using test::thrown_message;
using ::testing::HasSubstr;

mesh::TriMesh obj_of(const std::string& text, const AxisOptions& axes = {}) {
  std::istringstream in(text);
  return read_obj(in, "m.obj", axes);
}

const char* const kQuad =
    "# a unit quad\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "f 1/1 2/2 3/3 4/4\n";

TEST(Obj, reads_quad_as_two_triangles_with_uv) {
  const auto m = obj_of(kQuad);
  ASSERT_EQ(m.vertex_count(), 4);
  ASSERT_EQ(m.triangle_count(), 2);
  EXPECT_EQ(m.F.col(0), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m.F.col(1), Eigen::Vector3i(0, 2, 3));
  ASSERT_TRUE(m.has_uv());
  EXPECT_EQ(m.uv.col(2), Eigen::Vector2d(1, 1));
}

TEST(Obj, drops_uv_when_a_vertex_has_two) {
  const auto m = obj_of(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0.5 0.5\n"
      "f 1/1 2/2 3/3\nf 1/4 3/3 4/1\n");
  EXPECT_FALSE(m.has_uv());
  EXPECT_EQ(m.uv.cols(), 0);
}

TEST(Obj, accepts_negative_indices_and_normals) {
  const auto m = obj_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf -3//1 -2//1 -1//1\n");
  EXPECT_EQ(m.F.col(0), Eigen::Vector3i(0, 1, 2));
}

TEST(Obj, round_trip_is_bit_exact_in_float32) {
  ScratchDir dir;
  const auto motion = test::random_motion(1, 4, 3);
  mesh::TriMesh m = motion.mesh;
  write_obj(dir.file("a.obj"), m);
  const auto back = read_obj(dir.file("a.obj"));
  EXPECT_EQ(back.V, m.V);
  EXPECT_EQ(back.F, m.F);
  EXPECT_EQ(back.uv, m.uv);
  write_obj(dir.file("b.obj"), back);
  EXPECT_EQ(test::read_file(dir.file("a.obj")), test::read_file(dir.file("b.obj")));
}

TEST(Obj, round_trip_keeps_doubles_that_are_not_float32) {
  std::stringstream s;
  mesh::TriMesh m;
  m.V.resize(3, 3);
  m.V << 0.1, 1.0 / 3.0, 2e-17, 1, 0, 0, 0, 1, 0;
  m.F.resize(3, 1);
  m.F << 0, 1, 2;
  write_obj(s, m);
  EXPECT_EQ(obj_of(s.str()).V, m.V);
}

TEST(Obj, left_handed_export_rewinds_faces) {
  std::stringstream s;
  const auto m = test::random_motion(1).mesh;
  write_obj(s, m, {.handedness = Handedness::Left});
  const auto back = obj_of(s.str(), {.handedness = Handedness::Left});
  EXPECT_EQ(back.F, m.F);
  EXPECT_TRUE(back.V.isApprox(m.V, 0));
  std::stringstream r;
  write_obj(r, m);
  const auto first_face = [](const std::string& t) { return t.substr(t.find("\nf ")); };
  EXPECT_NE(first_face(s.str()).substr(0, 20), first_face(r.str()).substr(0, 20));
}

TEST(Obj, obj_reports_line_of_bad_face) {
  const auto msg = thrown_message<FormatError>(
      [] { obj_of("v 0 0 0\nv 1 0 0\nv 0 1 0\n\n# comment\nf 1 2 3\nf 1 2 7\n"); });
  EXPECT_THAT(msg, HasSubstr("m.obj:7:"));
  EXPECT_THAT(msg, HasSubstr("vertex 7"));
  EXPECT_THAT(msg, HasSubstr("the file has 3 vertices"));
}

TEST(Obj, obj_rejects_zero_index) {
  EXPECT_THAT(thrown_message<FormatError>([] { obj_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"); }),
              HasSubstr("m.obj:4:"));
}

TEST(Obj, obj_rejects_face_with_two_vertices) {
  EXPECT_THAT(thrown_message<FormatError>([] { obj_of("v 0 0 0\nv 1 0 0\nf 1 2\n"); }),
              HasSubstr("m.obj:3: face with 2 vertices"));
}

TEST(Obj, obj_rejects_face_repeating_a_vertex) {
  EXPECT_THAT(thrown_message<FormatError>([] { obj_of("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\n"); }),
              HasSubstr("m.obj:4: face repeats vertex 2"));
}

TEST(Obj, obj_rejects_nan_coordinate_naming_line) {
  EXPECT_THAT(thrown_message<FormatError>([] { obj_of("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"); }),
              HasSubstr("m.obj:2: non-finite"));
}

TEST(Obj, obj_rejects_infinite_coordinate) {
  EXPECT_THROW(obj_of("v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n"), FormatError);
}

TEST(Obj, obj_rejects_vertex_with_missing_coordinate) {
  EXPECT_THAT(thrown_message<FormatError>([] { obj_of("v 0 0\n"); }),
              HasSubstr("m.obj:1: vertex coordinate"));
}

TEST(Obj, obj_rejects_garbage_number) {
  EXPECT_THAT(thrown_message<FormatError>([] { obj_of("v 0 0 1.2.3\n"); }), HasSubstr("'1.2.3'"));
}

TEST(Obj, obj_rejects_file_without_vertices) {
  EXPECT_THAT(thrown_message<FormatError>([] { obj_of("# nothing\n"); }), HasSubstr("no vertices"));
}

TEST(Obj, handles_crlf_line_ends) {
  const auto m = obj_of("v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n");
  EXPECT_EQ(m.triangle_count(), 1);
}

TEST(Obj, missing_file_is_io_error) {
  ScratchDir dir;
  EXPECT_THROW(read_obj(dir.file("absent.obj")), IoError);
}

}  // namespace
}  // namespace clothmix::io
