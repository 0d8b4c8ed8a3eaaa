#include "clothmix/io/npy.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "clothmix/core/error.hpp"
#include "io_test_util.hpp"

namespace clothmix::io {
namespace {

using test::Bytes;
using test::ScratchDir;
using test::thrown_message;
using ::testing::HasSubstr;

// An .npy file with the given header dict and payload, as NumPy writes it (version `major`).
std::string npy(const std::string& dict, const std::string& payload, int major = 1) {
  std::string header = dict;
  const std::size_t prefix = major == 1 ? 10 : 12;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  Bytes b;
  b.raw("\x93NUMPY").put<std::uint8_t>(static_cast<std::uint8_t>(major)).put<std::uint8_t>(0);
  if (major == 1) {
    b.put<std::uint16_t>(static_cast<std::uint16_t>(header.size()));
  } else {
    b.put<std::uint32_t>(static_cast<std::uint32_t>(header.size()));
  }
  b.raw(header).raw(payload);
  return b.data;
}

template <typename T>
std::string values(std::initializer_list<T> v, std::endian order = std::endian::little) {
  Bytes b;
  for (T x : v) b.put<T>(x, order);
  return b.data;
}

Eigen::MatrixXd matrix_of(const std::string& bytes) {
  std::istringstream in(bytes);
  return read_npy_matrix(in, "m.npy");
}

Frames frames_of(const std::string& bytes) {
  std::istringstream in(bytes);
  return read_npy_frames(in, "x.npy");
}

TEST(Npy, reads_c_order_float64_matrix) {
  const auto m = matrix_of(npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }",
                               values<double>({1, 2, 3, 4, 5, 6})));
  Eigen::MatrixXd expected(2, 3);
  expected << 1, 2, 3, 4, 5, 6;
  EXPECT_EQ(m, expected);
}

TEST(Npy, reads_fortran_order_float32_matrix) {
  const auto m = matrix_of(npy("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }",
                               values<float>({1, 4, 2, 5, 3, 6})));
  Eigen::MatrixXd expected(2, 3);
  expected << 1, 2, 3, 4, 5, 6;
  EXPECT_EQ(m, expected);
}

TEST(Npy, reads_big_endian_and_version_2_and_3_headers) {
  const std::string dict = "{'descr': '>f8', 'fortran_order': False, 'shape': (3,), }";
  const auto payload = values<double>({1.5, -2, 3}, std::endian::big);
  for (int major : {1, 2, 3}) {
    const auto m = matrix_of(npy(dict, payload, major));
    ASSERT_EQ(m.rows(), 3);
    ASSERT_EQ(m.cols(), 1);
    EXPECT_EQ(m(0, 0), 1.5);
    EXPECT_EQ(m(1, 0), -2.0);
  }
}

TEST(Npy, reads_motion_in_c_and_fortran_order) {
  // 2 frames, 2 vertices: frame f, vertex v, axis k = 100 f + 10 v + k.
  std::vector<float> c, f;
  for (int fr = 0; fr < 2; ++fr)
    for (int v = 0; v < 2; ++v)
      for (int k = 0; k < 3; ++k) c.push_back(static_cast<float>(100 * fr + 10 * v + k));
  for (int k = 0; k < 3; ++k)
    for (int v = 0; v < 2; ++v)
      for (int fr = 0; fr < 2; ++fr) f.push_back(static_cast<float>(100 * fr + 10 * v + k));
  auto bytes = [](const std::vector<float>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * 4);
  };
  const auto xc =
      frames_of(npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 3), }", bytes(c)));
  const auto xf =
      frames_of(npy("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2, 3), }", bytes(f)));
  ASSERT_EQ(xc.rows(), 6);
  ASSERT_EQ(xc.cols(), 2);
  EXPECT_EQ(xc(3 * 1 + 2, 1), 112.0);
  EXPECT_EQ(xc, xf);
}

TEST(Npy, matrix_round_trip_is_exact_in_float64) {
  ScratchDir dir;
  Eigen::MatrixXd m(3, 2);
  m << 0.1, 1e-300, -3.0, std::numeric_limits<double>::max(), 2.0 / 3.0, 7.0;
  write_npy_matrix(dir.file("m.npy"), m);
  EXPECT_EQ(read_npy_matrix(dir.file("m.npy")), m);
}

TEST(Npy, frames_round_trip_is_bit_exact_in_float32) {
  ScratchDir dir;
  const auto motion = test::random_motion(5);
  write_npy_frames(dir.file("x.npy"), motion.X);
  const auto first = test::read_file(dir.file("x.npy"));
  const Frames back = read_npy_frames(dir.file("x.npy"));
  EXPECT_EQ(back, motion.X);
  write_npy_frames(dir.file("y.npy"), back);
  EXPECT_EQ(test::read_file(dir.file("y.npy")), first);
}

