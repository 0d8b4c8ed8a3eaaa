#include "clothmix/io/npy.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"
#include "io/detail/binary.hpp"

namespace clothmix::io {

namespace {

using detail::load;

struct NpyArray {
  std::vector<std::int64_t> shape;
  bool fortran = false;
  bool float32 = false;
  std::endian order = std::endian::little;
  const char* data = nullptr;  // into the buffer
  std::int64_t count = 0;
};

// A tiny reader for the Python-literal dict of an .npy header:
// {'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& name) : s_(text), name_(name) {}

  void parse(NpyArray& a) {
    bool have_descr = false, have_order = false, have_shape = false;
    skip();
    expect('{');
    for (;;) {
      skip();
      if (peek() == '}') break;
      const std::string key = string_literal();
      skip();
      expect(':');
      skip();
      if (key == "descr") {
        descr(string_literal(), a);
        have_descr = true;
      } else if (key == "fortran_order") {
        a.fortran = boolean();
        have_order = true;
      } else if (key == "shape") {
        a.shape = tuple();
        have_shape = true;
      } else {
        fail("unknown header key '" + key + "'", "descr, fortran_order and shape");
      }
      skip();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      skip();
      if (peek() != '}') fail("malformed header dictionary", "',' or '}'");
    }
    if (!have_descr || !have_order || !have_shape)
      fail("header lacks a key", "descr, fortran_order and shape");
  }

 private:
  [[noreturn]] void fail(const std::string& what, const std::string& expected) const {
    throw FormatError({.file = name_, .key = "header"}, what, expected);
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n')) ++pos_;
  }
  void expect(char c) {
    if (peek() != c)
      fail(std::string("malformed header at character ") + std::to_string(pos_),
           std::string("'") + c + "'");
    ++pos_;
  }
  std::string string_literal() {
    const char q = peek();
    if (q != '\'' && q != '"') fail("malformed header: a key or string is not quoted", "'...'");
    ++pos_;
    const auto end = s_.find(q, pos_);
    if (end == std::string::npos) fail("unterminated string in header", "a closing quote");
    std::string out = s_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return out;
  }
  bool boolean() {
    if (s_.compare(pos_, 4, "True") == 0) {
      pos_ += 4;
      return true;
    }
    if (s_.compare(pos_, 5, "False") == 0) {
      pos_ += 5;
      return false;
    }
    fail("fortran_order is not True or False", "True or False");
  }
  std::vector<std::int64_t> tuple() {
    expect('(');
    std::vector<std::int64_t> dims;
    for (;;) {
      skip();
      if (peek() == ')') break;
      std::int64_t v = 0;
      bool digits = false;
      while (peek() >= '0' && peek() <= '9') {
        if (v > (std::numeric_limits<std::int64_t>::max() - 9) / 10)
          fail("shape dimension too large", "a dimension that fits the file");
        v = v * 10 + (peek() - '0');
        ++pos_;
        digits = true;
      }
      if (!digits) fail("malformed shape", "non-negative integers");
      skip();
      dims.push_back(v);
      if (dims.size() > 32) fail("shape has too many dimensions", "at most 3");
      if (peek() == ',')
        ++pos_;
      else if (peek() != ')')
        fail("malformed shape", "',' or ')'");
    }
    ++pos_;
    return dims;
  }
  void descr(const std::string& d, NpyArray& a) {
    if (d.size() == 3 && (d[0] == '<' || d[0] == '>' || d[0] == '=') && d[1] == 'f' &&
        (d[2] == '4' || d[2] == '8')) {
      a.order = d[0] == '>' ? std::endian::big : std::endian::little;
      a.float32 = d[2] == '4';
      return;
    }
    fail("dtype '" + d + "'", "float32 or float64 ('<f4', '>f4', '<f8', '>f8')");
  }

