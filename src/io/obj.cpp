#include "clothmix/io/obj.hpp"

#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"
#include "clothmix/io/motion_io.hpp"
#include "io/detail/binary.hpp"

namespace clothmix::io {

namespace {

// What the pre-scan learns: exact positions (parsed with std::from_chars, correctly rounded) and
// the faces, validated line by line so that errors can name the line tinyobjloader does not give.
struct Scan {
  std::vector<double> positions;  // 3 per vertex
  std::vector<std::array<int, 3>> triangles;
  std::int64_t texcoords = 0;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::string_view next_token(std::string_view& s) {
  s = trim(s);
  std::size_t n = 0;
  while (n < s.size() && s[n] != ' ' && s[n] != '\t') ++n;
  auto tok = s.substr(0, n);
  s.remove_prefix(n);
  return tok;
}

// Parses a coordinate. A token that is exactly the shortest representation of a float32 value
// (as clothmix and most exporters write float32 data) reads as that float32 value, so float32
// caches survive an OBJ round trip bit for bit; other tokens read as the nearest double.
bool parse_double(std::string_view tok, double& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) return false;
  if (tok.size() <= 16 && std::isfinite(v)) {
    float f = 0;
    const auto rf = std::from_chars(tok.data(), tok.data() + tok.size(), f);
    if (rf.ec == std::errc() && static_cast<double>(f) != v) {
      char buf[32];
      const auto w = std::to_chars(buf, buf + sizeof buf, f);
      if (std::string_view(buf, static_cast<std::size_t>(w.ptr - buf)) == tok)
        v = static_cast<double>(f);
    }
  }
  return true;
}

Scan scan(const std::string& text, const std::string& name) {
  Scan out;
  std::vector<std::int64_t> face_lines;
  std::vector<std::vector<std::int64_t>> faces;  // 1-based or negative as written
  std::vector<std::int64_t> vertex_count_at;     // vertices defined before each face
  std::string_view rest(text);
  std::int64_t line_no = 0;
  while (!rest.empty()) {
    ++line_no;
    const auto nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    rest.remove_prefix(nl == std::string_view::npos ? rest.size() : nl + 1);
    line = trim(line);
    if (line.empty() || line.front() == '#') continue;
    const Location at{.file = name, .line = line_no};
    std::string_view body = line;
    const auto kw = next_token(body);
    if (kw == "v") {
      for (int k = 0; k < 3; ++k) {
        const auto tok = next_token(body);
        double v = 0;
        if (tok.empty() || !parse_double(tok, v)) {
          throw FormatError(at, "vertex coordinate '" + std::string(tok) + "'",
                            "three numbers after 'v'");
        }
        if (!std::isfinite(v)) {
          throw FormatError(at, "non-finite vertex coordinate '" + std::string(tok) + "'",
                            "finite coordinates");
        }
        out.positions.push_back(v);
      }
    } else if (kw == "vt") {
      for (int k = 0; k < 2; ++k) {
        const auto tok = next_token(body);
        double v = 0;
        if (tok.empty() || !parse_double(tok, v) || !std::isfinite(v)) {
          throw FormatError(at, "texture coordinate '" + std::string(tok) + "'",
                            "two finite numbers after 'vt'");
        }
      }
      ++out.texcoords;
    } else if (kw == "f") {
      std::vector<std::int64_t> idx;
      for (auto tok = next_token(body); !tok.empty(); tok = next_token(body)) {
        const auto slash = tok.find('/');
        const auto head = tok.substr(0, slash);
        std::int64_t i = 0;
        const auto r = std::from_chars(head.data(), head.data() + head.size(), i);
        if (r.ec != std::errc() || r.ptr != head.data() + head.size() || i == 0) {
          throw FormatError(at, "face vertex '" + std::string(tok) + "'",
                            "non-zero vertex indices (v, v/vt, v//vn or v/vt/vn)");
        }
        idx.push_back(i);
      }
      if (idx.size() < 3) {
        throw FormatError(at, "face with " + std::to_string(idx.size()) + " vertices",
                          "at least 3 vertices per face");
      }
      faces.push_back(std::move(idx));
      face_lines.push_back(line_no);
      vertex_count_at.push_back(static_cast<std::int64_t>(out.positions.size() / 3));
    }
  }
  const auto nv = static_cast<std::int64_t>(out.positions.size() / 3);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Location at{.file = name, .line = face_lines[f]};
    std::vector<int> resolved;
    for (auto i : faces[f]) {
      const std::int64_t r = i > 0 ? i - 1 : vertex_count_at[f] + i;
      if (r < 0 || r >= nv) {
        throw FormatError(at, "face refers to vertex " + std::to_string(i),
                          "indices 1.." + std::to_string(nv) + " (the file has " +
                              std::to_string(nv) + " vertices)");
      }
      resolved.push_back(static_cast<int>(r));
    }
    for (std::size_t a = 0; a < resolved.size(); ++a) {
      for (std::size_t b = a + 1; b < resolved.size(); ++b) {
        if (resolved[a] == resolved[b]) {
          throw FormatError(at, "face repeats vertex " + std::to_string(resolved[a] + 1),
                            "distinct vertices in a face");
        }
      }
    }
    for (std::size_t k = 1; k + 1 < resolved.size(); ++k)
      out.triangles.push_back({resolved[0], resolved[k], resolved[k + 1]});
  }
  if (nv == 0) throw FormatError({.file = name}, "no vertices", "'v x y z' lines");
  return out;
}

// Shortest representation (std::to_chars) of the float32 value when `v` is one, else of `v`
// (17 digits when the shortest one would read back as a float32 value; see parse_double).
std::string number(double v) {
  char buf[32];
  const auto f = static_cast<float>(v);
  if (static_cast<double>(f) == v) return {buf, std::to_chars(buf, buf + sizeof buf, f).ptr};
  std::string s(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
  double back = 0;
  if (parse_double(s, back) && back == v) return s;
  // The shortest form would read as a float32 value: write all 17 digits instead.
  return {buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17).ptr};
}

}  // namespace

