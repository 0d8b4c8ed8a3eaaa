// The mixing session behind `clothmix view` on two tiny motions: loading, re-synthesis on every
// parameter change, bad parameters refused without changing the result, binary views, and "save"
// writing a recipe that `clothmix blend`'s code (app::run_recipe) turns into the shown positions.
#include "clothmix/server/session.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "clothmix/io/motion_io.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/synth/generate.hpp"
#include "server_test_util.hpp"

namespace clothmix::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Two 5 × 5-vertex motions of 40 frames: a travelling wave and a sway (fixed parameters).
std::vector<mesh::Motion> tiny_motions() {
  const mesh::TriMesh grid = mesh::make_grid(
      {.nx = 5, .ny = 5, .width = 1.0, .height = 1.0, .plane = mesh::GridPlane::XY});
  synth::GenerateOptions wave{.kind = synth::GeneratorKind::Wave,
                              .amplitude = 0.1,
                              .period = 0.8,
                              .frames = 40,
                              .fps = 24,
                              .name = "wave"};
  synth::GenerateOptions sway{.kind = synth::GeneratorKind::Sway,
                              .amplitude = 0.3,
                              .period = 1.3,
                              .frames = 40,
                              .fps = 24,
                              .name = "sway"};
  return {synth::generate(grid, wave), synth::generate(grid, sway)};
}

class SessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    synth::EditSpec edit;
    edit.target = 0;
    edit.target_frames = {10, 30};
    edit.sources = {synth::EditSource{.motion = 1, .frames = {10, 30}}};
    edit.mode = synth::EditMode::Weighted;
    edit.alpha = 0.5;
    edit.constrain = true;
    open(tiny_motions(), {edit});
  }

  // Writes `motions` as caches, makes the recipe of `edits` on them and starts a session.
  void open(const std::vector<mesh::Motion>& motions, std::vector<synth::EditSpec> edits) {
    dir_ = test::TempDir("session");
    recipe_.file = (dir_.path() / "view.toml").string();
    recipe_.base_dir = dir_.path().string();
    for (const auto& m : motions) {
      const fs::path cache = dir_.path() / (m.name + ".pc2");
      io::write_motion(cache.string(), m);
      app::MotionSpec spec;
      spec.name = m.name;
      spec.kind = app::MotionSpec::Kind::Cache;
      spec.cache = cache.string();
      spec.written_cache = cache.filename().string();
      spec.fps = m.fps;
      recipe_.motions.push_back(spec);
    }
    recipe_.decompose.ica.components = 4;
    recipe_.decompose.ica.seed = 7;
    recipe_.edits = std::move(edits);
    test::write_file(recipe_.file, "# stands for the recipe being viewed\n");
    session_ = std::make_unique<Session>(recipe_);
    session_->start();
    ASSERT_TRUE(session_->wait_ready()) << session_->get("state").body;
  }

  json state() { return json::parse(session_->get("state").body); }
  ApiResponse params(const std::string& body) { return session_->post("params", body); }

  test::TempDir dir_;
  app::Recipe recipe_;
  std::unique_ptr<Session> session_;
};

TEST_F(SessionTest, state_lists_motions_ranges_components_and_the_result) {
  const json s = state();
  EXPECT_EQ(s["status"], "ready");
  ASSERT_EQ(s["motions"].size(), 2u);
  EXPECT_EQ(s["motions"][1]["name"], "sway");
  EXPECT_EQ(s["motions"][1]["offset"], 40);
  EXPECT_EQ(s["roles"]["target"], 0);
  EXPECT_EQ(s["roles"]["source"], 1);
  EXPECT_EQ(s["params"]["target_frames"], json::array({10, 30}));
  EXPECT_EQ(s["params"]["alpha"], 0.5);
  EXPECT_EQ(s["components"].size(), 4u);
  EXPECT_DOUBLE_EQ(s["weights"]["beta"].get<double>(), 0.5);  // α + β = 1 with selection all
  EXPECT_EQ(s["result"]["version"], 1);
  EXPECT_EQ(s["result"]["frames"], 40);
  for (const auto& c : s["components"]) EXPECT_EQ(c["selected"], 1.0);
}

