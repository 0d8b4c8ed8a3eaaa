#include "clothmix/io/motion_io.hpp"

#include <filesystem>
#include <string>

#include "clothmix/core/error.hpp"
#include "clothmix/io/gltf.hpp"
#include "clothmix/io/npy.hpp"
#include "clothmix/io/obj.hpp"
#include "clothmix/io/vertex_cache.hpp"
#include "io/detail/binary.hpp"

namespace clothmix::io {

namespace fs = std::filesystem;

namespace {

constexpr double kDefaultFps = 24.0;
const char* const kFormats = ".obj, .pc2, .mdd, .npy or .glb";

std::string stem_obj(const std::string& path) {
  return fs::path(path).replace_extension(".obj").string();
}

// The topology of a cache: --mesh, else STEM.obj beside it.
mesh::TriMesh cache_topology(const std::string& path, const ReadOptions& options, Index points,
                             const Frames& x, bool& found) {
  std::string mesh_path = options.mesh_path;
  if (mesh_path.empty()) {
    std::error_code ec;
    if (fs::exists(stem_obj(path), ec)) mesh_path = stem_obj(path);
  }
  found = !mesh_path.empty();
  if (!found) {
    if (options.require_mesh) {
      throw InputError({.file = path}, "no topology for this vertex cache",
                       "--mesh OBJ, or " + stem_obj(path) + " beside it");
    }
    mesh::TriMesh m;
    m.V = frame_points(x, 0);
    m.F.resize(3, 0);
    return m;
  }
  mesh::TriMesh m = read_obj(mesh_path, options.axes);
  if (m.vertex_count() != points) {
    throw InputError({.file = path},
                     "cache has " + std::to_string(points) + " vertices but mesh " + mesh_path +
                         " has " + std::to_string(m.vertex_count()),
                     "a mesh with the cache's vertex count");
  }
  return m;
}

}  // namespace

mesh::Motion read_motion(const std::string& path, const ReadOptions& options) {
  const std::string ext = detail::extension(path);
  mesh::Motion m;
  m.name = fs::path(path).stem().string();
  if (ext == ".obj") {
    const ObjSequence seq = find_obj_sequence(path);
    std::error_code ec;
    if (seq.files.size() > 1 || (seq.files.size() == 1 && !fs::exists(path, ec))) {
      m = read_obj_sequence(seq, options.axes);
    } else {
      m.mesh = read_obj(path, options.axes);
      m.X = Eigen::Map<const Eigen::VectorXd>(m.mesh.V.data(), m.mesh.V.size());
      m.name = fs::path(path).stem().string();
    }
    m.fps = options.fps.value_or(kDefaultFps);
  } else if (ext == ".pc2" || ext == ".mdd") {
    const VertexCache c = ext == ".pc2" ? read_pc2(path) : read_mdd(path);
    m.X = to_frames(c, options.axes);
    bool found = false;
    m.mesh = cache_topology(path, options, c.point_count, m.X, found);
    m.start_frame = c.start_frame;
    if (options.fps) {
      m.fps = *options.fps;
    } else if (ext == ".pc2") {
      m.fps = kDefaultFps / c.sample_rate;
    } else {
      m.fps = c.fps > 0 ? c.fps : kDefaultFps;
    }
  } else if (ext == ".npy") {
    auto in = detail::open_binary(path);
    m.X = read_npy_frames(in, path);
    apply_frames(import_map(options.axes), m.X);
    bool found = false;
    m.mesh = cache_topology(path, options, m.X.rows() / 3, m.X, found);
    m.fps = options.fps.value_or(kDefaultFps);
  } else if (ext == ".glb") {
    throw UsageError(path + ": .glb is write-only in clothmix (expected " + kFormats +
                     " minus .glb as input)");
  } else {
    throw UsageError(path + ": unknown format '" + ext + "' (expected .obj, .pc2, .mdd or .npy)");
  }
  mesh::validate(m, path);
  return m;
}

void write_motion(const std::string& path, const mesh::Motion& motion,
                  const WriteOptions& options) {
  mesh::validate(motion, motion.name);
  const std::string ext = detail::extension(path);
  const AxisOptions& axes = options.axes;
  auto frame0 = [&] {
    mesh::TriMesh t = motion.mesh;
    t.V = frame_points(motion.X, 0);
    return t;
  };
  if (ext == ".obj") {
    if (motion.frame_count() == 1) {
      write_obj(path, frame0(), axes);
    } else {
      write_obj_sequence(path, motion, axes);
    }
    return;
  }
  if (ext == ".glb") {
    write_glb(path, motion);
    return;
  }
  if (ext == ".pc2" || ext == ".mdd") {
    const VertexCache c = to_vertex_cache(motion.X, motion.fps, motion.start_frame, axes);
    if (ext == ".pc2") {
      write_pc2(path, c);
    } else {
      write_mdd(path, c);
    }
  } else if (ext == ".npy") {
    Frames x = motion.X;
    apply_frames(export_map(axes), x);
    write_npy_frames(path, x, /*float32=*/true);
  } else {
    throw UsageError(path + ": unknown format '" + ext + "' (expected " + kFormats + ")");
  }
  if (options.write_topology_obj && motion.mesh.F.cols() > 0) {
    try {
      write_obj(stem_obj(path), frame0(), axes);
    } catch (...) {
      std::error_code ec;
      fs::remove(path, ec);
      throw;
    }
  }
}

}  // namespace clothmix::io
