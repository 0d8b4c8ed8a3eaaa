#include "clothmix/synth/reconstruct.hpp"

#include <algorithm>
#include <set>

#include "clothmix/core/error.hpp"
#include "synth/detail.hpp"

namespace clothmix::synth {

std::string to_string(ReconstructMode mode) {
  return mode == ReconstructMode::Residual ? "residual" : "plain";
}

ReconstructMode parse_reconstruct_mode(const std::string& text) {
  if (text == "residual") return ReconstructMode::Residual;
  if (text == "plain") return ReconstructMode::Plain;
  throw UsageError("unknown reconstruction '" + text + "' (expected residual or plain)");
}

std::string to_string(ResidualMode mode) {
  return mode == ResidualMode::Scaled ? "scaled" : "kept";
}

ResidualMode parse_residual_mode(const std::string& text) {
  if (text == "scaled") return ResidualMode::Scaled;
  if (text == "kept") return ResidualMode::Kept;
  throw UsageError("unknown residual mode '" + text + "' (expected scaled or kept)");
}

Eigen::VectorXd residual_scale(const Decomposition& d, const std::vector<EditPlan>& plans) {
  Eigen::VectorXd rho = Eigen::VectorXd::Ones(d.column_count());
  for (const auto& plan : plans)
    for (Index j : plan.columns) rho(j) *= plan.residual;
  return rho;
}

Eigen::MatrixXd truncation_residual(const Decomposition& d, Index begin, Index end) {
  Eigen::MatrixXd r = d.data.middleCols(begin, end - begin);
  r.colwise() -= d.model.mean;
  r.noalias() -= d.model.mixing * d.model.sources.middleCols(begin, end - begin);
  return r;
}

std::pair<Index, Index> detail::changed_columns(const Decomposition& d,
                                                const Eigen::Ref<const Eigen::MatrixXd>& edited,
                                                int motion, const Eigen::VectorXd& residual_scale) {
  const MotionSpan& span = d.spans.at(static_cast<std::size_t>(motion));
  Index begin = span.frames;
  Index end = 0;
  const bool scaled = residual_scale.size() == d.column_count();
  for (Index j = 0; j < span.frames; ++j) {
    if (edited.col(span.offset + j) != d.model.sources.col(span.offset + j) ||
        (scaled && residual_scale(span.offset + j) != 1.0)) {
      begin = std::min(begin, j);
      end = j + 1;
    }
  }
  if (end <= begin) return {0, 0};
  return {begin, end};
}

Eigen::MatrixXd detail::data_delta(const Decomposition& d,
                                   const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                   Index begin, Index end, const Eigen::VectorXd& residual_scale) {
  const Index g = d.spans.at(static_cast<std::size_t>(motion)).offset + begin;
  const Index n = end - begin;
  Eigen::MatrixXd delta =
      d.model.mixing * (edited.middleCols(g, n) - d.model.sources.middleCols(g, n));
  if (residual_scale.size() == d.column_count()) {
    const Eigen::VectorXd factor = residual_scale.segment(g, n).array() - 1.0;
    if (!factor.isZero(0)) {
      delta.noalias() += truncation_residual(d, g, g + n) * factor.asDiagonal();
    }
  }
  return delta;
}

void detail::add_data_delta(const Decomposition& d, Index begin, Index end,
                            const Eigen::Ref<const Eigen::MatrixXd>& delta_x, Frames& positions) {
  if (end <= begin) return;
  const Index frames = positions.cols();
  if (d.domain == Domain::Position) {
    positions.middleCols(begin, end - begin) += delta_x;
    return;
  }
  // Velocity domain: p'_j = p_j + Σ_{k ≤ j} Δx_k (frame 0's velocity is not used).
  const Index first = std::max<Index>(begin, 1);
  if (first >= end) return;
  Eigen::VectorXd running = Eigen::VectorXd::Zero(delta_x.rows());
  for (Index j = first; j < end; ++j) {
    running += delta_x.col(j - begin);
    positions.col(j) += running;
  }
  if (end < frames) positions.rightCols(frames - end).colwise() += running;
}

Eigen::MatrixXd reconstruct_data(const Decomposition& d,
                                 const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                 const ReconstructOptions& options) {
  const MotionSpan& span = d.spans.at(static_cast<std::size_t>(motion));
  if (options.mode == ReconstructMode::Plain) {
    Eigen::MatrixXd x = d.model.mixing * edited.middleCols(span.offset, span.frames);
    x.colwise() += d.model.mean;
    return x;
  }
  Eigen::MatrixXd x = d.data.middleCols(span.offset, span.frames);
  const auto [begin, end] = detail::changed_columns(d, edited, motion, options.residual_scale);
  if (end > begin) {
    x.middleCols(begin, end - begin) +=
        detail::data_delta(d, edited, motion, begin, end, options.residual_scale);
  }
  return x;
}

Frames to_positions(const Decomposition& d, const Eigen::Ref<const Eigen::MatrixXd>& data,
                    int motion) {
  const mesh::Motion& input = d.motions.at(static_cast<std::size_t>(motion));
  if (d.domain == Domain::Position) return data;
  return mesh::from_velocities(data, input.X.col(0));
}

mesh::Motion reconstruct_motion(const Decomposition& d,
                                const Eigen::Ref<const Eigen::MatrixXd>& edited, int motion,
                                const ReconstructOptions& options) {
  const mesh::Motion& input = d.motions.at(static_cast<std::size_t>(motion));
  mesh::Motion out;
  out.mesh = input.mesh;
  out.fps = input.fps;
  out.start_frame = input.start_frame;
  out.name = input.name.empty() ? std::string("mixed") : input.name + "_mixed";
  if (options.mode == ReconstructMode::Plain) {
    out.X = to_positions(d, reconstruct_data(d, edited, motion, options), motion);
    return out;
  }
  // Residual: start from the input positions and add the (integrated) change of the changed
  // columns, so frames before the first edited one stay exactly as they were.
  out.X = input.X;
  const auto [begin, end] = detail::changed_columns(d, edited, motion, options.residual_scale);
  if (end > begin) {
    detail::add_data_delta(
        d, begin, end, detail::data_delta(d, edited, motion, begin, end, options.residual_scale),
        out.X);
  }
  return out;
}

const mesh::Motion* SynthesisResult::find(int motion) const {
  for (std::size_t k = 0; k < edited_motions.size(); ++k)
    if (edited_motions[k] == motion) return &motions[k];
  return nullptr;
}

Eigen::MatrixXd SynthesisResult::selection(std::size_t plan) const {
  const EditPlan& p = plans.at(plan);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(p.a.rows(), p.a.cols());
  for (const auto& qk : p.q) q = q.cwiseMax(qk);
  return q;
}

SynthesisResult synthesize(const Decomposition& d, const std::vector<EditSpec>& edits,
                           const SynthesisOptions& options) {
  SynthesisResult result;
  result.edited_sources = d.model.sources;
  std::set<int> edited;
  for (std::size_t i = 0; i < edits.size(); ++i) {
    report_progress(
        options.progress,
        {.stage = "edit",
         .fraction = static_cast<double>(i) / static_cast<double>(edits.size()),
         .detail = "edit " + std::to_string(i + 1) + "/" + std::to_string(edits.size())});
    std::vector<EditSpec> specs{edits[i]};
    if (edits[i].symmetric) specs.push_back(mirror(edits[i]));
    for (const EditSpec& spec : specs) {
      EditPlan plan = build_plan(d, d.model.sources, spec);
      apply_plan(plan, d.model.sources, result.edited_sources);
      edited.insert(plan.target);
      result.plans.push_back(std::move(plan));
      result.plan_edit.push_back(static_cast<int>(i));
    }
  }
  ReconstructOptions reconstruct{.mode = options.reconstruct};
  result.residual_scale = Eigen::VectorXd::Ones(d.column_count());
  if (options.reconstruct == ReconstructMode::Residual &&
      options.residual == ResidualMode::Scaled) {
    result.residual_scale = residual_scale(d, result.plans);
    reconstruct.residual_scale = result.residual_scale;
  }
  std::size_t done = 0;
  for (int motion : edited) {
    report_progress(options.progress,
                    {.stage = "reconstruct",
                     .fraction = static_cast<double>(done++) / static_cast<double>(edited.size()),
                     .detail = "motion " + std::to_string(motion)});
    result.edited_motions.push_back(motion);
    result.motions.push_back(reconstruct_motion(d, result.edited_sources, motion, reconstruct));
  }
  return result;
}

}  // namespace clothmix::synth
