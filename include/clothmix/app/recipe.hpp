#pragma once
// Mixing recipes: a TOML file that names the motions (caches, scenes to simulate, or generated
// designer motions), the decomposition options, a list of edits and the outputs
// (docs/recipes.md documents every key). load_recipe parses and checks it; run_recipe resolves the
// motions, decomposes once, applies the edits and writes the outputs; save_recipe writes a recipe
// that reproduces a result exactly (the viewer's "Save").
//
// Every problem in a recipe throws InputError naming the recipe file and the key
// (e.g. "edits[1].target_frames"), and run_recipe leaves no output behind when it fails.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clothmix/core/progress.hpp"
#include "clothmix/mesh/motion.hpp"
#include "clothmix/synth/decompose.hpp"
#include "clothmix/synth/edit.hpp"
#include "clothmix/synth/generate.hpp"
#include "clothmix/synth/measures.hpp"
#include "clothmix/synth/reconstruct.hpp"

namespace clothmix::app {

/// Where one motion of a recipe comes from (`[[motions]]` / `[motions.NAME]` entries).
struct MotionSpec {
  enum class Kind {
    Cache,      ///< `cache = "flag.pc2"` (+ optional `mesh = "flag.obj"`, `fps`)
    Scene,      ///< `scene = "../scenes/flag.toml"` (+ optional `frames`, `resolution`, `skip`)
    Generator,  ///< `generate = { kind = "wave", ... }` on the mesh of motion `mesh_of`
  };
  std::string name;  ///< the key other entries use (unique in the recipe)
  Kind kind = Kind::Cache;
  std::string cache;          ///< Cache: path as resolved (absolute or relative to the cwd)
  std::string mesh;           ///< Cache: topology OBJ, resolved; empty = STEM.obj beside the cache
  std::optional<double> fps;  ///< Cache: frame-rate override
  std::string scene;          ///< Scene: scene file, resolved
  std::optional<int> frames;  ///< Scene: frame-count override; Generator: see generate
  std::optional<int> resolution;  ///< Scene: grid-resolution override (vertices per side)
  /// Scene: warm-up frames simulated first and dropped (`skip`, default 0): a simulation from
  /// rest starts with a transient (the cloth falls and the wind catches it) whose large, one-off
  /// velocities would otherwise dominate the velocity-domain ICA and its mean. The motion then has
  /// `frames` frames (or the scene's count) starting at simulated frame `skip` (its start_frame).
  int skip = 0;
  synth::GenerateOptions generate;   ///< Generator: options (frames/fps default to mesh_of's)
  std::string generate_mesh;         ///< Generator: an OBJ rest mesh instead of mesh_of (resolved)
  bool generate_frames_set = false;  ///< Generator: `frames` given explicitly
  bool generate_fps_set = false;     ///< Generator: `fps` given explicitly
  std::string mesh_of;               ///< Generator: name of the motion whose mesh is used
  std::string written_cache;         ///< as written in the file (for messages and save_recipe)
  std::string written_mesh;
  std::string written_scene;
  std::string written_generate_mesh;
};

/// One `[[outputs]]` entry: which motion's result goes where.
struct OutputSpec {
  std::string motion;  ///< name of an edited motion (default: the first edit's target)
  /// Path as written, relative to RunOptions::output_dir (not to the recipe, so running a shipped
  /// example never writes beside it); the format follows the extension (.pc2 .mdd .npy .glb .obj).
  std::string path;
};

/// A parsed, checked recipe. Motions are referred to by index in `edits` (EditSpec::target,
/// EditSource::motion index into `motions`).
struct Recipe {
  std::string file;      ///< the recipe file (for messages); empty for an in-memory recipe
  std::string base_dir;  ///< directory paths are resolved against (recipe dir or input_dir)
  std::vector<MotionSpec> motions;
  synth::DecomposeOptions decompose;   ///< [decompose] domain, components, variance, seed…
  std::vector<synth::EditSpec> edits;  ///< [[edits]]
  synth::SynthesisOptions synthesis;   ///< reconstruct = "residual" | "plain"
  std::vector<OutputSpec> outputs;     ///< [[outputs]] (may be empty: then -o decides)
  double ground_height = 0;            ///< [measures] ground, for min height
  std::string name;                    ///< `name` (for reports); default the file stem
  std::string description;             ///< `description` (free text)
  int motion_index(const std::string& motion_name) const;  ///< −1 when absent
};

/// Command-line overrides applied while loading.
struct RecipeOverrides {
  std::string input_dir;  ///< resolve motion paths against this instead of the recipe's dir
  std::optional<int> scene_frames;      ///< override `frames` of every scene motion
  std::optional<int> scene_resolution;  ///< override `resolution` of every scene motion
};

/// Parses and checks the recipe at `path`. Throws IoError when it cannot be read, InputError
/// naming the file, line (when known) and key for syntax errors, unknown keys, wrong types, bad
/// enum values, unknown motion names and frame ranges that are out of order. Frame ranges are
/// checked against the motions' lengths only once those are known (run_recipe / check_against).
Recipe load_recipe(const std::string& path, const RecipeOverrides& overrides = {});

/// Parses recipe text; `file` names it in messages and `base_dir` resolves relative paths.
Recipe parse_recipe(const std::string& text, const std::string& file, const std::string& base_dir,
                    const RecipeOverrides& overrides = {});

/// The TOML text of `recipe` with paths written relative to `dir` (where it will be saved), so
/// that loading it from there reproduces the same result.
std::string format_recipe(const Recipe& recipe, const std::string& dir);

/// Writes format_recipe(recipe, dirname(path)) atomically.
void save_recipe(const Recipe& recipe, const std::string& path);

/// Motions already resolved (read, simulated or generated), shared across recipes so that the
/// demo simulates one scene once. Keyed by a description of the source (kind, resolved path,
/// overrides, generator options).
class MotionCache {
 public:
  /// The cached motion for `key`, or nullptr.
  std::shared_ptr<const mesh::Motion> find(const std::string& key) const;
  void insert(const std::string& key, std::shared_ptr<const mesh::Motion> motion);
  std::size_t size() const { return motions_.size(); }

