#pragma once
// Decomposition of several motions of one mesh by one ICA (METHOD.md §4.1): the motions are
// turned into velocities (default) or positions, concatenated along time with each motion's first
// column zeroed in the velocity domain, and decomposed once by FastICA (ica::decompose). The
// result keeps the map from each column of the concatenated data to (motion, frame).
//
// Frame numbers throughout synth are 0-based column indices of a motion (not its start_frame).
#include <memory>
#include <string>
#include <vector>

#include "clothmix/core/types.hpp"
#include "clothmix/ica/fastica.hpp"
#include "clothmix/mesh/motion.hpp"

namespace clothmix::synth {

/// The domain the data is decomposed in (METHOD.md §4.1 Decision; default velocity).
enum class Domain {
  Velocity,  ///< column j = p_j − p_{j−1}, column 0 of each motion = 0 (the zeroed boundary)
  Position,  ///< column j = p_j
};

/// "velocity" / "position".
std::string to_string(Domain domain);
/// Parses "velocity" / "position"; throws UsageError naming the accepted values otherwise.
Domain parse_domain(const std::string& text);

struct DecomposeOptions {
  Domain domain = Domain::Velocity;  ///< METHOD.md §4.1 Decision
  ica::IcaOptions ica;               ///< components (0 = by variance, default 99.9 %), seed, …
  /// Over-learning guard: at least this many frames (concatenated columns N) per component,
  /// a ≤ max(1, ⌊N / frames_per_component⌋). With fewer samples per dimension FastICA fits
  /// single-frame spikes instead of motion (docs/recipes.md, "How many components": on the demo's
  /// 288 frames, 131 components gave 125 spikes, 57 gave 30, 28 gave 3). A count chosen by
  /// `variance` is capped there (noted in Decomposition::notes); an explicit ica.components above
  /// it is kept, with a warning in Decomposition::warnings. 0 disables. Default 10.
  int frames_per_component = 10;
  ProgressCallback progress;  ///< also passed to ICA when ica.progress is empty
};

/// The component count decompose_motions uses for N columns: max(1, ⌊N / frames_per_component⌋),
/// or no cap (a very large number) when frames_per_component ≤ 0.
int component_cap(Index columns, int frames_per_component);

/// Where one motion's columns sit in the concatenated data.
struct MotionSpan {
  Index offset = 0;  ///< first column of the motion in the concatenated data
  Index frames = 0;  ///< number of columns (= the motion's frame count)
};

/// A concatenated column's origin.
struct ColumnRef {
  int motion = 0;   ///< index into Decomposition::motions
  Index frame = 0;  ///< 0-based frame within that motion
};

/// Several motions of one mesh and their single ICA model.
///   m = 3 × vertex count, N = Σ frames of all motions, a = component count.
struct Decomposition {
  Domain domain = Domain::Velocity;
  std::vector<mesh::Motion> motions;  ///< the inputs (positions), in order; all of one mesh
  std::vector<MotionSpan> spans;      ///< per motion: its columns in `data` / `model.sources`
  Eigen::MatrixXd data;               ///< x, m × N: the domain data that was decomposed
  ica::IcaModel model;                ///< A m × a, W a × m, s a × N, mean m
  /// Things a user should know about the decomposition, e.g. that the variance target was capped
  /// by DecomposeOptions::frames_per_component (with the numbers).
  std::vector<std::string> notes;
  /// Things a user should act on, e.g. an explicit component count above the over-learning cap.
  std::vector<std::string> warnings;

  Index component_count() const { return model.sources.rows(); }
  Index column_count() const { return data.cols(); }
  int motion_count() const { return static_cast<int>(motions.size()); }
  /// Global column of `frame` of `motion` (no range check beyond CLOTHMIX_ASSERT).
  Index column(int motion, Index frame) const { return spans[motion].offset + frame; }
  /// (motion, frame) of a global column. Throws UsageError when out of range.
  ColumnRef column_ref(Index column) const;
  /// Index of the motion called `name`, or −1.
  int find_motion(const std::string& name) const;
};

/// Checks that every motion has the vertex count and faces of motions[0] and at least 2 frames;
/// throws InputError naming the offending motion (its name, or "motion K") and what differs.
void check_compatible(const std::vector<mesh::Motion>& motions);

/// The domain data of one motion: positions, or velocities with column 0 = 0 (3N × F).
Frames domain_data(const mesh::Motion& motion, Domain domain);

/// Concatenates the motions' domain data (m × Σ F), boundary columns zeroed in velocity domain.
Eigen::MatrixXd concatenate(const std::vector<mesh::Motion>& motions, Domain domain);

/// Decomposes the motions once (METHOD.md §4.1, eq. 3 over x = [x_1 | x_2 | …]).
/// Throws InputError for incompatible motions (check_compatible), UsageError from ICA.
Decomposition decompose_motions(std::vector<mesh::Motion> motions,
                                const DecomposeOptions& options = {});

/// Builds a Decomposition from motions and an already-computed model (e.g. read from a model
/// directory, or hand-made in tests). Checks the shapes: model.sources a × N, mixing m × a,
/// mean m (unmixing may be empty). Throws InputError / UsageError on mismatch.
Decomposition make_decomposition(std::vector<mesh::Motion> motions, Domain domain,
                                 ica::IcaModel model);

}  // namespace clothmix::synth
