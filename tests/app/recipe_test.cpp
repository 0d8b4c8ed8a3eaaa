// Mixing recipes: parsing, errors naming file and key with no output left, save → load, and
// running the edits on a prebuilt decomposition.
#include "clothmix/app/recipe.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/mesh/grid.hpp"
#include "clothmix/synth/generate.hpp"

namespace clothmix::app {
namespace {

namespace fs = std::filesystem;

class RecipeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("clothmix_recipe_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const mesh::TriMesh flag = mesh::make_grid({.nx = 5,
                                                .ny = 4,
                                                .width = 1.0,
                                                .height = 0.6,
                                                .plane = mesh::GridPlane::XY,
                                                .origin = Vec3(0, 1, 0)});
    mesh::Motion sway = synth::generate(
        flag, {.kind = synth::GeneratorKind::Sway, .amplitude = 0.3, .period = 1.1, .frames = 30});
    io::write_motion((dir_ / "sway.pc2").string(), sway);
    const mesh::TriMesh other = mesh::make_grid({.nx = 4, .ny = 4});
    io::write_motion((dir_ / "other.pc2").string(),
                     synth::generate(other, {.kind = synth::GeneratorKind::Wave, .frames = 30}));
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  static std::string recipe(const std::string& edit_extra, const std::string& top_extra = "",
                            const std::string& second =
                                "generate = { kind = \"wave\", "
                                "amplitude = 0.2, period = 0.7 }") {
    return top_extra + R"(
[[motions]]
name = "sim"
cache = "sway.pc2"

[[motions]]
name = "art"
)" + second +
           R"(

[decompose]
seed = 3

[[edits]]
target = "sim"
source = "art"
)" + edit_extra +
           "\n";
  }

  /// Expects `fn` to throw InputError whose message names the recipe file and `key`.
  template <class F>
  void expect_input_error(F fn, const std::string& key) {
    try {
      fn();
      FAIL() << "expected InputError naming " << key;
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("recipe.toml"), std::string::npos) << msg;
      EXPECT_NE(msg.find(key), std::string::npos) << msg;
    }
  }

  fs::path dir_;
};

TEST_F(RecipeTest, ParsesEditsAndGenerators) {
  const Recipe r = load_recipe(write("recipe.toml", recipe(R"(target_frames = [5, 25]
source_frames = [0, 20]
mode = "thresholded"
alpha = 0.4
selection = "per_interval"
p = 0.8
measure = "squared"
split = 10)")));
  ASSERT_EQ(r.motions.size(), 2u);
  EXPECT_EQ(r.motions[0].kind, MotionSpec::Kind::Cache);
  EXPECT_EQ(r.motions[1].kind, MotionSpec::Kind::Generator);
  EXPECT_EQ(r.motions[1].mesh_of, "sim");
  ASSERT_EQ(r.edits.size(), 1u);
  const synth::EditSpec& e = r.edits[0];
  EXPECT_EQ(e.target, 0);
  EXPECT_EQ(e.sources[0].motion, 1);
  EXPECT_EQ(e.target_frames.begin, 5);
  EXPECT_EQ(e.sources[0].frames.end, 20);
  EXPECT_EQ(e.mode, synth::EditMode::Weighted);
  EXPECT_EQ(e.selection.mode, synth::SelectionMode::PerInterval);
  EXPECT_EQ(e.selection.measure, synth::IntervalMeasure::Squared);
  EXPECT_EQ(e.selection.split, 10);
  EXPECT_EQ(*e.alpha, 0.4);
  EXPECT_EQ(r.decompose.ica.seed, 3u);
}

TEST_F(RecipeTest, UnknownKeyIsNamed) {
  const std::string path = write("recipe.toml", recipe("alhpa = 0.3"));
  expect_input_error([&] { load_recipe(path); }, "edits[0].alhpa");
  const std::string top = write("recipe.toml", recipe("", "colour = \"red\"\n"));
  expect_input_error([&] { load_recipe(top); }, "colour");
}

TEST_F(RecipeTest, UnknownMotionAndBadValuesAreNamed) {
  expect_input_error([&] { load_recipe(write("recipe.toml", recipe("mode = \"blend\""))); },
                     "edits[0].mode");
  const std::string bad_target =
      write("recipe.toml",
            recipe("").replace(recipe("").find("target = \"sim\""), 14, "target = \"nope\""));
  expect_input_error([&] { load_recipe(bad_target); }, "edits[0].target");
  expect_input_error([&] { load_recipe(write("recipe.toml", recipe("p = 1.5"))); }, "edits[0].p");
  expect_input_error([&] { load_recipe(write("recipe.toml", recipe("alpha = 0.5\nbeta = 0.9"))); },
                     "edits[0].beta");
}

TEST_F(RecipeTest, OutOfRangeFrameFailsAndLeavesNoOutput) {
  const Recipe r = load_recipe(write("recipe.toml", recipe("target_frames = [0, 31]")));
  const std::string out = (dir_ / "out.pc2").string();
  expect_input_error([&] { run_recipe(r, {.output = out}); }, "edits[0].target_frames");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir_ / "out.obj"));
}