TEST_F(SessionTest, changing_alpha_resynthesises_the_result) {
  const Frames before = session_->result_positions();
  const ApiResponse r = params(R"({"alpha":0.1})");
  ASSERT_EQ(r.status, 200) << r.body;
  const json s = json::parse(r.body);
  EXPECT_EQ(s["result"]["version"], 2);
  EXPECT_NEAR(s["weights"]["beta"].get<double>(), 0.9, 1e-12);
  const Frames after = session_->result_positions();
  EXPECT_GT((after - before).cwiseAbs().maxCoeff(), 1e-6);
  // Frames before the edited range are untouched (velocity domain, METHOD.md §4.1).
  EXPECT_EQ((after.leftCols(10) - before.leftCols(10)).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(SessionTest, alpha_one_beta_zero_reproduces_the_target) {
  ASSERT_EQ(params(R"({"constraint":false,"alpha":1,"beta":0})").status, 200);
  const Frames X = session_->result_positions();
  const auto motions = tiny_motions();  // a temporary: keep it alive while comparing
  const Frames& target = motions[0].X;
  EXPECT_LT((X - target).cwiseAbs().maxCoeff(), 1e-5);  // cache float32 rounding
}

TEST_F(SessionTest, bad_parameters_are_refused_and_the_result_stays) {
  const Frames before = session_->result_positions();
  EXPECT_THROW(params(R"({"alpha":"high"})"), BadRequest);
  EXPECT_THROW(params(R"({"target_frames":[30,400]})"), Error);  // past the motion's end
  EXPECT_THROW(params(R"({"solo":[9]})"), BadRequest);
  EXPECT_THROW(params("{"), BadRequest);
  EXPECT_EQ(state()["result"]["version"], 1);
  EXPECT_EQ(state()["params"]["target_frames"], json::array({10, 30}));
  EXPECT_EQ((session_->result_positions() - before).cwiseAbs().maxCoeff(), 0.0);
  // And it still works afterwards.
  EXPECT_EQ(params(R"({"alpha":0.3})").status, 200);
}

TEST_F(SessionTest, solo_mixes_only_that_component) {
  const ApiResponse r = params(R"({"solo":[1]})");
  ASSERT_EQ(r.status, 200) << r.body;
  const json s = json::parse(r.body);
  EXPECT_EQ(s["components"][0]["selected"], 0.0);
  EXPECT_EQ(s["components"][1]["selected"], 1.0);
  EXPECT_EQ(s["params"]["solo"], json::array({1}));
  EXPECT_EQ(s["params"]["selection"], "all");
}

TEST_F(SessionTest, mute_and_solo_work_on_top_of_a_threshold_selection) {
  const json plain = json::parse(params(R"({"selection":"per_frame","p":0.6})").body);
  const Frames unmuted = session_->result_positions();
  // The component the threshold selects most often.
  int top = 0;
  for (int i = 0; i < 4; ++i) {
    if (plain["components"][i]["selected"] > plain["components"][top]["selected"]) top = i;
  }
  ASSERT_GT(plain["components"][top]["selected"].get<double>(), 0.0);
  const std::string mute = "{\"mute\":[" + std::to_string(top) + "]}";
  const json muted = json::parse(params(mute).body);
  EXPECT_EQ(muted["params"]["selection"], "per_frame");
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(muted["components"][i]["selected"],
              i == top ? json(0.0) : plain["components"][i]["selected"])
        << i;
  }
  EXPECT_GT((session_->result_positions() - unmuted).cwiseAbs().maxCoeff(), 1e-6);
  // Solo the same component (mute cleared): it alone is mixed, where the threshold chose it.
  const std::string solo = "{\"mute\":[],\"solo\":[" + std::to_string(top) + "]}";
  const json soloed = json::parse(params(solo).body);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(soloed["components"][i]["selected"],
              i == top ? plain["components"][i]["selected"] : json(0.0))
        << i;
  }
  // Neither: back to the plain threshold result, bit for bit.
  ASSERT_EQ(params(R"({"solo":[]})").status, 200);
  EXPECT_EQ((session_->result_positions() - unmuted).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(SessionTest, per_frame_selection_reports_the_fraction_of_frames_selected) {
  const json s = json::parse(params(R"({"selection":"per_frame","p":0.6})").body);
  double total = 0;
  for (const auto& c : s["components"]) {
    const double f = c["selected"].get<double>();
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
    total += f;
  }
  EXPECT_GT(total, 0.0);
  EXPECT_LT(total, 4.0);
}

TEST_F(SessionTest, binary_views_have_the_documented_sizes) {
  const auto frames = session_->get("frames/result");
  EXPECT_EQ(frames.content_type, "application/octet-stream");
  EXPECT_EQ(frames.body.size(), 16u + 4u * 40u * 75u);
  EXPECT_EQ(frames.body.substr(0, 4), "CMXF");
  EXPECT_EQ(session_->get("frames/target").body.size(), frames.body.size());
  EXPECT_EQ(session_->get("frames/source").body.size(), frames.body.size());
  EXPECT_EQ(session_->get("strain/result").body.size(), 16u + 4u * 40u * 25u);
  EXPECT_EQ(session_->get("signals").body.size(), 16u + 4u * 4u * 80u);
  const json mesh = json::parse(session_->get("mesh").body);
  EXPECT_EQ(mesh["vertices"], 25);
  EXPECT_EQ(mesh["triangles"].size(), 3u * 32u);
  EXPECT_THROW(session_->get("frames/other"), BadRequest);
  EXPECT_THROW(session_->get("nothing"), BadRequest);
}

TEST_F(SessionTest, saved_recipe_reproduces_the_shown_result_through_run_recipe) {
  ASSERT_EQ(params(R"({"alpha":0.2,"selection":"per_interval","p":0.8})").status, 200);
  const Frames shown = session_->result_positions();
  const ApiResponse r = session_->post("save", R"({"name":"mine"})");
  ASSERT_EQ(r.status, 200) << r.body;
  const json saved = json::parse(r.body);
  EXPECT_EQ(saved["max_difference_to_shown"], 0.0);
  const fs::path recipe = dir_.path() / "mine.toml";
  ASSERT_TRUE(fs::exists(recipe));
  ASSERT_TRUE(fs::exists(dir_.path() / "mine.pc2"));
  app::RunOptions run;
  run.write_outputs = false;
  const app::RecipeResult blended = app::run_recipe(app::load_recipe(recipe.string()), run);
  const mesh::Motion* result = blended.synthesis.find(0);
  ASSERT_NE(result, nullptr);
  EXPECT_EQ((result->X - shown).cwiseAbs().maxCoeff(), 0.0);
  // The cache holds the same positions in float32.
  const mesh::Motion cache = io::read_motion((dir_.path() / "mine.pc2").string());
  EXPECT_LT((cache.X - shown).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(SessionTest, save_refuses_unsafe_names_existing_files_and_the_viewed_recipe) {
  for (const char* body :
       {R"({"name":"../evil"})", R"({"name":"/tmp/x"})", R"({"name":""})", R"({"name":"a\\b"})",
        R"({"name":7})", R"({})", "nope", R"({"name":"ok","extra":1})"}) {
    EXPECT_THROW(session_->post("save", body), BadRequest) << body;
  }
  EXPECT_FALSE(fs::exists(dir_.path().parent_path() / "evil.toml"));
  try {
    session_->post("save", R"({"name":"view","overwrite":true})");
    ADD_FAILURE() << "saving over the viewed recipe was accepted";
  } catch (const BadRequest& e) {
    EXPECT_EQ(e.status(), 409);
  }
  ASSERT_EQ(session_->post("save", R"({"name":"again"})").status, 200);
  EXPECT_THROW(session_->post("save", R"({"name":"again"})"), BadRequest);
  EXPECT_EQ(session_->post("save", R"({"name":"again","overwrite":true})").status, 200);
}

// Three motions and two edits of the first, the second edit with two sources.
class MultiEditSessionTest : public SessionTest {
 protected:
  void SetUp() override {
    auto motions = tiny_motions();
    const mesh::TriMesh grid = mesh::make_grid(
        {.nx = 5, .ny = 5, .width = 1.0, .height = 1.0, .plane = mesh::GridPlane::XY});
    motions.push_back(synth::generate(grid, {.kind = synth::GeneratorKind::Twist,
                                             .amplitude = 0.4,
                                             .period = 1.1,
                                             .frames = 40,
                                             .fps = 24,
                                             .name = "twist"}));
    synth::EditSpec first;
    first.target = 0;
    first.target_frames = {10, 30};
    first.sources = {synth::EditSource{.motion = 1, .frames = {10, 30}}};
    first.alpha = 0.5;
    synth::EditSpec second;
    second.target = 0;
    second.target_frames = {0, 12};
    second.sources = {synth::EditSource{.motion = 1, .frames = {0, 12}},
                      synth::EditSource{.motion = 2, .frames = {5, 17}, .weight = 2}};
    second.alpha = 0.7;
    second.selection.mode = synth::SelectionMode::PerFrame;
    second.selection.p = 0.8;
    open(motions, {first, second});
  }
};

TEST_F(MultiEditSessionTest, state_lists_every_edit_and_its_sources) {
  const json s = state();
  EXPECT_EQ(s["edit_count"], 2);
  EXPECT_EQ(s["edit"], 0);
  ASSERT_EQ(s["edits"].size(), 2u);
  EXPECT_EQ(s["edits"][1]["sources"], json::array({1, 2}));
  EXPECT_EQ(s["edits"][1]["params"]["sources_frames"], json::array({{0, 12}, {5, 17}}));
  EXPECT_EQ(s["edits"][1]["params"]["selection"], "per_frame");
  EXPECT_EQ(s["params"], s["edits"][0]["params"]);
}

TEST_F(MultiEditSessionTest, changes_go_to_the_chosen_edit_only) {
  const json s = json::parse(params(R"({"edit":1,"alpha":0.3,"mute":[0]})").body);
  EXPECT_EQ(s["edit"], 1);
  EXPECT_EQ(s["params"]["alpha"], 0.3);
  EXPECT_EQ(s["params"]["mute"], json::array({0}));
  EXPECT_EQ(s["roles"]["sources"], json::array({1, 2}));
  EXPECT_EQ(s["edits"][0]["params"]["alpha"], 0.5);
  EXPECT_EQ(s["edits"][0]["params"]["mute"], json::array());
  EXPECT_EQ(s["components"][0]["selected"], 0.0);
  // Without "edit" the chosen edit stays chosen.
  const json t = json::parse(params(R"({"sources_frames":[[1,13],[20,32]]})").body);
  EXPECT_EQ(t["edit"], 1);
  EXPECT_EQ(t["params"]["source_frames"], json::array({1, 13}));
  EXPECT_EQ(t["edits"][1]["params"]["sources_frames"], json::array({{1, 13}, {20, 32}}));
  EXPECT_EQ(session_->get("frames/source/1").body.size(), 16u + 4u * 40u * 75u);
  EXPECT_THROW(session_->get("frames/source/2"), BadRequest);
  EXPECT_THROW(params(R"({"edit":2})"), BadRequest);
  EXPECT_THROW(params(R"({"edit":0,"sources_frames":[[1,5],[1,5]]})"), BadRequest);
  EXPECT_EQ(state()["edit"], 1);  // a refused change chooses nothing
}

TEST_F(MultiEditSessionTest, saved_recipe_holds_every_edit_and_reproduces_the_result) {
  ASSERT_EQ(params(R"({"edit":0,"alpha":0.2,"solo":[1,2]})").status, 200);
  ASSERT_EQ(params(R"({"edit":1,"p":0.7,"mute":[3],"sources_frames":[[2,14],[10,22]]})").status,
            200);
  const Frames shown = session_->result_positions();
  const ApiResponse r = session_->post("save", R"({"name":"both"})");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(json::parse(r.body)["max_difference_to_shown"], 0.0);
  const app::Recipe reread = app::load_recipe((dir_.path() / "both.toml").string());
  ASSERT_EQ(reread.edits.size(), 2u);
  EXPECT_EQ(reread.edits[0].selection.solo, (std::vector<int>{1, 2}));
  EXPECT_EQ(reread.edits[1].selection.mute, (std::vector<int>{3}));
  EXPECT_EQ(reread.edits[1].selection.mode, synth::SelectionMode::PerFrame);
  ASSERT_EQ(reread.edits[1].sources.size(), 2u);
  EXPECT_EQ(reread.edits[1].sources[1].frames.begin, 10);
  EXPECT_EQ(reread.edits[1].sources[1].frames.end, 22);
  EXPECT_EQ(reread.edits[1].sources[1].weight, 2.0);
  EXPECT_EQ(reread.edits[1].selection.p, 0.7);
  app::RunOptions run;
  run.write_outputs = false;
  const app::RecipeResult blended = app::run_recipe(reread, run);
  const mesh::Motion* result = blended.synthesis.find(0);
  ASSERT_NE(result, nullptr);
  EXPECT_EQ((result->X - shown).cwiseAbs().maxCoeff(), 0.0);
}

// A symmetric swap edits both motions: Save writes a cache for each, and `clothmix blend` of the
// saved recipe gives both back.
class SymmetricSwapSessionTest : public SessionTest {
 protected:
  void SetUp() override {
    synth::EditSpec swap;
    swap.target = 0;
    swap.target_frames = {5, 25};
    swap.sources = {synth::EditSource{.motion = 1, .frames = {12, 32}}};
    swap.mode = synth::EditMode::Swap;
    swap.symmetric = true;
    open(tiny_motions(), {swap});
  }
};

TEST_F(SymmetricSwapSessionTest, save_writes_every_edited_motion) {
  const Frames shown = session_->result_positions();
  const ApiResponse r = session_->post("save", R"({"name":"pair"})");
  ASSERT_EQ(r.status, 200) << r.body;
  const json saved = json::parse(r.body);
  EXPECT_EQ(saved["max_difference_to_shown"], 0.0);
  ASSERT_EQ(saved["caches"].size(), 2u);
  EXPECT_EQ(saved["caches"][0]["motion"], "wave");
  EXPECT_EQ(saved["caches"][1]["motion"], "sway");
  EXPECT_EQ(fs::path(saved["cache"].get<std::string>()).filename(), "pair.pc2");
  EXPECT_EQ(fs::path(saved["caches"][1]["cache"].get<std::string>()).filename(), "pair.sway.pc2");

  const app::Recipe reread = app::load_recipe((dir_.path() / "pair.toml").string());
  ASSERT_EQ(reread.outputs.size(), 2u);
  app::RunOptions run;
  run.write_outputs = false;
  const app::RecipeResult blended = app::run_recipe(reread, run);
  for (int m : {0, 1}) {
    const mesh::Motion* result = blended.synthesis.find(m);
    ASSERT_NE(result, nullptr) << m;
    const mesh::Motion cache = io::read_motion(saved["caches"][m]["cache"].get<std::string>());
    EXPECT_LT((cache.X - result->X).cwiseAbs().maxCoeff(), 1e-6) << m;
  }
  EXPECT_EQ((blended.synthesis.find(0)->X - shown).cwiseAbs().maxCoeff(), 0.0);
  // The mirror's cache differs from the unedited sway: the swap wrote into it.
  EXPECT_GT((blended.synthesis.find(1)->X - tiny_motions()[1].X).cwiseAbs().maxCoeff(), 1e-3);
  // A second save under the same name is refused for any of the files.
  fs::remove(dir_.path() / "pair.toml");
  fs::remove(dir_.path() / "pair.pc2");
  EXPECT_THROW(session_->post("save", R"({"name":"pair"})"), BadRequest);
  EXPECT_FALSE(fs::exists(dir_.path() / "pair.toml"));
}

TEST(SessionLoading, a_missing_cache_ends_in_an_error_state_with_the_message) {
  test::TempDir dir("session_missing");
  app::Recipe recipe;
  recipe.file = (dir.path() / "r.toml").string();
  recipe.base_dir = dir.path().string();
  for (const char* name : {"a", "b"}) {
    app::MotionSpec spec;
    spec.name = name;
    spec.cache = (dir.path() / (std::string(name) + ".pc2")).string();
    spec.written_cache = std::string(name) + ".pc2";
    recipe.motions.push_back(spec);
  }
  synth::EditSpec edit;
  edit.sources = {synth::EditSource{.motion = 1}};
  recipe.edits = {edit};
  Session session(recipe);
  session.start();
  EXPECT_FALSE(session.wait_ready());
  const json s = json::parse(session.get("state").body);
  EXPECT_EQ(s["status"], "error");
  EXPECT_NE(s["error"].get<std::string>().find("a.pc2"), std::string::npos) << s.dump();
  EXPECT_THROW(session.post("params", R"({"alpha":1})"), BadRequest);
}

TEST(SessionLoading, a_recipe_without_edits_is_refused) {
  app::Recipe recipe;
  EXPECT_THROW(Session{recipe}, InputError);
}

}  // namespace
}  // namespace clothmix::server
