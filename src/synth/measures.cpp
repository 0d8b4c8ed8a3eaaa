#include "clothmix/synth/measures.hpp"

#include <algorithm>
#include <limits>

#include "clothmix/core/error.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"

namespace clothmix::synth {

MotionMeasures measure_motion(const mesh::Motion& motion,
                              const std::vector<const mesh::Motion*>& references,
                              const MeasureOptions& options) {
  MotionMeasures out;
  const Index n = motion.mesh.vertex_count();
  if (motion.X.rows() != 3 * n)
    throw UsageError("motion '" + motion.name + "' does not match its mesh");
  if (motion.mesh.F.cols() > 0) {
    const mesh::Topology topo = mesh::build_topology(motion.mesh.F, n);
    const Eigen::VectorXd rest = mesh::edge_lengths(motion.mesh.V, topo.edges);
    if ((rest.array() > 0).all()) {
      const mesh::StrainStats st = mesh::animation_strain(motion.X, topo.edges, rest);
      out.max_strain = st.max;
      out.mean_strain = st.mean;
      out.p99_strain = st.p99;
      for (Index j = 0; j < motion.X.cols(); ++j) {
        const Eigen::VectorXd ratio =
            mesh::edge_lengths(frame_points(motion.X, j), topo.edges).cwiseQuotient(rest);
        out.max_stretch = std::max(out.max_stretch, ratio.maxCoeff() - 1);
        out.max_compression = std::max(out.max_compression, 1 - ratio.minCoeff());
      }
    }
  }
  double lowest = std::numeric_limits<double>::infinity();
  for (Index v = 0; v < n; ++v) lowest = std::min(lowest, motion.X.row(3 * v + 1).minCoeff());
  out.min_height = lowest - options.ground_height;
  for (const mesh::Motion* ref : references) {
    if (ref == nullptr) throw UsageError("null reference motion");
    if (ref->X.rows() != motion.X.rows()) {
      throw UsageError("reference '" + ref->name + "' has " + std::to_string(ref->X.rows() / 3) +
                       " vertices (expected " + std::to_string(n) + ")");
    }
    const Index frames = std::min(ref->X.cols(), motion.X.cols());
    out.rms_to_inputs_frames.push_back(frames);
    if (frames == 0) {
      out.rms_to_inputs_mm.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    out.rms_to_inputs_mm.push_back(
        1000.0 * mesh::rms_vertex_distance(motion.X.leftCols(frames), ref->X.leftCols(frames)));
  }
  return out;
}

}  // namespace clothmix::synth