TEST_F(RecipeTest, MismatchedMeshesFailNamingTheMotion) {
  const Recipe r = load_recipe(write("recipe.toml", recipe("", "", "cache = \"other.pc2\"")));
  const std::string out = (dir_ / "out.pc2").string();
  expect_input_error([&] { run_recipe(r, {.output = out}); }, "motions[1] (art)");
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(RecipeTest, RunWritesOutputAndDebug) {
  const Recipe r = load_recipe(write("recipe.toml", recipe("alpha = 0.5\nselection = "
                                                           "\"per_frame\"\np = 0.9")));
  const std::string out = (dir_ / "mixed.pc2").string();
  const std::string debug = (dir_ / "debug").string();
  const RecipeResult result = run_recipe(r, {.output = out, .debug_dir = debug});
  EXPECT_TRUE(fs::exists(out));
  EXPECT_TRUE(fs::exists(fs::path(debug) / "edited_sources.npy"));
  EXPECT_TRUE(fs::exists(fs::path(debug) / "selection.npy"));
  EXPECT_TRUE(fs::exists(fs::path(debug) / "plans.json"));
  ASSERT_EQ(result.measures.size(), 1u);
  EXPECT_EQ(result.measures[0].rms_to_inputs_mm.size(), 2u);
  EXPECT_GT(result.measures[0].rms_to_inputs_mm[0], 0);
  const mesh::Motion back = io::read_motion(out);
  EXPECT_EQ(back.frame_count(), 30);
}

TEST_F(RecipeTest, SavedRecipeReproducesResult) {
  const Recipe r = load_recipe(write("recipe.toml", recipe(R"(target_frames = [3, 27]
alpha = 0.25
selection = "per_frame"
p = 0.7
mapping = "resample"
source_frames = [0, 12])")));
  const RecipeResult first = run_recipe(r, {.write_outputs = false});
  fs::create_directories(dir_ / "saved");
  const std::string saved = (dir_ / "saved" / "again.toml").string();
  save_recipe(r, saved);
  const Recipe again = load_recipe(saved);
  EXPECT_EQ(again.motions[0].cache, r.motions[0].cache);
  const RecipeResult second = run_recipe(again, {.write_outputs = false});
  ASSERT_EQ(second.synthesis.motions.size(), 1u);
  EXPECT_EQ(second.synthesis.edited_sources, first.synthesis.edited_sources);
  EXPECT_EQ(second.synthesis.motions[0].X, first.synthesis.motions[0].X);
}

TEST_F(RecipeTest, RunEditsOnPrebuiltDecomposition) {
  const Recipe r = load_recipe(write("recipe.toml", recipe("alpha = 0.6")));
  const RecipeResult full = run_recipe(r, {.write_outputs = false});
  Recipe changed = r;
  changed.edits[0].alpha = 0.6;
  const synth::SynthesisResult again = run_edits(changed, *full.decomposition);
  EXPECT_EQ(again.motions[0].X, full.synthesis.motions[0].X);
  changed.edits[0].target_frames = {0, 40};
  expect_input_error([&] { run_edits(changed, *full.decomposition); }, "edits[0].target_frames");
}

TEST_F(RecipeTest, MotionCacheIsReused) {
  const Recipe r = load_recipe(write("recipe.toml", recipe("alpha = 0.5")));
  MotionCache cache;
  run_recipe(r, {.cache = &cache, .write_outputs = false});
  EXPECT_EQ(cache.size(), 2u);
  run_recipe(r, {.cache = &cache, .write_outputs = false});
  EXPECT_EQ(cache.size(), 2u);
}

TEST_F(RecipeTest, DecompositionCacheDecomposesOnce) {
  const Recipe a = load_recipe(write("recipe.toml", recipe("alpha = 0.5")));
  const Recipe b = load_recipe(write("recipe.toml", recipe("alpha = 0.8\nconstrain = false")));
  const Recipe c = load_recipe(write("recipe.toml", recipe("alpha = 0.5", "",
                                                           "generate = { "
                                                           "kind = \"wave\", amplitude = 0.1 }")));
  MotionCache motions;
  DecompositionCache cache;
  const RunOptions options{.cache = &motions, .decompositions = &cache, .write_outputs = false};
  const RecipeResult ra = run_recipe(a, options);
  const RecipeResult rb = run_recipe(b, options);
  EXPECT_EQ(cache.size(), 1u);
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(ra.decomposition.get(), rb.decomposition.get());
  // The cached decomposition gives what a fresh one gives.
  const RecipeResult fresh = run_recipe(b, {.write_outputs = false});
  EXPECT_EQ(fresh.synthesis.motions[0].X, rb.synthesis.motions[0].X);
  // Other motions (or options) decompose anew.
  const RecipeResult rc = run_recipe(c, options);
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_NE(rc.decomposition.get(), ra.decomposition.get());
  Recipe seeded = a;
  seeded.decompose.ica.seed = 9;
  run_recipe(seeded, options);
  EXPECT_EQ(cache.size(), 3u);
}

TEST_F(RecipeTest, SceneSkipDropsTheWarmUp) {
  write("tiny.toml", R"(
name = "tiny"
fps = 24
frames = 8
[cloth]
grid = { width = 1.0, height = 0.6, resolution = 5, plane = "XY", origin = [0.0, 1.0, 0.0] }
[[pin]]
side = "left"
)");
  const auto scene_recipe = [&](const std::string& extra) {
    return load_recipe(write("recipe.toml", "[[motions]]\nname = \"sim\"\nscene = \"tiny.toml\"\n" +
                                                extra +
                                                "\n[[motions]]\nname = \"art\"\ngenerate = "
                                                "{ kind = \"sway\" }\n[[edits]]\ntarget = "
                                                "\"sim\"\nsource = \"art\"\n"));
  };
  const auto full = resolve_motions(scene_recipe("frames = 11"));
  const auto skipped = resolve_motions(scene_recipe("skip = 3"));
  ASSERT_EQ(full[0].frame_count(), 11);
  ASSERT_EQ(skipped[0].frame_count(), 8);
  EXPECT_EQ(skipped[0].start_frame, full[0].start_frame + 3);
  EXPECT_LE((skipped[0].X - full[0].X.rightCols(8)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(skipped[0].mesh.V, full[0].mesh.V);  // the rest pose stays the scene's
  EXPECT_EQ(skipped[1].frame_count(), 8);        // generated on it: its length
  const Recipe r = scene_recipe("skip = 3");
  EXPECT_NE(format_recipe(r, dir_.string()).find("skip = 3"), std::string::npos);
  expect_input_error([&] { scene_recipe("skip = -1"); }, "skip");
}

TEST_F(RecipeTest, ResidualModeAndComponentCapKeys) {
  std::string text = recipe("alpha = 0.5", "residual = \"kept\"\n");
  text.replace(text.find("seed = 3"), 8, "seed = 3\nframes_per_component = 7");
  const Recipe r = load_recipe(write("recipe.toml", text));
  EXPECT_EQ(r.synthesis.residual, synth::ResidualMode::Kept);
  EXPECT_EQ(r.decompose.frames_per_component, 7);
  const std::string saved = format_recipe(r, dir_.string());
  EXPECT_NE(saved.find("residual = \"kept\""), std::string::npos);
  EXPECT_NE(saved.find("frames_per_component = 7"), std::string::npos);
  const Recipe defaults = load_recipe(write("defaults.toml", recipe("alpha = 0.5")));
  EXPECT_EQ(defaults.synthesis.residual, synth::ResidualMode::Follow);
  EXPECT_EQ(load_recipe(write("scaled.toml", recipe("alpha = 0.5", "residual = \"scaled\"\n")))
                .synthesis.residual,
            synth::ResidualMode::Scaled);
  EXPECT_EQ(defaults.decompose.frames_per_component, 10);
  expect_input_error(
      [&] { load_recipe(write("recipe.toml", recipe("alpha = 0.5", "residual = \"half\"\n"))); },
      "residual");
}

}  // namespace
}  // namespace clothmix::app
