// The viewer's wire formats (protocol.hpp): binary layout and parameter JSON.
#include "clothmix/server/protocol.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace clothmix::server {
namespace {

std::uint32_t u32_at(const std::string& s, std::size_t offset) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[offset + i]);
  return v;
}

float f32_at(const std::string& s, std::size_t offset) {
  const std::uint32_t bits = u32_at(s, offset);
  float f = 0;
  std::memcpy(&f, &bits, 4);
  return f;
}

ViewParams base_params() {
  ViewParams p;
  p.edit.target = 0;
  p.edit.target_frames = {0, 10};
  p.edit.sources = {synth::EditSource{.motion = 1, .frames = {0, 10}}};
  p.edit.alpha = 0.5;
  return p;
}

TEST(EncodeFrames, writes_the_header_and_one_frame_per_row_little_endian) {
  Eigen::MatrixXd X(6, 2);  // 2 vertices, 2 frames
  X.col(0) << 0, 1, 2, 3, 4, 5;
  X.col(1) << 10, 11, 12, 13, 14, 15.25;
  const std::string b = encode_frames(X);
  ASSERT_EQ(b.size(), 16u + 4u * 12u);
  EXPECT_EQ(b.substr(0, 4), "CMXF");
  EXPECT_EQ(u32_at(b, 4), kProtocolVersion);
  EXPECT_EQ(u32_at(b, 8), 2u);   // frames
  EXPECT_EQ(u32_at(b, 12), 6u);  // 3 × vertices
  EXPECT_EQ(f32_at(b, 16 + 4 * 1), 1.0f);
  EXPECT_EQ(f32_at(b, 16 + 4 * 6), 10.0f);  // first value of frame 1
  EXPECT_EQ(f32_at(b, 16 + 4 * 11), 15.25f);
}

TEST(EncodeRows, writes_rows_in_order) {
  Eigen::MatrixXd M(2, 3);
  M << 1, 2, 3, 4, 5, 6;
  const std::string b = encode_rows("CMXC", M);
  EXPECT_EQ(b.substr(0, 4), "CMXC");
  EXPECT_EQ(u32_at(b, 8), 2u);
  EXPECT_EQ(u32_at(b, 12), 3u);
  EXPECT_EQ(f32_at(b, 16 + 4 * 3), 4.0f);
}

TEST(ApplyParams, sets_every_documented_key) {
  const ViewParams p = apply_params_json(
      R"({"mode":"add","alpha":0.25,"beta":0.75,"constraint":false,"p":0.8,
          "selection":"per_interval","measure":"squared","rank_on":"target","split":5,
          "mapping":"loop","target_frames":[2,8],"source_frames":[1,7],"solo":[2,0,2],
          "mute":[]})",
      base_params(), 4);
  EXPECT_EQ(p.edit.mode, synth::EditMode::Add);
  EXPECT_EQ(p.edit.alpha, 0.25);
  EXPECT_EQ(p.edit.beta, 0.75);
  EXPECT_FALSE(p.edit.constrain);
  EXPECT_EQ(p.edit.selection.p, 0.8);
  EXPECT_EQ(p.edit.selection.mode, synth::SelectionMode::PerInterval);
  EXPECT_EQ(p.edit.selection.measure, synth::IntervalMeasure::Squared);
  EXPECT_EQ(p.edit.selection.rank_on, synth::RankOn::Target);
  EXPECT_EQ(p.edit.selection.split, 5);
  EXPECT_EQ(p.edit.mapping, synth::RangeMapping::Loop);
  EXPECT_EQ(p.edit.target_frames.begin, 2);
  EXPECT_EQ(p.edit.target_frames.end, 8);
  EXPECT_EQ(p.edit.sources[0].frames.begin, 1);
  EXPECT_EQ(p.solo, (std::vector<int>{0, 2}));
}

TEST(ApplyParams, with_the_constraint_a_given_alpha_decides_and_beta_is_cleared) {
  ViewParams p = base_params();
  p.edit.constrain = true;
  const ViewParams q = apply_params_json(R"({"alpha":0.2,"beta":0.9})", p, 3);
  EXPECT_EQ(q.edit.alpha, 0.2);
  EXPECT_FALSE(q.edit.beta.has_value());
  const ViewParams r = apply_params_json(R"({"beta":0.4})", p, 3);
  EXPECT_FALSE(r.edit.alpha.has_value());
  EXPECT_EQ(r.edit.beta, 0.4);
}

TEST(ApplyParams, leaves_keys_not_given_as_they_were) {
  const ViewParams p = apply_params_json(R"({"p":0.7})", base_params(), 3);
  EXPECT_EQ(p.edit.alpha, 0.5);
  EXPECT_EQ(p.edit.target_frames.end, 10);
}

