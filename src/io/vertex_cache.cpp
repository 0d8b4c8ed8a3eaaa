#include "clothmix/io/vertex_cache.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"
#include "io/detail/binary.hpp"

namespace clothmix::io {

namespace {

using detail::load;

constexpr char kPc2Magic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr std::size_t kPc2Header = 32;

// Copies frames × points × 3 floats from `p` and checks every value is finite.
void load_positions(VertexCache& c, const char* p, std::endian order, const std::string& name) {
  const std::size_t n = static_cast<std::size_t>(c.frame_count) * c.point_count * 3;
  c.positions.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float v = load<float>(p + 4 * i, order);
    if (!std::isfinite(v)) {
      const auto per_frame = static_cast<std::size_t>(c.point_count) * 3;
      throw FormatError(
          {.file = name, .frame = static_cast<std::int64_t>(i / per_frame)},
          "vertex " + std::to_string((i % per_frame) / 3) + " has a non-finite coordinate",
          "finite positions");
    }
    c.positions[i] = v;
  }
}

void check_shape(const VertexCache& c, const char* what) {
  if (c.point_count < 0 || c.frame_count < 0 ||
      c.positions.size() != static_cast<std::size_t>(c.frame_count) * c.point_count * 3) {
    throw UsageError(std::string(what) + ": positions do not hold frame_count × point_count × 3");
  }
}

}  // namespace

VertexCache read_pc2(std::istream& in, const std::string& name) {
  const auto buf = detail::read_all(in, name);
  if (buf.size() < 12 || std::memcmp(buf.data(), kPc2Magic, 12) != 0) {
    throw FormatError({.file = name}, "not a PC2 file (bad magic)",
                      "\"POINTCACHE2\\0\" in the first 12 bytes");
  }
  if (buf.size() < kPc2Header) {
    throw FormatError({.file = name},
                      "truncated header of " + std::to_string(buf.size()) + " bytes",
                      "a 32-byte header");
  }
  const char* p = buf.data();
  const auto version = load<std::int32_t>(p + 12, std::endian::little);
  if (version != 1) {
    throw FormatError({.file = name}, "PC2 version " + std::to_string(version), "version 1");
  }
  VertexCache c;
  c.point_count = load<std::int32_t>(p + 16, std::endian::little);
  c.start_frame = load<float>(p + 20, std::endian::little);
  c.sample_rate = load<float>(p + 24, std::endian::little);
  c.frame_count = load<std::int32_t>(p + 28, std::endian::little);
  if (c.point_count <= 0 || c.frame_count <= 0) {
    throw FormatError({.file = name},
                      std::to_string(c.point_count) + " points and " +
                          std::to_string(c.frame_count) + " samples in the header",
                      "positive counts");
  }
  if (!std::isfinite(c.start_frame) || !std::isfinite(c.sample_rate) || !(c.sample_rate > 0)) {
    throw FormatError({.file = name}, "start frame or sample rate is not a finite number",
                      "a finite start frame and a positive sample rate");
  }
  const std::uint64_t expected = kPc2Header + std::uint64_t{12} *
                                                  static_cast<std::uint64_t>(c.point_count) *
                                                  static_cast<std::uint64_t>(c.frame_count);
  if (buf.size() != expected) {
    throw FormatError(
        {.file = name},
        std::string(buf.size() < expected ? "truncated payload: " : "trailing data: ") +
            "file has " + std::to_string(buf.size()) + " bytes for " +
            std::to_string(c.point_count) + " points × " + std::to_string(c.frame_count) +
            " samples",
        std::to_string(expected) + " bytes");
  }
  load_positions(c, p + kPc2Header, std::endian::little, name);
  return c;
}

VertexCache read_pc2(const std::string& path) {
  auto in = detail::open_binary(path);
  return read_pc2(in, path);
}

void write_pc2(std::ostream& out, const VertexCache& c) {
  check_shape(c, "write_pc2");
  out.write(kPc2Magic, 12);
  detail::store<std::int32_t>(out, 1, std::endian::little);
  detail::store<std::int32_t>(out, c.point_count, std::endian::little);
  detail::store<float>(out, c.start_frame, std::endian::little);
  detail::store<float>(out, c.sample_rate, std::endian::little);
  detail::store<std::int32_t>(out, c.frame_count, std::endian::little);
  detail::store_floats(out, c.positions.data(), c.positions.size(), std::endian::little);
}

void write_pc2(const std::string& path, const VertexCache& cache) {
  check_shape(cache, "write_pc2");
  atomic_write(path, [&](std::ostream& out) { write_pc2(out, cache); });
}