  const std::string& s_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

std::string shape_text(const NpyArray& a) {
  std::string s = "(";
  for (std::size_t i = 0; i < a.shape.size(); ++i) {
    s += std::to_string(a.shape[i]);
    if (i + 1 < a.shape.size() || a.shape.size() == 1) s += ",";
    if (i + 1 < a.shape.size()) s += " ";
  }
  return s + ")";
}

NpyArray parse(const std::vector<char>& buf, const std::string& name) {
  static constexpr char kMagic[] = "\x93NUMPY";
  if (buf.size() < 10 || std::memcmp(buf.data(), kMagic, 6) != 0) {
    throw FormatError({.file = name}, "not an .npy file (bad magic)",
                      "the bytes \\x93NUMPY at the start");
  }
  const int major = static_cast<unsigned char>(buf[6]);
  if (major < 1 || major > 3) {
    throw FormatError({.file = name}, "npy format version " + std::to_string(major),
                      "version 1, 2 or 3");
  }
  std::size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = load<std::uint16_t>(buf.data() + 8, std::endian::little);
    offset = 10;
  } else {
    if (buf.size() < 12) throw FormatError({.file = name}, "truncated header", "12 header bytes");
    header_len = load<std::uint32_t>(buf.data() + 8, std::endian::little);
    offset = 12;
  }
  if (header_len > buf.size() - offset) {
    throw FormatError({.file = name},
                      "header of " + std::to_string(header_len) + " bytes is longer than the file",
                      "a complete header");
  }
  const std::string header(buf.data() + offset, header_len);
  NpyArray a;
  HeaderParser(header, name).parse(a);
  offset += header_len;

  const std::size_t item = a.float32 ? 4 : 8;
  const std::size_t payload = buf.size() - offset;
  std::uint64_t count = 1;
  bool overflow = false;
  for (auto d : a.shape) {
    if (__builtin_mul_overflow(count, static_cast<std::uint64_t>(d), &count)) overflow = true;
  }
  if (overflow || count > payload / item || count * item != payload) {
    const bool short_payload = overflow || count > payload / item;
    throw FormatError({.file = name},
                      (short_payload ? "truncated payload: " : "trailing data: ") +
                          std::to_string(payload) + " bytes for shape " + shape_text(a),
                      overflow ? std::string("a shape that fits the file")
                               : std::to_string(count * item) + " bytes");
  }
  a.data = buf.data() + offset;
  a.count = static_cast<std::int64_t>(count);
  return a;
}

double element(const NpyArray& a, std::int64_t i) {
  return a.float32 ? static_cast<double>(load<float>(a.data + 4 * i, a.order))
                   : load<double>(a.data + 8 * i, a.order);
}

void write_header(std::ostream& out, const std::string& dict_body) {
  // Pad with spaces and end with '\n' so the data starts on a 64-byte boundary.
  std::string dict = "{" + dict_body + "}";
  std::size_t prefix = 10;
  std::size_t total = prefix + dict.size() + 1;
  bool v2 = false;
  std::size_t pad = (64 - total % 64) % 64;
  if (dict.size() + pad + 1 > 65535) {
    v2 = true;
    prefix = 12;
    total = prefix + dict.size() + 1;
    pad = (64 - total % 64) % 64;
  }
  dict.append(pad, ' ');
  dict.push_back('\n');
  out.write("\x93NUMPY", 6);
  out.put(v2 ? 2 : 1);
  out.put(0);
  if (v2) {
    detail::store<std::uint32_t>(out, static_cast<std::uint32_t>(dict.size()), std::endian::little);
  } else {
    detail::store<std::uint16_t>(out, static_cast<std::uint16_t>(dict.size()), std::endian::little);
  }
  out.write(dict.data(), static_cast<std::streamsize>(dict.size()));
}

void write_values(std::ostream& out, const double* data, std::size_t count, bool float32) {
  if (float32) {
    std::vector<float> f(data, data + count);
    detail::store_floats(out, f.data(), count, std::endian::little);
  } else {
    for (std::size_t i = 0; i < count; ++i)
      detail::store<double>(out, data[i], std::endian::little);
  }
}

}  // namespace

