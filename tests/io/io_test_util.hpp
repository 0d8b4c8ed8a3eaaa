#pragma once
// Helpers for the io tests: a per-test scratch directory, seeded random motions with float32
// values, and byte builders for hand-made (malformed) files.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "clothmix/core/rng.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/mesh/motion.hpp"

namespace clothmix::io::test {

/// A fresh, empty directory named after the running test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("clothmix_io_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }
  /// Names of the files in the directory, sorted.
  std::vector<std::string> files() const {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(path_))
      out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  std::filesystem::path path_;
};

/// A small grid cloth waving over `frames` frames, every coordinate an exact float32 value.
inline mesh::Motion random_motion(int frames = 4, int nx = 3, int ny = 3, std::uint64_t seed = 7) {
  mesh::Motion m;
  m.mesh = mesh::make_grid({.nx = nx, .ny = ny, .width = 1.0, .height = 0.5});
  Rng rng(seed);
  m.X.resize(3 * m.mesh.vertex_count(), frames);
  for (Index j = 0; j < frames; ++j) {
    for (Index i = 0; i < m.X.rows(); ++i) {
      const double v = m.mesh.V.data()[i] + 0.1 * rng.uniform(-1.0, 1.0) * j;
      m.X(i, j) = static_cast<double>(static_cast<float>(v));
    }
  }
  for (Index i = 0; i < m.mesh.uv.size(); ++i)
    m.mesh.uv.data()[i] = static_cast<double>(static_cast<float>(m.mesh.uv.data()[i]));
  m.mesh.V = frame_points(m.X, 0);
  m.fps = 30.0;
  m.start_frame = 1.0;
  m.name = "test";
  return m;
}

/// Little byte builder.
struct Bytes {
  std::string data;
  template <typename T>
  Bytes& put(T v, std::endian order = std::endian::little) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (order != std::endian::native) std::reverse(b, b + sizeof(T));
    data.append(reinterpret_cast<const char*>(b), sizeof(T));
    return *this;
  }
  Bytes& raw(const std::string& s) {
    data += s;
    return *this;
  }
};

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

}  // namespace clothmix::io::test

namespace clothmix::io::test {

/// Runs `fn`, expects it to throw `E`, and returns the message for further checks.
template <typename E, typename Fn>
std::string thrown_message(Fn&& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a different exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

}  // namespace clothmix::io::test