VertexCache read_mdd(std::istream& in, const std::string& name) {
  const auto buf = detail::read_all(in, name);
  if (buf.size() < 8) {
    throw FormatError({.file = name},
                      "truncated header of " + std::to_string(buf.size()) + " bytes",
                      "8 bytes of frame and point counts");
  }
  const char* p = buf.data();
  VertexCache c;
  c.frame_count = load<std::int32_t>(p, std::endian::big);
  c.point_count = load<std::int32_t>(p + 4, std::endian::big);
  if (c.point_count <= 0 || c.frame_count <= 0) {
    throw FormatError({.file = name},
                      std::to_string(c.frame_count) + " frames and " +
                          std::to_string(c.point_count) + " points in the header",
                      "positive big-endian counts");
  }
  const auto frames = static_cast<std::uint64_t>(c.frame_count);
  const auto points = static_cast<std::uint64_t>(c.point_count);
  const std::uint64_t plain = 8 + 4 * frames + 12 * points * frames;
  const std::uint64_t with_rest = plain + 12 * points;
  if (buf.size() != plain && buf.size() != with_rest) {
    throw FormatError({.file = name},
                      std::string(buf.size() < plain ? "truncated payload: " : "size mismatch: ") +
                          "file has " + std::to_string(buf.size()) + " bytes for " +
                          std::to_string(c.frame_count) + " frames × " +
                          std::to_string(c.point_count) + " points",
                      std::to_string(plain) + " bytes (or " + std::to_string(with_rest) +
                          " with a rest-pose frame)");
  }
  c.had_rest_frame = buf.size() == with_rest;
  std::vector<float> times(frames);
  for (std::size_t j = 0; j < frames; ++j) {
    times[j] = load<float>(p + 8 + 4 * j, std::endian::big);
    if (!std::isfinite(times[j])) {
      throw FormatError({.file = name, .frame = static_cast<std::int64_t>(j)},
                        "frame time is not finite", "finite times in seconds");
    }
  }
  if (frames > 1) {
    const double dt = static_cast<double>(times[1]) - times[0];
    if (dt > 0) {
      // Exporters store t_j = j / fps rounded to float32; round fps to 1e-3 to undo that.
      c.fps = static_cast<float>(std::round(1.0 / dt * 1000.0) / 1000.0);
      c.start_frame = static_cast<float>(std::round(times[0] * c.fps * 1000.0) / 1000.0);
    }
  }
  const char* data = p + 8 + 4 * frames + (c.had_rest_frame ? 12 * points : 0);
  load_positions(c, data, std::endian::big, name);
  return c;
}

VertexCache read_mdd(const std::string& path) {
  auto in = detail::open_binary(path);
  return read_mdd(in, path);
}

void write_mdd(std::ostream& out, const VertexCache& c) {
  check_shape(c, "write_mdd");
  if (!(c.fps > 0)) throw UsageError("write_mdd: fps must be positive");
  detail::store<std::int32_t>(out, c.frame_count, std::endian::big);
  detail::store<std::int32_t>(out, c.point_count, std::endian::big);
  for (std::int32_t j = 0; j < c.frame_count; ++j) {
    const double t = (static_cast<double>(c.start_frame) + j) / c.fps;
    detail::store<float>(out, static_cast<float>(t), std::endian::big);
  }
  detail::store_floats(out, c.positions.data(), c.positions.size(), std::endian::big);
}

void write_mdd(const std::string& path, const VertexCache& cache) {
  check_shape(cache, "write_mdd");
  if (!(cache.fps > 0)) throw UsageError("write_mdd: fps must be positive");
  atomic_write(path, [&](std::ostream& out) { write_mdd(out, cache); });
}

Frames to_frames(const VertexCache& c, const AxisOptions& axes) {
  Frames x(3 * static_cast<Index>(c.point_count), c.frame_count);
  for (std::size_t i = 0; i < c.positions.size(); ++i) x.data()[i] = c.positions[i];
  apply_frames(import_map(axes), x);
  return x;
}

VertexCache to_vertex_cache(const Frames& x, double fps, double start_frame,
                            const AxisOptions& axes) {
  if (x.rows() % 3 != 0) throw UsageError("to_vertex_cache: rows must be a multiple of 3");
  if (x.rows() / 3 > std::numeric_limits<std::int32_t>::max() ||
      x.cols() > std::numeric_limits<std::int32_t>::max()) {
    throw UsageError("to_vertex_cache: too many vertices or frames for a 32-bit count");
  }
  Frames y = x;
  apply_frames(export_map(axes), y);
  VertexCache c;
  c.point_count = static_cast<std::int32_t>(x.rows() / 3);
  c.frame_count = static_cast<std::int32_t>(x.cols());
  c.fps = static_cast<float>(fps);
  c.start_frame = static_cast<float>(start_frame);
  c.positions.resize(static_cast<std::size_t>(y.size()));
  for (Index i = 0; i < y.size(); ++i) {
    const double v = y.data()[i];
    if (!std::isfinite(v) || std::abs(v) > std::numeric_limits<float>::max()) {
      throw InputError(
          {.frame = i / y.rows()},
          "vertex " + std::to_string((i % y.rows()) / 3) + " does not fit a finite float32",
          "finite positions");
    }
    c.positions[static_cast<std::size_t>(i)] = static_cast<float>(v);
  }
  return c;
}

}  // namespace clothmix::io
