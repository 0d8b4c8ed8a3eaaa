#pragma once
// Measures of a synthesised motion for reports (METHOD.md §5): edge strain against the rest pose,
// the lowest point above the ground, and the per-vertex RMS difference to each input motion.
#include <string>
#include <vector>

#include "clothmix/mesh/motion.hpp"

namespace clothmix::synth {

struct MotionMeasures {
  double max_strain = 0;   ///< largest |l − l0| / l0 over all edges and frames (l0: mesh.V)
  double mean_strain = 0;  ///< mean over edges and frames
  double p99_strain = 0;   ///< 99th percentile
  /// Largest stretch max(l / l0 − 1, 0) over all edges and frames: the over-stretch of fig. 6.
  /// Cloth resists stretch; it does not resist compression (it buckles), so stretch is the
  /// measure of physical implausibility and compression is reported apart.
  double max_stretch = 0;
  double max_compression = 0;  ///< largest max(1 − l / l0, 0) over all edges and frames
  double min_height = 0;       ///< lowest y over all vertices and frames, minus ground_height
  /// RMS per-vertex distance to each reference, millimetres, over the common leading frames
  /// (rms_to_inputs_frames); NaN when there is none.
  std::vector<double> rms_to_inputs_mm;
  std::vector<Index> rms_to_inputs_frames;  ///< frames compared per reference
};

struct MeasureOptions {
  double ground_height = 0;  ///< y of the ground plane, metres
};

/// Measures `motion` against the rest lengths of motion.mesh.V and the `references` (each of the
/// same vertex count; compared over their first min(F, F_ref) frames). Throws UsageError for a
/// reference with a different vertex count.
MotionMeasures measure_motion(const mesh::Motion& motion,
                              const std::vector<const mesh::Motion*>& references = {},
                              const MeasureOptions& options = {});

}  // namespace clothmix::synth
