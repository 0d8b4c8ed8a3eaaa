#include "clothmix/synth/mixer.hpp"

#include "clothmix/core/error.hpp"
#include "synth/detail.hpp"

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

// The identity residual entries of motion `motion`'s columns.
ResidualMix identity_columns(const Decomposition& d, int motion) {
  const MotionSpan& span = d.spans[static_cast<std::size_t>(motion)];
  ResidualMix mix(static_cast<std::size_t>(span.frames));
  for (Index j = 0; j < span.frames; ++j)
    mix[static_cast<std::size_t>(j)].terms = {{span.offset + j, 1.0}};
  return mix;
}

}  // namespace

const Eigen::MatrixXd& Mixer::residual_of(int motion) {
  const std::size_t k = static_cast<std::size_t>(motion);
  if (residual_[k].size() == 0) {
    const MotionSpan& span = d_->spans[k];
    residual_[k] = truncation_residual(*d_, span.offset, span.offset + span.frames);
  }
  return residual_[k];
}

Mixer::Mixer(std::shared_ptr<const Decomposition> decomposition, ReconstructMode mode,
             ResidualMode residual)
    : d_(std::move(decomposition)), mode_(mode), residual_mode_(residual) {
  if (!d_) throw UsageError("Mixer needs a decomposition");
  edited_ = d_->model.sources;
  for (int k = 0; k < d_->motion_count(); ++k) {
    applied_.push_back(Eigen::MatrixXd::Zero(d_->component_count(), d_->spans[k].frames));
    applied_mix_.push_back(identity_columns(*d_, k));
  }
  residual_.resize(static_cast<std::size_t>(d_->motion_count()));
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
  reapply();
}

void Mixer::set_residual_mode(ResidualMode mode) {
  if (mode == residual_mode_) return;
  residual_mode_ = mode;
  reapply();
}

void Mixer::reapply() {
  for (auto& e : applied_) e.setZero();
  for (int k = 0; k < d_->motion_count(); ++k)
    applied_mix_[static_cast<std::size_t>(k)] = identity_columns(*d_, k);
  rebuild_all_positions();
  dirty_ = true;
  update();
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
  // The truncated residual of every column after the edits (ResidualMode; METHOD.md §4.3
  // Decision), exactly as synthesize() computes it.
  const ResidualMix mix =
      mode_ == ReconstructMode::Residual ? residual_mix(d, plans, residual_mode_) : ResidualMix{};
  const auto add_residual = [this, &d](Index c, double w, Eigen::Ref<Eigen::VectorXd> out) {
    const ColumnRef ref = d.column_ref(c);
    out.noalias() += w * residual_of(ref.motion).col(ref.frame);
  };
  for (int k = 0; k < d.motion_count(); ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const MotionSpan& span = d.spans[kk];
    Eigen::MatrixXd now = effect(d, edited, k);
    const Eigen::MatrixXd diff = now - applied_[kk];
    ResidualMix mix_now = identity_columns(d, k);
    if (!mix.empty()) {
      // Frame 0's velocity is not used: its entry stays the identity.
      for (Index j = d.domain == Domain::Velocity ? 1 : 0; j < span.frames; ++j)
        mix_now[static_cast<std::size_t>(j)] = mix[static_cast<std::size_t>(span.offset + j)];
    }
    const ResidualMix& mix_was = applied_mix_[kk];
    const Index frames = diff.cols();
    Index lo = 0;
    while (lo < frames && diff.col(lo).isZero(0)) ++lo;
    const auto same = [&](Index j) {
      return mix_now[static_cast<std::size_t>(j)] == mix_was[static_cast<std::size_t>(j)];
    };
    Index rlo = 0;
    while (rlo < frames && same(rlo)) ++rlo;
    if (lo == frames && rlo == frames) continue;  // this motion did not change
    bool mix_identity = true;
    for (Index j = 0; j < frames && mix_identity; ++j)
      mix_identity = mix_now[static_cast<std::size_t>(j)].is_identity(span.offset + j);
    Frames& pos = positions_[kk];
    Index changed_lo = std::min(lo, rlo);
    Index changed_hi = 0;
    if (now.isZero(0) && mix_identity) {
      // Back to the unedited motion: restore it exactly rather than subtracting.
      const Frames& base = mode_ == ReconstructMode::Plain ? plain_base_[kk] : d.motions[kk].X;
      pos.rightCols(frames - changed_lo) = base.rightCols(frames - changed_lo);
      changed_hi = frames;
    } else {
      if (lo < frames) {
        // diff is constant from some column on (the integrated tail in the velocity domain).
        Index hi = frames;
        while (hi - 1 > lo && diff.col(hi - 2) == diff.col(frames - 1)) --hi;
        pos.middleCols(lo, hi - lo).noalias() += d.model.mixing * diff.middleCols(lo, hi - lo);
        changed_hi = hi;
        if (hi < frames && !diff.col(frames - 1).isZero(0)) {
          const Eigen::VectorXd offset = d.model.mixing * diff.col(frames - 1);
          pos.rightCols(frames - hi).colwise() += offset;
          changed_hi = frames;
        }
      }
      if (rlo < frames) {
        Index rhi = frames;
        while (rhi > rlo && same(rhi - 1)) --rhi;
        // Only the columns whose residual entry changed: new change − applied change.
        if (residual_work_.rows() != d.data.rows() || residual_work_.cols() < rhi - rlo)
          residual_work_.resize(d.data.rows(), rhi - rlo);
        auto delta_x = residual_work_.leftCols(rhi - rlo);
        delta_x.setZero();
        for (Index j = rlo; j < rhi; ++j) {
          if (same(j)) continue;
          detail::add_residual_change(d, mix_now[static_cast<std::size_t>(j)],
                                      mix_was[static_cast<std::size_t>(j)], add_residual,
                                      delta_x.col(j - rlo));
        }
        detail::add_data_delta(d, rlo, rhi, delta_x, pos);
        changed_hi = std::max(changed_hi, d.domain == Domain::Velocity ? frames : rhi);
      }
    }
    applied_[kk] = std::move(now);
    applied_mix_[kk] = std::move(mix_now);
    changed.push_back({k, changed_lo, changed_hi});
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
  if (mode_ == ReconstructMode::Residual)
    r.residual_mix = residual_mix(*d_, plans_, residual_mode_);
  r.residual_scale = own_residual_weights(*d_, r.residual_mix);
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
