#pragma once
// Reading and writing whole motions and meshes, the format chosen by the file extension:
//   .obj  (one mesh; or the first frame of an OBJ sequence when a numbered sequence is named)
//   .pc2  .mdd  .npy  (vertex caches; topology from `mesh_path` or an OBJ of the same stem)
//   .glb  (write only: binary glTF that plays the motion)
// Every reader treats its file as untrusted input (docs/formats.md); errors throw InputError /
// FormatError naming the file and the frame or line. Writers go through atomic_write.
#include <optional>
#include <string>

#include "clothmix/io/axes.hpp"
#include "clothmix/mesh/motion.hpp"

namespace clothmix::io {

struct ReadOptions {
  std::string mesh_path;      ///< topology for caches; empty = look for STEM.obj beside it
  std::optional<double> fps;  ///< override the frame rate (formats without one need it)
  AxisOptions axes;           ///< conversion into clothmix coordinates (mesh too)
  bool require_mesh = true;   ///< false: a cache without topology reads with F = 3 × 0
};

struct WriteOptions {
  AxisOptions axes;                ///< conversion out of clothmix coordinates
  bool write_topology_obj = true;  ///< for .pc2/.mdd/.npy: also write STEM.obj (frame 0)
};

/// Reads a motion from `path` (any format above but .glb).
mesh::Motion read_motion(const std::string& path, const ReadOptions& options = {});

/// Writes `motion` to `path` (format by extension).
void write_motion(const std::string& path, const mesh::Motion& motion,
                  const WriteOptions& options = {});

/// Reads one OBJ mesh (positions, triangles — polygons are fan-triangulated — and per-vertex uv
/// when every vertex has exactly one texture coordinate).
mesh::TriMesh read_obj(const std::string& path, const AxisOptions& axes = {});

/// Writes one OBJ mesh (with uv when present).
void write_obj(const std::string& path, const mesh::TriMesh& mesh, const AxisOptions& axes = {});

}  // namespace clothmix::io
