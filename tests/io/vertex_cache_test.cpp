#include "clothmix/io/vertex_cache.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "clothmix/core/error.hpp"
#include "io_test_util.hpp"

namespace clothmix::io {
namespace {

using test::Bytes;
using test::ScratchDir;
using test::thrown_message;
using ::testing::HasSubstr;

Bytes pc2_header(std::int32_t points, std::int32_t samples, float start = 0, float rate = 1) {
  Bytes b;
  b.raw(std::string("POINTCACHE2\0", 12)).put<std::int32_t>(1).put<std::int32_t>(points);
  b.put<float>(start).put<float>(rate).put<std::int32_t>(samples);
  return b;
}

Bytes mdd_header(std::int32_t frames, std::int32_t points, float fps = 25) {
  Bytes b;
  b.put<std::int32_t>(frames, std::endian::big).put<std::int32_t>(points, std::endian::big);
  for (int j = 0; j < frames; ++j) b.put<float>(static_cast<float>(j) / fps, std::endian::big);
  return b;
}

VertexCache pc2_of(const std::string& bytes) {
  std::istringstream in(bytes);
  return read_pc2(in, "c.pc2");
}

VertexCache mdd_of(const std::string& bytes) {
  std::istringstream in(bytes);
  return read_mdd(in, "c.mdd");
}

TEST(Pc2, reads_header_and_positions) {
  auto b = pc2_header(2, 2, 5.0f, 1.0f);
  for (int i = 0; i < 12; ++i) b.put<float>(static_cast<float>(i));
  const auto c = pc2_of(b.data);
  EXPECT_EQ(c.point_count, 2);
  EXPECT_EQ(c.frame_count, 2);
  EXPECT_EQ(c.start_frame, 5.0f);
  EXPECT_EQ(c.at(1, 1, 2), 11.0f);
}

TEST(Pc2, round_trip_is_bit_exact) {
  ScratchDir dir;
  const auto m = test::random_motion(6);
  const auto c = to_vertex_cache(m.X, m.fps, m.start_frame);
  write_pc2(dir.file("a.pc2"), c);
  const auto back = read_pc2(dir.file("a.pc2"));
  EXPECT_EQ(back.positions, c.positions);
  EXPECT_EQ(back.start_frame, 1.0f);
  EXPECT_EQ(to_frames(back), m.X);
  write_pc2(dir.file("b.pc2"), back);
  EXPECT_EQ(test::read_file(dir.file("a.pc2")), test::read_file(dir.file("b.pc2")));
  EXPECT_EQ(test::read_file(dir.file("a.pc2")).size(), 32u + 12u * 9u * 6u);
}

TEST(Pc2, pc2_rejects_bad_magic) {
  auto b = pc2_header(1, 1);
  b.data[0] = 'X';
  b.put<float>(0).put<float>(0).put<float>(0);
  const auto msg = thrown_message<FormatError>([&] { pc2_of(b.data); });
  EXPECT_THAT(msg, HasSubstr("c.pc2"));
  EXPECT_THAT(msg, HasSubstr("POINTCACHE2"));
}

TEST(Pc2, pc2_rejects_truncated_header) {
  const auto b = pc2_header(1, 1);
  EXPECT_THAT(thrown_message<FormatError>([&] { pc2_of(b.data.substr(0, 20)); }),
              HasSubstr("32-byte header"));
}

TEST(Pc2, pc2_rejects_wrong_version) {
  auto b = pc2_header(1, 1);
  b.data[12] = 2;
  b.put<float>(0).put<float>(0).put<float>(0);
  EXPECT_THAT(thrown_message<FormatError>([&] { pc2_of(b.data); }), HasSubstr("version 1"));
}

TEST(Pc2, pc2_rejects_truncated_payload) {
  auto b = pc2_header(2, 3);
  for (int i = 0; i < 17; ++i) b.put<float>(0.0f);
  const auto msg = thrown_message<FormatError>([&] { pc2_of(b.data); });
  EXPECT_THAT(msg, HasSubstr("truncated payload"));
  EXPECT_THAT(msg, HasSubstr("104 bytes"));
}

TEST(Pc2, pc2_rejects_count_larger_than_file_without_allocating) {
  // 2^31 − 1 points × 2^31 − 1 samples: the header alone must not drive an allocation.
  auto b = pc2_header(0x7fffffff, 0x7fffffff);
  b.put<float>(0).put<float>(0).put<float>(0);
  EXPECT_THAT(thrown_message<FormatError>([&] { pc2_of(b.data); }), HasSubstr("truncated payload"));
}

TEST(Pc2, pc2_rejects_trailing_data) {
  auto b = pc2_header(1, 1);
  for (int i = 0; i < 4; ++i) b.put<float>(0.0f);
  EXPECT_THAT(thrown_message<FormatError>([&] { pc2_of(b.data); }), HasSubstr("trailing data"));
}

TEST(Pc2, pc2_rejects_non_positive_counts) {
  auto b = pc2_header(-1, 1);
  EXPECT_THAT(thrown_message<FormatError>([&] { pc2_of(b.data); }), HasSubstr("positive counts"));
}

TEST(Pc2, pc2_rejects_nan_naming_frame) {
  auto b = pc2_header(1, 3);
  for (int i = 0; i < 7; ++i) b.put<float>(0.0f);
  b.put<float>(std::nanf("")).put<float>(0.0f);
  const auto msg = thrown_message<FormatError>([&] { pc2_of(b.data); });
  EXPECT_THAT(msg, HasSubstr("c.pc2: frame 2"));
  EXPECT_THAT(msg, HasSubstr("non-finite"));
}

TEST(Pc2, pc2_rejects_infinity) {
  auto b = pc2_header(1, 1);
  b.put<float>(INFINITY).put<float>(0.0f).put<float>(0.0f);
  EXPECT_THROW(pc2_of(b.data), FormatError);
}

TEST(Pc2, pc2_rejects_zero_sample_rate) {
  auto b = pc2_header(1, 1, 0, 0);
  b.put<float>(0).put<float>(0).put<float>(0);
  EXPECT_THAT(thrown_message<FormatError>([&] { pc2_of(b.data); }),
              HasSubstr("positive sample rate"));
}

TEST(Mdd, reads_big_endian_frames_and_fps) {
  auto b = mdd_header(2, 1, 25);
  for (int i = 0; i < 6; ++i) b.put<float>(static_cast<float>(i), std::endian::big);
  const auto c = mdd_of(b.data);
  EXPECT_EQ(c.frame_count, 2);
  EXPECT_EQ(c.point_count, 1);
  EXPECT_EQ(c.fps, 25.0f);
  EXPECT_FALSE(c.had_rest_frame);
  EXPECT_EQ(c.at(1, 0, 0), 3.0f);
}

TEST(Mdd, mdd_skips_rest_pose_frame_detected_by_size) {
  auto b = mdd_header(2, 1, 24);
  for (float v : {-9.f, -9.f, -9.f, 0.f, 1.f, 2.f, 3.f, 4.f, 5.f})
    b.put<float>(v, std::endian::big);
  const auto c = mdd_of(b.data);
  EXPECT_TRUE(c.had_rest_frame);
  EXPECT_EQ(c.positions, (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(c.fps, 24.0f);
}

TEST(Mdd, round_trip_is_bit_exact) {
  ScratchDir dir;
  const auto m = test::random_motion(5);
  auto c = to_vertex_cache(m.X, 30.0, 0.0);
  write_mdd(dir.file("a.mdd"), c);
  const auto back = read_mdd(dir.file("a.mdd"));
  EXPECT_EQ(back.positions, c.positions);
  EXPECT_EQ(back.fps, 30.0f);
  EXPECT_EQ(back.start_frame, 0.0f);
  write_mdd(dir.file("b.mdd"), back);
  EXPECT_EQ(test::read_file(dir.file("a.mdd")), test::read_file(dir.file("b.mdd")));
}

TEST(Mdd, mdd_keeps_start_frame) {
  ScratchDir dir;
  const auto m = test::random_motion(3);
  write_mdd(dir.file("a.mdd"), to_vertex_cache(m.X, 24.0, 10.0));
  EXPECT_EQ(read_mdd(dir.file("a.mdd")).start_frame, 10.0f);
}

TEST(Mdd, mdd_rejects_truncated_header) {
  EXPECT_THAT(thrown_message<FormatError>([] { mdd_of("\0\0\0"); }), HasSubstr("truncated header"));
}

TEST(Mdd, mdd_rejects_truncated_payload) {
  auto b = mdd_header(3, 2);
  for (int i = 0; i < 10; ++i) b.put<float>(0.0f, std::endian::big);
  const auto msg = thrown_message<FormatError>([&] { mdd_of(b.data); });
  EXPECT_THAT(msg, HasSubstr("truncated payload"));
  EXPECT_THAT(msg, HasSubstr("92 bytes"));
}

TEST(Mdd, mdd_rejects_size_that_matches_no_layout) {
  auto b = mdd_header(2, 1);
  for (int i = 0; i < 7; ++i) b.put<float>(0.0f, std::endian::big);
  EXPECT_THAT(thrown_message<FormatError>([&] { mdd_of(b.data); }), HasSubstr("size mismatch"));
}

TEST(Mdd, mdd_rejects_little_endian_counts) {
  // A little-endian writer's counts read as huge or negative big-endian numbers.
  Bytes b;
  b.put<std::int32_t>(2).put<std::int32_t>(1);
  for (int i = 0; i < 8; ++i) b.put<float>(0.0f);
  EXPECT_THROW(mdd_of(b.data), FormatError);
}

TEST(Mdd, mdd_rejects_nan_naming_frame) {
  auto b = mdd_header(2, 1);
  for (float v : {0.f, 0.f, 0.f, 0.f, 0.f, NAN}) b.put<float>(v, std::endian::big);
  EXPECT_THAT(thrown_message<FormatError>([&] { mdd_of(b.data); }), HasSubstr("frame 1"));
}

TEST(Mdd, mdd_rejects_non_finite_time) {
  Bytes b;
  b.put<std::int32_t>(1, std::endian::big).put<std::int32_t>(1, std::endian::big);
  b.put<float>(NAN, std::endian::big);
  for (int i = 0; i < 3; ++i) b.put<float>(0.0f, std::endian::big);
  EXPECT_THAT(thrown_message<FormatError>([&] { mdd_of(b.data); }), HasSubstr("frame time"));
}

TEST(VertexCache, to_frames_applies_axes) {
  VertexCache c;
  c.point_count = 1;
  c.frame_count = 1;
  c.positions = {1, 2, 3};
  const Frames x = to_frames(c, {.up = UpAxis::Z});
  EXPECT_EQ(x.col(0), Eigen::Vector3d(1, 3, -2));
  const auto back = to_vertex_cache(x, 24, 0, {.up = UpAxis::Z});
  EXPECT_EQ(back.positions, c.positions);
}

TEST(VertexCache, to_vertex_cache_rejects_values_beyond_float32) {
  Frames x = Frames::Zero(3, 1);
  x(0, 0) = 1e300;
  EXPECT_THROW(to_vertex_cache(x, 24, 0), InputError);
}

}  // namespace
}  // namespace clothmix::io
