#include "clothmix/synth/mixer.hpp"

#include "clothmix/core/error.hpp"

namespace clothmix::synth {

namespace {

/// Δs of one motion as it acts on positions: Δs itself (position domain), or its running sum
/// from frame 1 with frame 0 ignored (velocity domain), a × F.
Eigen::MatrixXd effect(const Decomposition& d, const Eigen::MatrixXd& edited, int motion) {
  const MotionSpan& span = d.spans[static_cast<std::size_t>(motion)];
  Eigen::MatrixXd e = edited.middleCols(span.offset, span.frames) -
                      d.model.sources.middleCols(span.offset, span.frames);
  if (d.domain == Domain::Velocity) {
    e.col(0).setZero();
    for (Index j = 1; j < e.cols(); ++j) e.col(j) += e.col(j - 1);
  }
  return e;
}

}  // namespace

Mixer::Mixer(std::shared_ptr<const Decomposition> decomposition, ReconstructMode mode)
    : d_(std::move(decomposition)), mode_(mode) {
  if (!d_) throw UsageError("Mixer needs a decomposition");
  edited_ = d_->model.sources;
  for (int k = 0; k < d_->motion_count(); ++k) {
    applied_.push_back(Eigen::MatrixXd::Zero(d_->component_count(), d_->spans[k].frames));
  }
  rebuild_all_positions();
  dirty_ = false;
}

void Mixer::rebuild_all_positions() {
  positions_.clear();
  plain_base_.clear();
  for (int k = 0; k < d_->motion_count(); ++k) {
    Frames base;
    if (mode_ == ReconstructMode::Plain) {
      base = reconstruct_motion(*d_, d_->model.sources, k, {.mode = ReconstructMode::Plain}).X;
      plain_base_.push_back(base);
    } else {
      base = d_->motions[static_cast<std::size_t>(k)].X;
    }
    if (!applied_[k].isZero(0)) base.noalias() += d_->model.mixing * applied_[k];
    positions_.push_back(std::move(base));
  }
}

void Mixer::set_edits(std::vector<EditSpec> edits) {
  for (const auto& e : edits) check_edit(*d_, e);
  edits_ = std::move(edits);
  dirty_ = true;
}

void Mixer::set_edit(std::size_t index, EditSpec edit) {
  if (index >= edits_.size())
    throw UsageError("edit " + std::to_string(index) + " does not exist (" +
                     std::to_string(edits_.size()) + " edits)");
  check_edit(*d_, edit);
  edits_[index] = std::move(edit);
  dirty_ = true;
}

void Mixer::set_weights(std::size_t index, std::optional<double> alpha, std::optional<double> beta,
                        bool constrain) {
  EditSpec& e = edits_.at(index);
  e.alpha = alpha;
  e.beta = beta;
  e.constrain = constrain;
  dirty_ = true;
}

void Mixer::set_threshold(std::size_t index, double p) {
  edits_.at(index).selection.p = p;
  dirty_ = true;
}

void Mixer::set_selection(std::size_t index, SelectionSpec selection) {
  edits_.at(index).selection = std::move(selection);
  dirty_ = true;
}

void Mixer::set_mode(std::size_t index, EditMode mode) {
  edits_.at(index).mode = mode;
  dirty_ = true;
}

void Mixer::set_target_frames(std::size_t index, FrameRange frames) {
  edits_.at(index).target_frames = frames;
  dirty_ = true;
}

void Mixer::set_source_frames(std::size_t index, std::size_t source, FrameRange frames) {
  edits_.at(index).sources.at(source).frames = frames;
  dirty_ = true;
}

void Mixer::set_reconstruct_mode(ReconstructMode mode) {
  if (mode == mode_) return;
  mode_ = mode;
  rebuild_all_positions();
}

std::vector<ChangedFrames> Mixer::update() {
  std::vector<ChangedFrames> changed;
  if (!dirty_) return changed;
  const Decomposition& d = *d_;
  const Eigen::MatrixXd& s = d.model.sources;
  // Build everything first: an invalid edit throws here and leaves the state as it was.
  Eigen::MatrixXd edited = s;
  std::vector<EditPlan> plans;
  std::vector<int> plan_edit;
  for (std::size_t i = 0; i < edits_.size(); ++i) {
    std::vector<EditSpec> specs{edits_[i]};
    if (edits_[i].symmetric) {
      check_edit(d, edits_[i]);
      specs.push_back(mirror(edits_[i]));
    }
    for (const EditSpec& spec : specs) {
      EditPlan plan = build_plan(d, s, spec);
      apply_plan(plan, s, edited);
      plans.push_back(std::move(plan));
      plan_edit.push_back(static_cast<int>(i));
    }
  }
  for (int k = 0; k < d.motion_count(); ++k) {
    Eigen::MatrixXd now = effect(d, edited, k);
    const Eigen::MatrixXd diff = now - applied_[k];
    const Index frames = diff.cols();
    Index lo = 0;
    while (lo < frames && diff.col(lo).isZero(0)) ++lo;
    if (lo == frames) continue;  // this motion did not change
    Frames& pos = positions_[static_cast<std::size_t>(k)];
    if (now.isZero(0)) {
      // Back to the unedited motion: restore it exactly rather than subtracting.
      const Frames& base = mode_ == ReconstructMode::Plain
                               ? plain_base_[static_cast<std::size_t>(k)]
                               : d.motions[static_cast<std::size_t>(k)].X;
      pos.rightCols(frames - lo) = base.rightCols(frames - lo);
    } else {
      // diff is constant from some column on (the integrated tail in the velocity domain).
      Index hi = frames;
      while (hi - 1 > lo && diff.col(hi - 2) == diff.col(frames - 1)) --hi;
      pos.middleCols(lo, hi - lo).noalias() += d.model.mixing * diff.middleCols(lo, hi - lo);
      if (hi < frames && !diff.col(frames - 1).isZero(0)) {
        const Eigen::VectorXd offset = d.model.mixing * diff.col(frames - 1);
        pos.rightCols(frames - hi).colwise() += offset;
      } else if (hi < frames) {
        // zero tail: nothing beyond hi changed
        applied_[k] = std::move(now);
        changed.push_back({k, lo, hi});
        continue;
      }
    }
    applied_[k] = std::move(now);
    changed.push_back({k, lo, frames});
  }
  edited_ = std::move(edited);
  plans_ = std::move(plans);
  plan_edit_ = std::move(plan_edit);
  dirty_ = false;
  return changed;
}

const Frames& Mixer::positions(int motion) const {
  return positions_.at(static_cast<std::size_t>(motion));
}

mesh::Motion Mixer::motion(int motion) const {
  const mesh::Motion& input = d_->motions.at(static_cast<std::size_t>(motion));
  mesh::Motion out;
  out.mesh = input.mesh;
  out.fps = input.fps;
  out.start_frame = input.start_frame;
  out.name = input.name.empty() ? std::string("mixed") : input.name + "_mixed";
  out.X = positions_[static_cast<std::size_t>(motion)];
  return out;
}

SynthesisResult Mixer::result() const {
  SynthesisResult r;
  r.edited_sources = edited_;
  r.plans = plans_;
  r.plan_edit = plan_edit_;
  for (int k = 0; k < d_->motion_count(); ++k) {
    bool edited = false;
    for (const auto& p : plans_) edited = edited || p.target == k;
    if (!edited) continue;
    r.edited_motions.push_back(k);
    r.motions.push_back(motion(k));
  }
  return r;
}

}  // namespace clothmix::synth
