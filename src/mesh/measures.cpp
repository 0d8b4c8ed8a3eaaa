#include "clothmix/mesh/measures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "clothmix/core/assert.hpp"

namespace clothmix::mesh {

Eigen::VectorXd edge_lengths(const Points& V, const Eigen::Matrix2Xi& edges) {
  Eigen::VectorXd l(edges.cols());
  for (Index e = 0; e < edges.cols(); ++e) l(e) = (V.col(edges(1, e)) - V.col(edges(0, e))).norm();
  return l;
}

Eigen::VectorXd triangle_areas(const Points& V, const Triangles& F) {
  Eigen::VectorXd a(F.cols());
  for (Index t = 0; t < F.cols(); ++t) {
    const Vec3 e1 = V.col(F(1, t)) - V.col(F(0, t));
    const Vec3 e2 = V.col(F(2, t)) - V.col(F(0, t));
    a(t) = 0.5 * e1.cross(e2).norm();
  }
  return a;
}

Points triangle_normals(const Points& V, const Triangles& F) {
  Points n(3, F.cols());
  for (Index t = 0; t < F.cols(); ++t) {
    const Vec3 c = (V.col(F(1, t)) - V.col(F(0, t))).cross(V.col(F(2, t)) - V.col(F(0, t)));
    const double len = c.norm();
    n.col(t) = len > 0 ? Vec3(c / len) : Vec3::Zero();
  }
  return n;
}

Eigen::VectorXd edge_strain(const Points& V, const Eigen::Matrix2Xi& edges,
                            const Eigen::VectorXd& rest_lengths) {
  CLOTHMIX_ASSERT(rest_lengths.size() == edges.cols(), "one rest length per edge");
  Eigen::VectorXd s(edges.cols());
  for (Index e = 0; e < edges.cols(); ++e) {
    const double l = (V.col(edges(1, e)) - V.col(edges(0, e))).norm();
    s(e) = std::abs(l - rest_lengths(e)) / rest_lengths(e);
  }
  return s;
}

namespace {
double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  const auto idx = std::min(k, v.size() - 1);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(idx), v.end());
  return v[idx];
}
}  // namespace

StrainStats summarize_strain(const Eigen::VectorXd& strain) {
  StrainStats st;
  if (strain.size() == 0) return st;
  st.max = strain.maxCoeff();
  st.mean = strain.mean();
  std::vector<double> v(strain.data(), strain.data() + strain.size());
  st.p99 = percentile(v, 0.99);
  return st;
}

StrainStats animation_strain(const Frames& X, const Eigen::Matrix2Xi& edges,
                             const Eigen::VectorXd& rest_lengths) {
  std::vector<double> all;
  all.reserve(static_cast<std::size_t>(edges.cols() * X.cols()));
  StrainStats st;
  double sum = 0;
  for (Index j = 0; j < X.cols(); ++j) {
    const Points V = frame_points(X, j);
    const Eigen::VectorXd s = edge_strain(V, edges, rest_lengths);
    for (Index e = 0; e < s.size(); ++e) {
      all.push_back(s(e));
      sum += s(e);
      st.max = std::max(st.max, s(e));
    }
  }
  if (all.empty()) return st;
  st.mean = sum / static_cast<double>(all.size());
  st.p99 = percentile(all, 0.99);
  return st;
}

std::pair<Vec3, Vec3> bounding_box(const Frames& X) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (Index j = 0; j < X.cols(); ++j) {
    const auto V = frame_points(X, j);
    if (V.cols() == 0) continue;
    lo = lo.cwiseMin(V.rowwise().minCoeff());
    hi = hi.cwiseMax(V.rowwise().maxCoeff());
  }
  return {lo, hi};
}

double rms_vertex_distance(const Frames& a, const Frames& b) {
  CLOTHMIX_ASSERT(a.rows() == b.rows() && a.cols() == b.cols(), "equal shapes");
  const Index count = (a.rows() / 3) * a.cols();
  if (count == 0) return 0;
  return std::sqrt((a - b).squaredNorm() / static_cast<double>(count));
}

}  // namespace clothmix::mesh
