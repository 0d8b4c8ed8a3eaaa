#pragma once
// Shared aliases and the data-shape conventions used across clothmix.
//
// Conventions (METHOD.md §3, docs/conventions.md):
// - A mesh's vertex positions V are 3 × N (column i = vertex i, Y-up, metres).
// - Triangles F are 3 × T vertex indices, counter-clockwise seen from the front.
// - An animation X is 3N × F: column j = frame j, rows x0,y0,z0,x1,y1,z1,… so that
//   `Eigen::Map<Matrix3Xd>(X.col(j).data(), 3, N)` is that frame's V without a copy.
// - Double precision in all maths; float32 only at file boundaries.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace clothmix {

using Index = Eigen::Index;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
/// 3 × N vertex positions (column = vertex).
using Points = Eigen::Matrix3Xd;
/// 3 × T triangle vertex indices (column = triangle).
using Triangles = Eigen::Matrix3Xi;
/// 3N × F animation (column = frame, rows x0,y0,z0,x1,…).
using Frames = Eigen::MatrixXd;

/// View one column of a 3N × F animation as 3 × N points, without copying.
inline Eigen::Map<const Points> frame_points(const Frames& x, Index frame) {
  return {x.col(frame).data(), 3, x.rows() / 3};
}
inline Eigen::Map<Points> frame_points(Frames& x, Index frame) {
  return {x.col(frame).data(), 3, x.rows() / 3};
}

}  // namespace clothmix
