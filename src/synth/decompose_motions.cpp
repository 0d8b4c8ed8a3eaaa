// decompose_motions: the one call into FastICA (kept apart so the rest of synth links without it).
#include "clothmix/core/progress.hpp"
#include "clothmix/synth/decompose.hpp"
#include "synth/detail.hpp"

namespace clothmix::synth {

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
  ica::IcaModel model = ica::decompose(x, ica);
  report_progress(options.progress,
                  {.stage = "decompose",
                   .fraction = 1,
                   .detail = std::to_string(model.sources.rows()) + " components"});
  return detail::assemble(std::move(motions), options.domain, std::move(x), std::move(model));
}

}  // namespace clothmix::synth
