#pragma once
// A mesh animation: fixed topology plus positions over frames, and the velocity domain of
// METHOD.md §4.1.
#include <string>

#include "clothmix/mesh/tri_mesh.hpp"

namespace clothmix::mesh {

struct Motion {
  TriMesh mesh;              ///< topology (F), rest pose (V, uv); V may equal frame 0
  Frames X;                  ///< 3N × F positions, column = frame
  double fps = 24.0;         ///< frames per second
  double start_frame = 0.0;  ///< frame number of column 0 (as in PC2)
  std::string name;          ///< for messages and reports

  Index vertex_count() const { return X.rows() / 3; }
  Index frame_count() const { return X.cols(); }
};

/// Checks X has 3 × mesh.vertex_count() rows, at least one frame, finite values, fps > 0; throws
/// InputError naming `source`, and the first non-finite frame.
void validate(const Motion& motion, const std::string& source = {});

/// Velocity domain (METHOD.md §4.1): 3N × F with column j = p_j − p_{j−1} for j ≥ 1 and column 0
/// = 0 (the zeroed first frame; frame counts stay aligned with the positions).
Frames to_velocities(const Eigen::Ref<const Frames>& X);

/// Inverse of to_velocities: p'_0 = p0, p'_j = p'_{j−1} + v_j (column 0 of V is ignored).
/// `p0` is a 3N vector (the first frame of the target motion).
Frames from_velocities(const Eigen::Ref<const Frames>& V,
                       const Eigen::Ref<const Eigen::VectorXd>& p0);

}  // namespace clothmix::mesh