 private:
  std::map<std::string, std::shared_ptr<const mesh::Motion>> motions_;
};

/// Decompositions already computed, shared across recipes so that the demo decomposes each set of
/// motions once. Keyed by the motions' sources (as MotionCache), their names and every
/// decomposition option that changes the result (domain, components, variance, seed, …).
class DecompositionCache {
 public:
  /// The cached decomposition for `key`, or nullptr.
  std::shared_ptr<const synth::Decomposition> find(const std::string& key) const;
  void insert(const std::string& key, std::shared_ptr<const synth::Decomposition> decomposition);
  std::size_t size() const { return decompositions_.size(); }
  /// How many find() calls returned a cached decomposition.
  std::size_t hits() const { return hits_; }

 private:
  std::map<std::string, std::shared_ptr<const synth::Decomposition>> decompositions_;
  mutable std::size_t hits_ = 0;
};

struct RunOptions {
  ProgressCallback progress;     ///< stages "load", "simulate", "decompose", "edit", "write"
  MotionCache* cache = nullptr;  ///< reuse / fill resolved motions (not owned; may be null)
  /// Reuse / fill decompositions (not owned; may be null). Only used together with `cache`
  /// (the key names the motions by their MotionCache keys).
  DecompositionCache* decompositions = nullptr;
  bool write_outputs = true;  ///< write the recipe's [[outputs]]
  /// Also write the first output (or the first edit's target) here; empty = none. Format by
  /// extension. Used by `clothmix blend -o`.
  std::string output;
  /// Directory the recipe's [[outputs]] paths are relative to; empty = the current directory.
  std::string output_dir;
  /// When set, write edited_sources.npy (s', a × N), selection.npy (q, a × n of plan 0, the
  /// union over its sources), selection_K.npy for plan K > 0, and plans.json (per plan: target,
  /// frames, α, β, selected-component counts) here.
  std::string debug_dir;
};

/// What a run produced.
struct RecipeResult {
  std::shared_ptr<const synth::Decomposition> decomposition;  ///< inputs + the ICA model
  synth::SynthesisResult synthesis;  ///< s', plans, q, reconstructed motions
  /// Per edited motion (synthesis.edited_motions order): measures against every input motion.
  std::vector<synth::MotionMeasures> measures;
  std::vector<synth::MotionMeasures> input_measures;  ///< per input motion, against the others
  std::vector<std::string> written;                   ///< files written, in order
};

/// Resolves every motion of the recipe (cache read / scene simulated / generator run) in order.
/// Throws InputError naming the recipe file and `motions.NAME` when one cannot be resolved or
/// meshes differ.
std::vector<mesh::Motion> resolve_motions(const Recipe& recipe, const RunOptions& options = {});

/// Checks the edits' frame ranges against the resolved motions; throws InputError naming the
/// recipe file and key (e.g. "edits[0].sources[1].frames") and the motion's frame count.
void check_against(const Recipe& recipe, const std::vector<mesh::Motion>& motions);

/// Runs the recipe: resolve, decompose, edit, reconstruct, measure, write. On failure nothing is
/// written (outputs are written only after all synthesis succeeded, each atomically; already
/// written outputs of this run are removed if a later write fails).
RecipeResult run_recipe(const Recipe& recipe, const RunOptions& options = {});

/// The edits of `recipe` on an already-built decomposition (the viewer decomposes once): checks
/// them against d (InputError naming the key) and synthesises. No files are written.
synth::SynthesisResult run_edits(const Recipe& recipe, const synth::Decomposition& d,
                                 const ProgressCallback& progress = {});

}  // namespace clothmix::app