mesh::TriMesh read_obj(std::istream& in, const std::string& name, const AxisOptions& axes) {
  const auto bytes = detail::read_all(in, name);
  const std::string text(bytes.begin(), bytes.end());
  const Scan s = scan(text, name);

  // tinyobjloader does the OBJ semantics (texture-coordinate association per face corner).
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  std::istringstream stream(text);
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &stream, nullptr,
                        /*triangulate=*/false, /*default_vcols_fallback=*/false)) {
    throw FormatError({.file = name}, "tinyobjloader could not parse it: " + err, "a valid OBJ");
  }

  const Index nv = static_cast<Index>(s.positions.size() / 3);
  mesh::TriMesh m;
  m.V.resize(3, nv);
  for (Index i = 0; i < nv; ++i)
    m.V.col(i) = Vec3(s.positions[3 * i], s.positions[3 * i + 1], s.positions[3 * i + 2]);
  m.F.resize(3, static_cast<Index>(s.triangles.size()));
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    m.F.col(static_cast<Index>(t)) << s.triangles[t][0], s.triangles[t][1], s.triangles[t][2];

  // Per-vertex uv when each vertex has one texture coordinate (or several with equal values).
  if (s.texcoords > 0 && static_cast<std::size_t>(nv) * 3 == attrib.vertices.size()) {
    Eigen::Matrix2Xd uv = Eigen::Matrix2Xd::Constant(2, nv, std::nan(""));
    bool consistent = true;
    for (const auto& shape : shapes) {
      for (const auto& corner : shape.mesh.indices) {
        if (corner.vertex_index < 0 || corner.vertex_index >= nv || corner.texcoord_index < 0 ||
            static_cast<std::size_t>(2 * corner.texcoord_index + 1) >= attrib.texcoords.size()) {
          consistent = false;
          break;
        }
        const Eigen::Vector2d t(attrib.texcoords[2 * corner.texcoord_index],
                                attrib.texcoords[2 * corner.texcoord_index + 1]);
        auto slot = uv.col(corner.vertex_index);
        if (std::isnan(slot(0))) {
          slot = t;
        } else if (slot != t) {
          consistent = false;
          break;
        }
      }
      if (!consistent) break;
    }
    if (consistent && uv.allFinite()) m.uv = uv;
  }

  const AxisMap map = import_map(axes);
  apply(map, m.V);
  if (map.mirrors()) m.F.row(1).swap(m.F.row(2));
  mesh::validate(m, name);
  return m;
}

mesh::TriMesh read_obj(const std::string& path, const AxisOptions& axes) {
  auto in = detail::open_binary(path);
  return read_obj(in, path, axes);
}

void write_obj(std::ostream& out, const mesh::TriMesh& m, const AxisOptions& axes) {
  const AxisMap map = export_map(axes);
  Points V = m.V;
  apply(map, V);
  const bool uv = m.has_uv();
  fmt::memory_buffer buf;
  fmt::format_to(std::back_inserter(buf), "# clothmix: {} vertices, {} triangles\n", V.cols(),
                 m.F.cols());
  for (Index i = 0; i < V.cols(); ++i) {
    fmt::format_to(std::back_inserter(buf), "v {} {} {}\n", number(V(0, i)), number(V(1, i)),
                   number(V(2, i)));
  }
  if (uv) {
    for (Index i = 0; i < m.uv.cols(); ++i)
      fmt::format_to(std::back_inserter(buf), "vt {} {}\n", number(m.uv(0, i)), number(m.uv(1, i)));
  }
  const bool rewind = map.mirrors();
  for (Index t = 0; t < m.F.cols(); ++t) {
    const int a = m.F(0, t) + 1, b = m.F(rewind ? 2 : 1, t) + 1, c = m.F(rewind ? 1 : 2, t) + 1;
    if (uv) {
      fmt::format_to(std::back_inserter(buf), "f {0}/{0} {1}/{1} {2}/{2}\n", a, b, c);
    } else {
      fmt::format_to(std::back_inserter(buf), "f {} {} {}\n", a, b, c);
    }
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

void write_obj(const std::string& path, const mesh::TriMesh& mesh, const AxisOptions& axes) {
  atomic_write(path, [&](std::ostream& out) { write_obj(out, mesh, axes); });
}

}  // namespace clothmix::io
