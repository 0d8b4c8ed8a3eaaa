#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/io/obj.hpp"

namespace clothmix::io {

namespace fs = std::filesystem;

namespace {

// "cloth.0001.obj" -> ("cloth.", "0001"); no match when the stem does not end in digits.
bool split_numbered(const std::string& filename, std::string& prefix, std::string& digits) {
  if (filename.size() < 5) return false;
  std::string ext = filename.substr(filename.size() - 4);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".obj") return false;
  std::size_t end = filename.size() - 4, begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(filename[begin - 1]))) --begin;
  if (begin == end) return false;
  prefix = filename.substr(0, begin);
  digits = filename.substr(begin, end - begin);
  return true;
}

std::map<std::int64_t, fs::path> siblings(const fs::path& dir, const std::string& prefix,
                                          std::vector<std::string>* widths = nullptr) {
  std::map<std::int64_t, fs::path> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
    const std::string fname = entry.path().filename().string();
    std::string p, d;
    if (!split_numbered(fname, p, d) || p != prefix || d.size() > 15) continue;
    const std::int64_t n = std::stoll(d);
    const fs::path file = dir.empty() ? fs::path(fname) : dir / fname;
    if (found.count(n)) {
      throw FormatError({.file = file.string()},
                        "frame number " + std::to_string(n) + " appears twice in the sequence (" +
                            found[n].string() + ")",
                        "one file per frame number");
    }
    found[n] = file;
    if (widths) widths->push_back(d);
  }
  return found;
}

}  // namespace

ObjSequence find_obj_sequence(const std::string& path) {
  const fs::path p(path);
  const fs::path dir = p.parent_path();
  std::string fname = p.filename().string();
  std::vector<std::string> candidates;
  std::string prefix, digits;
  std::error_code ec;
  if (fs::exists(p, ec)) {
    if (split_numbered(fname, prefix, digits)) candidates.push_back(prefix);
  } else {
    const std::string stem = p.stem().string();
    candidates = {stem + ".", stem + "_", stem};
  }
  for (const auto& pre : candidates) {
    std::vector<std::string> numbers;
    const auto found = siblings(dir, pre, &numbers);
    if (found.empty()) continue;
    ObjSequence seq;
    seq.first_number = found.begin()->first;
    seq.prefix = (dir.empty() ? fs::path(pre) : dir / pre).string();
    const bool padded = std::all_of(numbers.begin(), numbers.end(), [&](const std::string& d) {
      return d.size() == numbers.front().size();
    });
    seq.width = padded && numbers.front().size() > 1 ? static_cast<int>(numbers.front().size()) : 0;
    std::int64_t expect = seq.first_number;
    for (const auto& [n, file] : found) {
      if (n != expect) {
        throw FormatError({.file = path, .frame = expect - seq.first_number},
                          "OBJ sequence has no file for frame number " + std::to_string(expect),
                          "consecutive frame numbers from " + std::to_string(seq.first_number) +
                              " (next present: " + file.string() + ")");
      }
      seq.files.push_back(file.string());
      ++expect;
    }
    return seq;
  }
  return {};
}

mesh::Motion read_obj_sequence(const ObjSequence& seq, const AxisOptions& axes) {
  if (seq.files.empty()) throw UsageError("read_obj_sequence: empty sequence");
  mesh::Motion m;
  m.mesh = read_obj(seq.files.front(), axes);
  const Index n = m.mesh.vertex_count();
  m.X.resize(3 * n, static_cast<Index>(seq.files.size()));
  for (std::size_t j = 0; j < seq.files.size(); ++j) {
    const auto& file = seq.files[j];
    mesh::TriMesh frame = j == 0 ? m.mesh : read_obj(file, axes);
    const Location at{.file = file, .frame = static_cast<std::int64_t>(j)};
    if (frame.vertex_count() != n) {
      throw FormatError(at, "frame has " + std::to_string(frame.vertex_count()) + " vertices",
                        std::to_string(n) + " vertices, as the first frame " + seq.files.front());
    }
    if (frame.F.cols() != m.mesh.F.cols()) {
      throw FormatError(
          at, "frame has " + std::to_string(frame.F.cols()) + " triangles",
          std::to_string(m.mesh.F.cols()) + " triangles, as the first frame " + seq.files.front());
    }
    for (Index t = 0; t < frame.F.cols(); ++t) {
      if (frame.F.col(t) != m.mesh.F.col(t)) {
        throw FormatError(at, "triangle " + std::to_string(t) + " differs from the first frame's",
                          "the same faces in every frame (" + seq.files.front() + ")");
      }
    }
    m.X.col(static_cast<Index>(j)) = Eigen::Map<const Eigen::VectorXd>(frame.V.data(), 3 * n);
  }
  m.start_frame = static_cast<double>(seq.first_number);
  m.name = fs::path(seq.prefix).filename().string();
  return m;
}

std::vector<std::string> write_obj_sequence(const std::string& path, const mesh::Motion& motion,
                                            const AxisOptions& axes) {
  const fs::path p(path);
  const fs::path dir = p.parent_path();
  std::string prefix, digits;
  std::int64_t first = 1;
  int width = 4;
  if (split_numbered(p.filename().string(), prefix, digits)) {
    first = std::stoll(digits);
    width = digits.size() > 1 ? static_cast<int>(digits.size()) : 0;
  } else {
    prefix = p.stem().string() + ".";
    if (motion.start_frame >= 0 && std::floor(motion.start_frame) == motion.start_frame &&
        motion.start_frame < 1e15) {
      first = static_cast<std::int64_t>(motion.start_frame);
    }
  }
  std::vector<std::string> written;
  mesh::TriMesh frame = motion.mesh;
  try {
    for (Index j = 0; j < motion.frame_count(); ++j) {
      const std::string name =
          prefix +
          (width > 0 ? fmt::format("{:0{}d}", first + j, width) : std::to_string(first + j)) +
          ".obj";
      const std::string file = (dir.empty() ? fs::path(name) : dir / name).string();
      frame.V = frame_points(motion.X, j);
      write_obj(file, frame, axes);
      written.push_back(file);
    }
  } catch (...) {
    std::error_code ec;
    for (const auto& f : written) fs::remove(f, ec);
    throw;
  }
  // Remove frames of an earlier sequence with this prefix that lie outside the new range.
  for (const auto& [n, file] : siblings(dir, prefix)) {
    if (n < first || n >= first + motion.frame_count()) {
      std::error_code ec;
      fs::remove(file, ec);
    }
  }
  return written;
}

}  // namespace clothmix::io
