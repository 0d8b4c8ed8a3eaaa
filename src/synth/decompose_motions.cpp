// decompose_motions: the one call into FastICA (kept apart so the rest of synth links without it).
#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "clothmix/core/progress.hpp"
#include "clothmix/synth/decompose.hpp"
#include "synth/detail.hpp"

namespace clothmix::synth {

int component_cap(Index columns, int frames_per_component) {
  if (frames_per_component <= 0) return std::numeric_limits<int>::max();
  return static_cast<int>(std::max<Index>(1, columns / frames_per_component));
}

Decomposition decompose_motions(std::vector<mesh::Motion> motions,
                                const DecomposeOptions& options) {
  check_compatible(motions);
  report_progress(options.progress, {.stage = "decompose",
                                     .fraction = 0,
                                     .detail = "concatenating " + std::to_string(motions.size()) +
                                               " motions (" + to_string(options.domain) + ")"});
  Eigen::MatrixXd x = concatenate(motions, options.domain);
  ica::IcaOptions ica = options.ica;
  if (!ica.progress) ica.progress = options.progress;
  const Index n = x.cols();
  const int cap = component_cap(n, options.frames_per_component);
  std::vector<std::string> notes;
  std::vector<std::string> warnings;
  if (ica.components > cap) {
    warnings.push_back(fmt::format(
        "{} components requested for {} frames: more than 1 per {} frames (at most {}), so "
        "FastICA may over-learn (components that are single-frame spikes); consider "
        "components = {} or fewer",
        ica.components, n, options.frames_per_component, cap, cap));
  } else if (ica.components == 0 && cap < std::min<Index>(x.rows(), n)) {
    ica.max_components = cap;  // one whitening: by variance, at most the cap
  }
  ica::IcaModel model = ica::decompose(x, ica);
  report_progress(options.progress,
                  {.stage = "decompose",
                   .fraction = 1,
                   .detail = std::to_string(model.sources.rows()) + " components"});
  Decomposition d =
      detail::assemble(std::move(motions), options.domain, std::move(x), std::move(model));
  const ica::IcaReport& r = d.model.report;
  if (ica.max_components > 0 && r.variance_components != r.components) {
    notes.push_back(fmt::format(
        "variance {:.6g} needs {} components but {} frames allow at most {} (1 per {} frames, "
        "frames_per_component); using {} ({:.3f}% of the variance)",
        ica.variance,
        r.variance_components > 0 ? std::to_string(r.variance_components)
                                  : "more than " + std::to_string(cap),
        n, cap, options.frames_per_component, r.components, 100 * r.explained_variance));
  }
  d.notes = std::move(notes);
  d.warnings = std::move(warnings);
  return d;
}

}  // namespace clothmix::synth