TEST(Npy, written_header_is_64_byte_aligned) {
  ScratchDir dir;
  write_npy_frames(dir.file("x.npy"), test::random_motion(2).X);
  const auto bytes = test::read_file(dir.file("x.npy"));
  const auto header_len =
      static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0);
  EXPECT_EQ(bytes[10 + header_len - 1], '\n');
}

TEST(Npy, npy_rejects_bad_magic) {
  const auto msg = thrown_message<FormatError>([] { matrix_of("\x93NUMPZ\x01\x00\x00\x00"); });
  EXPECT_THAT(msg, HasSubstr("m.npy"));
  EXPECT_THAT(msg, HasSubstr("magic"));
}

TEST(Npy, npy_rejects_unknown_version) {
  auto bytes =
      npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", values<double>({1}));
  bytes[6] = 4;
  EXPECT_THAT(thrown_message<FormatError>([&] { matrix_of(bytes); }), HasSubstr("version"));
}

TEST(Npy, npy_rejects_header_longer_than_file) {
  Bytes b;
  b.raw("\x93NUMPY")
      .put<std::uint8_t>(1)
      .put<std::uint8_t>(0)
      .put<std::uint16_t>(60000)
      .raw("{'descr'");
  EXPECT_THAT(thrown_message<FormatError>([&] { matrix_of(b.data); }),
              HasSubstr("longer than the file"));
}

TEST(Npy, npy_rejects_integer_dtype) {
  EXPECT_THAT(thrown_message<FormatError>([] {
                matrix_of(npy("{'descr': '<i4', 'fortran_order': False, 'shape': (1,), }",
                              values<std::int32_t>({1})));
              }),
              HasSubstr("float32 or float64"));
}

TEST(Npy, npy_rejects_malformed_header_dict) {
  EXPECT_THAT(thrown_message<FormatError>([] {
                matrix_of(npy("{'descr': '<f8', 'fortran_order': maybe, 'shape': (1,), }",
                              values<double>({1})));
              }),
              HasSubstr("True or False"));
  EXPECT_THROW(matrix_of(npy("{'descr': '<f8', 'fortran_order': False}", values<double>({1}))),
               FormatError);
}

TEST(Npy, npy_rejects_truncated_payload) {
  const auto msg = thrown_message<FormatError>([] {
    matrix_of(npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }",
                  values<double>({1, 2, 3, 4, 5})));
  });
  EXPECT_THAT(msg, HasSubstr("truncated payload"));
  EXPECT_THAT(msg, HasSubstr("48 bytes"));
}

TEST(Npy, npy_rejects_huge_shape_without_allocating) {
  // A shape whose element count overflows 64 bits must fail on the size check, not in malloc.
  const auto msg = thrown_message<FormatError>([] {
    frames_of(
        npy("{'descr': '<f8', 'fortran_order': False, "
            "'shape': (4000000000000, 4000000000000, 3), }",
            values<double>({1, 2, 3})));
  });
  EXPECT_THAT(msg, HasSubstr("truncated payload"));
}

TEST(Npy, npy_rejects_trailing_data) {
  EXPECT_THAT(thrown_message<FormatError>([] {
                matrix_of(npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }",
                              values<double>({1, 2})));
              }),
              HasSubstr("trailing data"));
}

TEST(Npy, npy_rejects_wrong_rank_for_motion) {
  EXPECT_THAT(thrown_message<FormatError>([] {
                frames_of(npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }",
                              values<float>({1, 2, 3, 4, 5, 6})));
              }),
              HasSubstr("(frames, vertices, 3)"));
}

TEST(Npy, npy_rejects_nan_naming_frame) {
  const auto msg = thrown_message<FormatError>([] {
    frames_of(npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 1, 3), }",
                  values<float>({0, 0, 0, 0, std::nanf(""), 0})));
  });
  EXPECT_THAT(msg, HasSubstr("frame 1"));
  EXPECT_THAT(msg, HasSubstr("non-finite"));
}

TEST(Npy, npy_rejects_infinity_in_matrix) {
  EXPECT_THROW(matrix_of(npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }",
                             values<double>({std::numeric_limits<double>::infinity()}))),
               FormatError);
}

TEST(Npy, missing_file_is_io_error) {
  ScratchDir dir;
  EXPECT_THROW(read_npy_matrix(dir.file("absent.npy")), IoError);
}

}  // namespace
}  // namespace clothmix::io
