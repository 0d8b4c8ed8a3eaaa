#pragma once
// Geometric measures: edge lengths, triangle areas, edge strain against a rest pose (METHOD.md §5).
#include "clothmix/core/types.hpp"

namespace clothmix::mesh {

/// E edge lengths for 2 × E `edges` over 3 × N points.
Eigen::VectorXd edge_lengths(const Points& V, const Eigen::Matrix2Xi& edges);

/// T triangle areas.
Eigen::VectorXd triangle_areas(const Points& V, const Triangles& F);

/// 3 × T unit normals (zero for degenerate triangles).
Points triangle_normals(const Points& V, const Triangles& F);

/// Per-edge strain |l − l0| / l0 of V against rest lengths l0 (E entries, l0 > 0).
Eigen::VectorXd edge_strain(const Points& V, const Eigen::Matrix2Xi& edges,
                            const Eigen::VectorXd& rest_lengths);

struct StrainStats {
  double max = 0;   ///< largest |l − l0| / l0
  double mean = 0;  ///< mean over edges
  double p99 = 0;   ///< 99th percentile
};

/// Summary of a strain vector.
StrainStats summarize_strain(const Eigen::VectorXd& strain);

/// Strain statistics of every frame of a 3N × F animation against rest lengths, pooled over all
/// edges and frames (max, mean, 99th percentile).
StrainStats animation_strain(const Frames& X, const Eigen::Matrix2Xi& edges,
                             const Eigen::VectorXd& rest_lengths);

/// Axis-aligned bounding box of a 3N × F animation over all frames: (min, max).
std::pair<Vec3, Vec3> bounding_box(const Frames& X);

/// Root-mean-square per-vertex distance between two 3N × F animations of equal shape, metres.
double rms_vertex_distance(const Frames& a, const Frames& b);

}  // namespace clothmix::mesh