TEST(ApplyParams, refuses_bad_values_naming_the_key) {
  const auto expect_bad = [](const std::string& body, const std::string& fragment) {
    try {
      apply_params_json(body, base_params(), 3);
      ADD_FAILURE() << body << " was accepted";
    } catch (const BadRequest& e) {
      EXPECT_EQ(e.status(), 400);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
          << body << " → " << e.what();
    }
  };
  expect_bad("not json", "body is not JSON");
  expect_bad("[1,2]", "expected a JSON object");
  expect_bad(R"({"alpha":"x"})", "alpha: expected a number");
  expect_bad(R"({"alpha":1e999})", "");  // overflow: refused, by the parser or the check
  expect_bad(R"({"p":0})", "p: expected a fraction in (0, 1]");
  expect_bad(R"({"p":1.5})", "p: expected a fraction");
  expect_bad(R"({"mode":"blend"})", "mode:");
  expect_bad(R"({"selection":"components"})", "use solo");
  expect_bad(R"({"selection":3})", "selection: expected a string");
  expect_bad(R"({"measure":"cubic"})", "measure:");
  expect_bad(R"({"constraint":1})", "constraint: expected true or false");
  expect_bad(R"({"target_frames":[5,5]})", "target_frames: expected 0 ≤ begin < end");
  expect_bad(R"({"target_frames":[-1,5]})", "target_frames");
  expect_bad(R"({"target_frames":[1.5,5]})", "target_frames[0]: expected an integer");
  expect_bad(R"({"source_frames":[1]})", "source_frames: expected [begin, end]");
  expect_bad(R"({"solo":[3]})", "solo: component 3 is not in [0, 3)");
  expect_bad(R"({"mute":[-1]})", "mute: component -1");
  expect_bad(R"({"split":-2})", "split");
  expect_bad(R"({"colour":"red"})", "colour: unknown parameter");
}

TEST(EffectiveEdit, solo_and_mute_go_into_the_selection_on_top_of_its_mode) {
  ViewParams p = base_params();
  p.edit.selection.mode = synth::SelectionMode::PerFrame;
  p.solo = {1};
  p.mute = {0, 2};
  const synth::EditSpec e = effective_edit(p, 4);
  EXPECT_EQ(e.selection.mode, synth::SelectionMode::PerFrame);  // the threshold stays
  EXPECT_EQ(e.selection.solo, (std::vector<int>{1}));
  EXPECT_EQ(e.selection.mute, (std::vector<int>{0, 2}));
  p.mute = {4};
  EXPECT_THROW(effective_edit(p, 4), BadRequest);
}

TEST(EffectiveEdit, solo_and_mute_zero_the_rows_of_a_threshold_selection) {
  // Per-frame selection of 4 components over 3 frames; mute 0 and solo {0, 2} leave only
  // component 2 where the threshold chose it.
  Eigen::MatrixXd s(4, 3);
  s << 5, 0.1, 3,   //
      0.1, 4, 0.1,  //
      3, 3, 5,      //
      0.1, 0.1, 0.1;
  synth::SelectionSpec spec;
  spec.mode = synth::SelectionMode::PerFrame;
  spec.p = 0.5;
  const Eigen::MatrixXd plain = synth::select(s, spec);
  spec.mute = {0};
  const Eigen::MatrixXd muted = synth::select(s, spec);
  EXPECT_EQ(muted.row(0).sum(), 0);
  EXPECT_EQ(muted.bottomRows(3), plain.bottomRows(3));
  spec.solo = {0, 2};
  const Eigen::MatrixXd solo = synth::select(s, spec);
  EXPECT_EQ(solo.row(0).sum() + solo.row(1).sum() + solo.row(3).sum(), 0);
  EXPECT_EQ(solo.row(2), plain.row(2));
  EXPECT_GT(plain.row(2).sum(), 0);
}

TEST(EditIndex, reads_the_chosen_edit_and_refuses_others) {
  EXPECT_EQ(edit_index_json(R"({"alpha":0.2})", 2), std::nullopt);
  EXPECT_EQ(edit_index_json(R"({"edit":1,"alpha":0.2})", 2), std::optional<std::size_t>(1));
  EXPECT_THROW(edit_index_json(R"({"edit":2})", 2), BadRequest);
  EXPECT_THROW(edit_index_json(R"({"edit":-1})", 2), BadRequest);
  EXPECT_THROW(edit_index_json(R"({"edit":"0"})", 2), BadRequest);
  EXPECT_THROW(edit_index_json("[]", 2), BadRequest);
}

TEST(ApplyParams, sets_the_range_of_every_source) {
  ViewParams two = base_params();
  two.edit.sources.push_back(synth::EditSource{.motion = 2, .frames = {0, 10}});
  const ViewParams p = apply_params_json(R"({"sources_frames":[[1,5],[3,9]]})", two, 3);
  EXPECT_EQ(p.edit.sources[0].frames.begin, 1);
  EXPECT_EQ(p.edit.sources[1].frames.end, 9);
  EXPECT_THROW(apply_params_json(R"({"sources_frames":[[1,5]]})", two, 3), BadRequest);
  EXPECT_THROW(apply_params_json(R"({"sources_frames":[[1,5],[9,3]]})", two, 3), BadRequest);
}

TEST(ParamsJson, round_trips_through_apply_params_json) {
  ViewParams p = base_params();
  p.edit.mode = synth::EditMode::Weighted;
  p.edit.constrain = false;
  p.edit.beta = 0.3;
  p.edit.selection.mode = synth::SelectionMode::PerFrame;
  p.edit.selection.p = 0.85;
  p.mute = {1};
  p.solo = {2};
  const ViewParams q = apply_params_json(params_to_json(p), base_params(), 3);
  EXPECT_EQ(params_to_json(q), params_to_json(p));
}

}  // namespace
}  // namespace clothmix::server
