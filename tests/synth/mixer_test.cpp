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

TEST(Mixer, EveryRouteOfAnUpdateMatchesTheBatchPath) {
  // An update adds a change that is the same on every component of a source column through the
  // data (x_c − mean − r_c is A s_c), the most frequent change of a column plus a product on the
  // other components, or the plain product A · Δ (Mixer::update). Each route must give the batch
  // result: truncated (30 of 75 components), every residual mode, both domains, several sources,
  // resampling and composed edits.
  const mesh::TriMesh mesh = mesh::make_grid({.nx = 5, .ny = 5, .width = 1.0, .height = 1.0});
  for (Domain domain : {Domain::Velocity, Domain::Position}) {
    std::vector<mesh::Motion> motions{testing::random_motion(mesh, 40, 3, "a"),
                                      testing::random_motion(mesh, 32, 4, "b"),
                                      testing::random_motion(mesh, 36, 5, "c")};
    const Eigen::MatrixXd x = concatenate(motions, domain);
    const Index a = 30;
    auto d = std::make_shared<const Decomposition>(
        make_decomposition(std::move(motions), domain, testing::hand_model(x, a, 9)));
    for (ResidualMode residual : {ResidualMode::Follow, ResidualMode::Scaled, ResidualMode::Kept}) {
      SCOPED_TRACE(to_string(residual));
      Mixer mixer(d, ReconstructMode::Residual, residual);
      const auto check = [&] {
        mixer.update();
        expect_matches(mixer, mixer.edits(), ReconstructMode::Residual, residual);
      };
      EditSpec e;
      e.target_frames = {5, 25};
      e.sources = {EditSource{1, {2, 22}, 1.0}};
      e.alpha = 0.3;
      mixer.set_edits({e});
      check();
      mixer.set_weights(0, 0.6, std::nullopt, true);
      check();
      // Every component selected: the change is α' − α on the target's and β' − β on the
      // source's components alike, so no product at all.
      EXPECT_EQ(mixer.last_cost().product_components, 0);
      EXPECT_GT(mixer.last_cost().column_reads, 0);
      mixer.set_selection(0, {.mode = SelectionMode::PerInterval, .p = 0.7});
      check();
      mixer.set_threshold(0, 0.95);
      check();
      // Only the components whose δκ differs from the most frequent change (Δβ on those selected
      // at both thresholds) or a part of them go through the product.
      EXPECT_GT(mixer.last_cost().product_components, 0);
      EXPECT_LT(mixer.last_cost().product_components, a);
      mixer.set_selection(0, {.mode = SelectionMode::PerFrame, .p = 0.8});
      check();
      mixer.set_threshold(0, 0.9);
      check();
      EditSpec f = e;
      f.target_frames = {10, 34};
      f.sources = {EditSource{1, {0, 13}, 1.0}, EditSource{2, {4, 30}, 2.0}};
      f.mapping = RangeMapping::Resample;
      EditSpec g = e;
      g.mode = EditMode::Add;
      g.alpha.reset();
      g.beta = 0.5;
      g.constrain = false;
      mixer.set_edits({f, g});
      check();
      mixer.set_weights(0, 0.8, std::nullopt, true);
      check();
      mixer.set_mode(1, EditMode::Swap);
      check();
      mixer.set_edits({});
      mixer.update();
      EXPECT_EQ(mixer.positions(0), d->motions[0].X);  // back to the input exactly
    }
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
