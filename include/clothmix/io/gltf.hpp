#pragma once
// Binary glTF 2.0 (.glb) export of a motion that plays in three.js (GLTFLoader + AnimationMixer)
// and Blender's glTF importer. Encoding (docs/formats.md): one mesh whose base POSITION is frame
// 0 and whose morph target j−1 holds the displacement X_j − X_0 of frame j ≥ 1, animated by one
// "weights" channel with LINEAR interpolation whose keyframe j is one-hot on target j−1, so the
// player interpolates positions linearly between frames. glTF is Y-up metres like clothmix, so
// no axis conversion applies.
#include <ostream>
#include <string>

#include "clothmix/mesh/motion.hpp"

namespace clothmix::io {

/// Writes `motion` as a .glb to a stream (throws UsageError for an invalid motion).
void write_glb(std::ostream& out, const mesh::Motion& motion);

/// Writes `motion` as a .glb file through atomic_write.
void write_glb(const std::string& path, const mesh::Motion& motion);

}  // namespace clothmix::io
