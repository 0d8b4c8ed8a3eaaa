#pragma once
// Wavefront OBJ meshes and numbered OBJ sequences (one OBJ per frame: name.0001.obj,
// name_12.obj, name3.obj). Positions, triangles (polygons fan-triangulated) and per-vertex uv
// when every vertex has exactly one texture coordinate. Normals, materials and groups are ignored.
#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "clothmix/io/axes.hpp"
#include "clothmix/mesh/motion.hpp"
#include "clothmix/mesh/tri_mesh.hpp"

namespace clothmix::io {

/// Reads one OBJ from a stream. Every vertex line must have three finite coordinates and every
/// face at least three in-range vertex indices; errors name `name` and the line.
mesh::TriMesh read_obj(std::istream& in, const std::string& name, const AxisOptions& axes = {});

/// Writes one OBJ. Coordinates that are exact float32 values are printed with the shortest
/// float32 representation, others with the shortest double one, so reading gives them back.
void write_obj(std::ostream& out, const mesh::TriMesh& mesh, const AxisOptions& axes = {});

/// The files of a numbered OBJ sequence, in frame order.
struct ObjSequence {
  std::vector<std::string> files;  ///< one path per frame, ascending frame number
  std::int64_t first_number = 0;   ///< frame number of files[0] (from its name)
  std::string prefix;              ///< path up to the number, e.g. "out/cloth."
  int width = 0;                   ///< zero-padded width of the number (0 = none)
};

/// Finds the sequence `path` belongs to: its name must end in digits before ".obj"
/// (name.0001.obj, name_12.obj, name3.obj), and its siblings with the same prefix are the other
/// frames. When `path` does not exist, STEM.N.obj, STEM_N.obj and STEMN.obj are looked for.
/// Returns an empty `files` when `path` is not part of a sequence. Throws FormatError when the
/// numbers have a gap or a repeat.
ObjSequence find_obj_sequence(const std::string& path);

/// Reads every frame of `sequence`; each must have the first frame's vertex count and faces
/// (FormatError naming the file and frame otherwise). fps = 24 unless overridden later.
mesh::Motion read_obj_sequence(const ObjSequence& sequence, const AxisOptions& axes = {});

/// Writes one OBJ per frame (faces and uv of `motion.mesh`, positions of each frame). File names
/// come from `path`: when it already ends in a number that number is the first frame and its
/// width is kept; otherwise STEM.NNNN.obj from motion.start_frame (when an integer ≥ 0, else 1).
/// Frames of an earlier, longer sequence with the same prefix are removed. Returns the files.
std::vector<std::string> write_obj_sequence(const std::string& path, const mesh::Motion& motion,
                                            const AxisOptions& axes = {});

}  // namespace clothmix::io
