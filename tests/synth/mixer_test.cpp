// The interactive Mixer gives the same results as the one-shot synthesize after every change.
#include "clothmix/synth/mixer.hpp"

#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "synth/fixtures.hpp"

namespace clothmix::synth {
namespace {

using testing::hand_decomposition;

double max_diff(const Frames& a, const Frames& b) { return (a - b).cwiseAbs().maxCoeff(); }

void expect_matches(const Mixer& mixer, const std::vector<EditSpec>& edits,
                    ReconstructMode mode = ReconstructMode::Residual,
                    ResidualMode residual = ResidualMode::Follow) {
  const SynthesisResult ref =
      synthesize(mixer.decomposition(), edits, {.reconstruct = mode, .residual = residual});
  EXPECT_LE((mixer.edited_sources() - ref.edited_sources).cwiseAbs().maxCoeff(), 1e-13);
  for (int k = 0; k < mixer.decomposition().motion_count(); ++k) {
    const mesh::Motion* r = ref.find(k);
    const Frames& expect = r ? r->X : mixer.decomposition().motions[k].X;
    if (mode == ReconstructMode::Plain && !r) continue;  // plain changes unedited motions too
    EXPECT_LE(max_diff(mixer.positions(k), expect), 1e-10) << "motion " << k;
  }
}

TEST(Mixer, MatchesSynthesizeAcrossChanges) {
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    auto d = std::make_shared<const Decomposition>(hand_decomposition({20, 16}, domain, 6));
    Mixer mixer(d);
    EditSpec e;
    e.target = 0;
    e.target_frames = {4, 12};
    e.sources = {EditSource{1, {2, 10}, 1.0}};
    e.alpha = 0.3;
    mixer.set_edits({e});
    auto changed = mixer.update();
    ASSERT_EQ(changed.size(), 1u);
    EXPECT_EQ(changed[0].motion, 0);
    EXPECT_EQ(changed[0].begin, domain == Domain::Velocity ? 4 : 4);
    expect_matches(mixer, mixer.edits());

    mixer.set_weights(0, 0.7, std::nullopt, true);
    mixer.update();
    expect_matches(mixer, mixer.edits());

    mixer.set_selection(0, {.mode = SelectionMode::PerFrame, .p = 0.8});
    mixer.update();
    expect_matches(mixer, mixer.edits());
    mixer.set_threshold(0, 0.95);
    mixer.update();
    expect_matches(mixer, mixer.edits());

    mixer.set_target_frames(0, {1, 6});
    mixer.set_source_frames(0, 0, {8, 16});
    mixer.update();
    expect_matches(mixer, mixer.edits());

    mixer.set_mode(0, EditMode::Swap);
    mixer.update();
    expect_matches(mixer, mixer.edits());

    EXPECT_TRUE(mixer.update().empty());  // nothing changed since

    mixer.set_reconstruct_mode(ReconstructMode::Plain);
    expect_matches(mixer, mixer.edits(), ReconstructMode::Plain);
    mixer.set_reconstruct_mode(ReconstructMode::Residual);

    mixer.set_edits({});
    mixer.update();
    EXPECT_EQ(mixer.positions(0), d->motions[0].X);  // back to the input exactly
  }
}

TEST(Mixer, TruncatedResidualIsScaledLikeTheBatchPath) {
  // A truncated model (4 of 12 components): α changes must scale the residual r_j in the Mixer
  // exactly as synthesize() does, and switching to ResidualMode::Kept must match it too.
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    auto d = std::make_shared<const Decomposition>(hand_decomposition({18, 14}, domain, 4));
    Mixer mixer(d, ReconstructMode::Residual, ResidualMode::Scaled);
    const auto expect_matches = [](const Mixer& m, const std::vector<EditSpec>& edits,
                                   ReconstructMode mode = ReconstructMode::Residual,
                                   ResidualMode residual = ResidualMode::Scaled) {
      synth::expect_matches(m, edits, mode, residual);
    };
    EditSpec e;
    e.target_frames = {3, 11};
    e.sources = {EditSource{1, {1, 9}, 1.0}};
    e.alpha = 0.4;
    e.selection = {.mode = SelectionMode::PerFrame, .p = 0.8};
    mixer.set_edits({e});
    mixer.update();
    expect_matches(mixer, mixer.edits());
    const Frames scaled = mixer.positions(0);
    for (double alpha : {0.9, 0.2, 1.0}) {
      mixer.set_weights(0, alpha, std::nullopt, true);
      mixer.update();
      expect_matches(mixer, mixer.edits());
    }
    mixer.set_residual_mode(ResidualMode::Kept);
    expect_matches(mixer, mixer.edits(), ReconstructMode::Residual, ResidualMode::Kept);
    mixer.set_weights(0, 0.4, std::nullopt, true);
    mixer.update();
    expect_matches(mixer, mixer.edits(), ReconstructMode::Residual, ResidualMode::Kept);
    EXPECT_GT((mixer.positions(0) - scaled).cwiseAbs().maxCoeff(), 1e-9);  // r now unscaled
    mixer.set_residual_mode(ResidualMode::Scaled);
    expect_matches(mixer, mixer.edits());
    EXPECT_LE((mixer.positions(0) - scaled).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(mixer.result().residual_scale(d->column(0, 5)), 0.4);
    mixer.set_edits({});
    mixer.update();
    EXPECT_EQ(mixer.positions(0), d->motions[0].X);  // back to the input exactly
  }
}

TEST(Mixer, SymmetricSwapUpdatesBothMotions) {
  auto d = std::make_shared<const Decomposition>(hand_decomposition({10, 10}, Domain::Velocity));
  Mixer mixer(d);
  EditSpec e;
  e.mode = EditMode::Swap;
  e.symmetric = true;
  e.sources = {EditSource{1, {}, 1.0}};
  mixer.set_edits({e});
  EXPECT_EQ(mixer.update().size(), 2u);
  expect_matches(mixer, mixer.edits());
}

TEST(Mixer, InvalidChangeKeepsPreviousState) {
  auto d = std::make_shared<const Decomposition>(hand_decomposition({10, 10}, Domain::Velocity));
  Mixer mixer(d);
  EditSpec e;
  e.sources = {EditSource{1, {}, 1.0}};
  e.alpha = 0.5;
  mixer.set_edits({e});
  mixer.update();
  const Frames before = mixer.positions(0);
  mixer.set_threshold(0, 1.5);
  EXPECT_THROW(mixer.update(), UsageError);
  EXPECT_EQ(mixer.positions(0), before);
  EditSpec bad = e;
  bad.target_frames = {0, 99};
  EXPECT_THROW(mixer.set_edits({bad}), UsageError);
}

}  // namespace
}  // namespace clothmix::synth
