#pragma once
// Point caches as they are in the file: a flat POD of float32 positions (the interchange struct,
// converted once to double Eigen), and the PC2 and MDD readers and writers (docs/formats.md).
//
// PC2 (little-endian): char[12] "POINTCACHE2\0", int32 version = 1, int32 points,
//   float32 start frame, float32 sample rate (scene frames per sample), int32 samples,
//   then samples × points × float32 xyz.
// MDD (big-endian): int32 frames, int32 points, frames × float32 time in seconds, then
//   frames × points × float32 xyz; some exporters (Blender's among them) put one extra rest-pose
//   block before the first frame, which the reader detects by the file size and skips.
#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "clothmix/core/types.hpp"
#include "clothmix/io/axes.hpp"

namespace clothmix::io {

/// A vertex cache exactly as stored: frame-major float32 positions in file coordinates.
struct VertexCache {
  std::int32_t point_count = 0;  ///< vertices per frame
  std::int32_t frame_count = 0;  ///< frames (PC2 samples)
  float start_frame = 0.0f;      ///< frame number of the first sample
  float sample_rate = 1.0f;      ///< PC2: scene frames between samples (1 = every frame)
  float fps = 0.0f;              ///< frames per second when the file knows it (MDD), else 0
  bool had_rest_frame = false;   ///< MDD: the file carried an extra rest-pose block (skipped)
  std::vector<float> positions;  ///< frame_count × point_count × 3, xyz per point per frame

  /// Position component `k` of vertex `v` at frame `f`.
  float at(std::int64_t f, std::int64_t v, int k) const {
    return positions[static_cast<std::size_t>((f * point_count + v) * 3 + k)];
  }
};

/// PC2. Throws FormatError (bad magic, version, counts that disagree with the file size, a
/// truncated payload, non-finite values — naming the frame) or IoError.
VertexCache read_pc2(std::istream& in, const std::string& name);
VertexCache read_pc2(const std::string& path);
void write_pc2(std::ostream& out, const VertexCache& cache);
void write_pc2(const std::string& path, const VertexCache& cache);

/// MDD. fps comes from the frame times (1 / (t1 − t0); 0 for one frame), start_frame = t0 · fps.
VertexCache read_mdd(std::istream& in, const std::string& name);
VertexCache read_mdd(const std::string& path);
/// Writes times start_frame / fps + j / fps (fps must be > 0) and no rest-pose block.
void write_mdd(std::ostream& out, const VertexCache& cache);
void write_mdd(const std::string& path, const VertexCache& cache);

/// 3N × F double positions in clothmix coordinates (file → clothmix through `axes`).
Frames to_frames(const VertexCache& cache, const AxisOptions& axes = {});

/// A cache of `x` (3N × F, clothmix coordinates) in file coordinates through `axes`.
VertexCache to_vertex_cache(const Frames& x, double fps, double start_frame,
                            const AxisOptions& axes = {});

}  // namespace clothmix::io
