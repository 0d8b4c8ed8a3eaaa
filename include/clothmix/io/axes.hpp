#pragma once
// Coordinate conventions of files: clothmix is Y-up, right-handed, metres. Files may be Z-up
// (Blender, 3ds Max, Houdini on request) or left-handed (LightWave, hence many MDD files).
// The conversions are signed axis permutations (and an optional scale), so with scale 1 they are
// exact: a float32 value survives import and export bit for bit.
#include <array>

#include "clothmix/core/types.hpp"

namespace clothmix::io {

enum class UpAxis { Y, Z };
enum class Handedness { Right, Left };

/// How file coordinates map to clothmix's (Y-up, right-handed, metres).
///  - up Y, right: identity.          - up Z, right (Blender): (x, y, z) -> (x, z, -y).
///  - up Y, left (LightWave): (x, y, z) -> (x, y, -z).   - up Z, left: (x, y, z) -> (x, z, y).
/// A left-handed file is a mirror image, so OBJ faces are re-wound to keep their normals.
struct AxisOptions {
  UpAxis up = UpAxis::Y;                      ///< the file's up axis
  Handedness handedness = Handedness::Right;  ///< the file's handedness
  double scale = 1.0;                         ///< clothmix metres = scale × file units
};

/// A signed permutation with scale: out[k] = sign[k] · scale · in[axis[k]].
struct AxisMap {
  std::array<int, 3> axis{0, 1, 2};
  std::array<double, 3> sign{1, 1, 1};
  double scale = 1.0;
  bool identity() const;
  bool mirrors() const;  ///< true when the map reverses orientation (a handedness change)
};

/// File → clothmix.
AxisMap import_map(const AxisOptions& axes);
/// clothmix → file (the inverse of import_map).
AxisMap export_map(const AxisOptions& axes);

/// Applies `map` to every point of a 3 × N matrix, or every frame of a 3N × F animation.
void apply(const AxisMap& map, Eigen::Ref<Eigen::Matrix3Xd> points);
void apply_frames(const AxisMap& map, Frames& x);

/// Parses "y"/"z" (case-insensitive) and "right"/"left"; throws UsageError otherwise.
UpAxis parse_up_axis(const std::string& text);
Handedness parse_handedness(const std::string& text);

}  // namespace clothmix::io