Eigen::MatrixXd read_npy_matrix(std::istream& in, const std::string& name) {
  const auto buf = detail::read_all(in, name);
  const NpyArray a = parse(buf, name);
  if (a.shape.size() != 1 && a.shape.size() != 2) {
    throw FormatError({.file = name}, "array of shape " + shape_text(a),
                      "a 1-D or 2-D array (rows, cols)");
  }
  const Index rows = a.shape[0];
  const Index cols = a.shape.size() == 2 ? a.shape[1] : 1;
  Eigen::MatrixXd m(rows, cols);
  for (Index i = 0; i < rows; ++i) {
    for (Index j = 0; j < cols; ++j) {
      const std::int64_t k = a.fortran ? i + j * rows : i * cols + j;
      const double v = element(a, k);
      if (!std::isfinite(v)) {
        throw FormatError(
            {.file = name, .key = "[" + std::to_string(i) + ", " + std::to_string(j) + "]"},
            "non-finite value", "finite numbers");
      }
      m(i, j) = v;
    }
  }
  return m;
}

Eigen::MatrixXd read_npy_matrix(const std::string& path) {
  auto in = detail::open_binary(path);
  return read_npy_matrix(in, path);
}

void write_npy_matrix(std::ostream& out, const Eigen::Ref<const Eigen::MatrixXd>& m, bool float32) {
  const std::string dict = std::string("'descr': '") + (float32 ? "<f4" : "<f8") +
                           "', 'fortran_order': False, 'shape': (" + std::to_string(m.rows()) +
                           ", " + std::to_string(m.cols()) + "), ";
  write_header(out, dict);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
  write_values(out, r.data(), static_cast<std::size_t>(r.size()), float32);
}

void write_npy_matrix(const std::string& path, const Eigen::Ref<const Eigen::MatrixXd>& m,
                      bool float32) {
  atomic_write(path, [&](std::ostream& out) { write_npy_matrix(out, m, float32); });
}

Frames read_npy_frames(std::istream& in, const std::string& name) {
  const auto buf = detail::read_all(in, name);
  const NpyArray a = parse(buf, name);
  if (a.shape.size() != 3 || a.shape[2] != 3) {
    throw FormatError({.file = name}, "array of shape " + shape_text(a),
                      "a motion of shape (frames, vertices, 3)");
  }
  const Index frames = a.shape[0], verts = a.shape[1];
  if (frames == 0 || verts == 0) {
    throw FormatError({.file = name}, "empty motion of shape " + shape_text(a),
                      "at least one frame and one vertex");
  }
  Frames x(3 * verts, frames);
  for (Index f = 0; f < frames; ++f) {
    for (Index v = 0; v < verts; ++v) {
      for (Index k = 0; k < 3; ++k) {
        const std::int64_t i =
            a.fortran ? f + v * frames + k * frames * verts : (f * verts + v) * 3 + k;
        const double value = element(a, i);
        if (!std::isfinite(value)) {
          throw FormatError({.file = name, .frame = f},
                            "vertex " + std::to_string(v) + " has a non-finite coordinate",
                            "finite positions");
        }
        x(3 * v + k, f) = value;
      }
    }
  }
  return x;
}

Frames read_npy_frames(const std::string& path) {
  auto in = detail::open_binary(path);
  return read_npy_frames(in, path);
}

void write_npy_frames(std::ostream& out, const Frames& x, bool float32) {
  const std::string dict = std::string("'descr': '") + (float32 ? "<f4" : "<f8") +
                           "', 'fortran_order': False, 'shape': (" + std::to_string(x.cols()) +
                           ", " + std::to_string(x.rows() / 3) + ", 3), ";
  write_header(out, dict);
  write_values(out, x.data(), static_cast<std::size_t>(x.size()), float32);
}

void write_npy_frames(const std::string& path, const Frames& x, bool float32) {
  if (x.rows() % 3 != 0) throw UsageError("write_npy_frames: rows must be a multiple of 3");
  atomic_write(path, [&](std::ostream& out) { write_npy_frames(out, x, float32); });
}

}  // namespace clothmix::io
