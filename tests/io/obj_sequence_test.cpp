#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/io/obj.hpp"
#include "io_test_util.hpp"

namespace clothmix::io {
namespace {

using test::ScratchDir;
using test::thrown_message;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

const char* const kTri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

TEST(ObjSequence, detects_dot_padded_numbers) {
  ScratchDir dir;
  for (auto n : {"0001", "0002", "0003"})
    test::write_file(dir.file(std::string("c.") + n + ".obj"), kTri);
  test::write_file(dir.file("other.0004.obj"), kTri);
  const auto seq = find_obj_sequence(dir.file("c.0002.obj"));
  ASSERT_EQ(seq.files.size(), 3u);
  EXPECT_EQ(seq.first_number, 1);
  EXPECT_EQ(seq.width, 4);
  EXPECT_EQ(seq.files[2], dir.file("c.0003.obj"));
}

TEST(ObjSequence, detects_underscore_and_bare_numbers) {
  ScratchDir dir;
  for (auto n : {"9", "10", "11"}) test::write_file(dir.file(std::string("a_") + n + ".obj"), kTri);
  for (auto n : {"3", "4"}) test::write_file(dir.file(std::string("b") + n + ".obj"), kTri);
  const auto a = find_obj_sequence(dir.file("a_12.obj"));  // absent: falls back to the stem
  EXPECT_TRUE(a.files.empty());
  const auto a2 = find_obj_sequence(dir.file("a_10.obj"));
  ASSERT_EQ(a2.files.size(), 3u);
  EXPECT_EQ(a2.first_number, 9);
  EXPECT_EQ(a2.files[1], dir.file("a_10.obj"));
  const auto b = find_obj_sequence(dir.file("b3.obj"));
  ASSERT_EQ(b.files.size(), 2u);
  EXPECT_EQ(b.first_number, 3);
}

TEST(ObjSequence, finds_frames_from_the_plain_stem) {
  ScratchDir dir;
  for (auto n : {"0000", "0001"})
    test::write_file(dir.file(std::string("seq.") + n + ".obj"), kTri);
  const auto seq = find_obj_sequence(dir.file("seq.obj"));
  ASSERT_EQ(seq.files.size(), 2u);
  EXPECT_EQ(seq.first_number, 0);
}

TEST(ObjSequence, obj_sequence_rejects_gap_in_numbers) {
  ScratchDir dir;
  for (auto n : {"1", "2", "4"}) test::write_file(dir.file(std::string("g.") + n + ".obj"), kTri);
  const auto msg = thrown_message<FormatError>([&] { find_obj_sequence(dir.file("g.1.obj")); });
  EXPECT_THAT(msg, HasSubstr("no file for frame number 3"));
}

TEST(ObjSequence, obj_sequence_rejects_duplicate_frame_number) {
  ScratchDir dir;
  test::write_file(dir.file("d.1.obj"), kTri);
  test::write_file(dir.file("d.01.obj"), kTri);
  EXPECT_THAT(thrown_message<FormatError>([&] { find_obj_sequence(dir.file("d.1.obj")); }),
              HasSubstr("appears twice"));
}

TEST(ObjSequence, obj_sequence_rejects_mismatched_frame_vertex_count) {
  ScratchDir dir;
  test::write_file(dir.file("m.1.obj"), kTri);
  test::write_file(dir.file("m.2.obj"), kTri);
  test::write_file(dir.file("m.3.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\n");
  const auto msg = thrown_message<FormatError>([&] { read_motion(dir.file("m.1.obj")); });
  EXPECT_THAT(msg, HasSubstr("m.3.obj: frame 2: frame has 4 vertices"));
  EXPECT_THAT(msg, HasSubstr("3 vertices, as the first frame"));
}

TEST(ObjSequence, obj_sequence_rejects_mismatched_frame_faces) {
  ScratchDir dir;
  test::write_file(dir.file("m.1.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n");
  test::write_file(dir.file("m.2.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 1\n");
  EXPECT_THAT(thrown_message<FormatError>([&] { read_motion(dir.file("m.1.obj")); }),
              HasSubstr("m.2.obj: frame 1: triangle 1 differs"));
}

TEST(ObjSequence, obj_sequence_reports_bad_line_in_later_frame) {
  ScratchDir dir;
  test::write_file(dir.file("m.1.obj"), kTri);
  test::write_file(dir.file("m.2.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_THAT(thrown_message<FormatError>([&] { read_motion(dir.file("m.1.obj")); }),
              HasSubstr("m.2.obj:4:"));
}

TEST(ObjSequence, round_trip_is_bit_exact_and_keeps_start_frame) {
  ScratchDir dir;
  auto m = test::random_motion(4);
  m.start_frame = 7;
  const auto files = write_obj_sequence(dir.file("wave.obj"), m);
  ASSERT_EQ(files.size(), 4u);
  EXPECT_EQ(files[0], dir.file("wave.0007.obj"));
  const auto back = read_motion(dir.file("wave.obj"));
  EXPECT_EQ(back.X, m.X);
  EXPECT_EQ(back.mesh.F, m.mesh.F);
  EXPECT_EQ(back.mesh.uv, m.mesh.uv);
  EXPECT_EQ(back.start_frame, 7.0);
  const auto again = read_motion(dir.file("wave.0009.obj"));
  EXPECT_EQ(again.X, m.X);
}

TEST(ObjSequence, write_keeps_the_numbering_of_a_numbered_name) {
  ScratchDir dir;
  const auto files = write_obj_sequence(dir.file("s_3.obj"), test::random_motion(2));
  EXPECT_THAT(files, ElementsAre(dir.file("s_3.obj"), dir.file("s_4.obj")));
}

TEST(ObjSequence, write_removes_stale_frames_of_a_longer_sequence) {
  ScratchDir dir;
  auto m = test::random_motion(4);
  m.start_frame = 0;
  write_obj_sequence(dir.file("w.obj"), m);
  m.X.conservativeResize(Eigen::NoChange, 2);
  write_obj_sequence(dir.file("w.obj"), m);
  EXPECT_THAT(dir.files(), ElementsAre("w.0000.obj", "w.0001.obj"));
  EXPECT_EQ(read_motion(dir.file("w.obj")).frame_count(), 2);
}

}  // namespace
}  // namespace clothmix::io
