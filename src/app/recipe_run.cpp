// Running mixing recipes: resolve motions, decompose once, edit, reconstruct, measure, write.
#include <filesystem>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "clothmix/app/recipe.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/io/npy.hpp"
#include "clothmix/sim/scene.hpp"
#include "clothmix/sim/simulator.hpp"

namespace clothmix::app {

namespace fs = std::filesystem;

std::shared_ptr<const mesh::Motion> MotionCache::find(const std::string& key) const {
  const auto it = motions_.find(key);
  return it == motions_.end() ? nullptr : it->second;
}

void MotionCache::insert(const std::string& key, std::shared_ptr<const mesh::Motion> motion) {
  motions_[key] = std::move(motion);
}

std::shared_ptr<const synth::Decomposition> DecompositionCache::find(const std::string& key) const {
  const auto it = decompositions_.find(key);
  if (it == decompositions_.end()) return nullptr;
  ++hits_;
  return it->second;
}

void DecompositionCache::insert(const std::string& key,
                                std::shared_ptr<const synth::Decomposition> decomposition) {
  decompositions_[key] = std::move(decomposition);
}

namespace {

std::string motion_key(const Recipe& recipe, std::size_t k) {
  return "motions[" + std::to_string(k) + "] (" + recipe.motions[k].name + ")";
}

std::string canonical_or(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(path, ec);
  return ec ? path : p.string();
}

/// A description of where a motion comes from, for MotionCache.
std::string cache_key(const Recipe& recipe, std::size_t k, const std::vector<std::string>& keys) {
  const MotionSpec& m = recipe.motions[k];
  switch (m.kind) {
    case MotionSpec::Kind::Cache:
      return fmt::format("cache|{}|{}|{}", canonical_or(m.cache), canonical_or(m.mesh),
                         m.fps ? fmt::format("{}", *m.fps) : "");
    case MotionSpec::Kind::Scene:
      return fmt::format("scene|{}|{}|{}|{}", canonical_or(m.scene), m.frames ? *m.frames : -1,
                         m.resolution ? *m.resolution : -1, m.skip);
    case MotionSpec::Kind::Generator: {
      const synth::GenerateOptions& g = m.generate;
      std::string mesh =
          !m.generate_mesh.empty()
              ? "obj:" + canonical_or(m.generate_mesh)
              : "of:" + keys.at(static_cast<std::size_t>(recipe.motion_index(m.mesh_of)));
      return fmt::format("gen|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}", mesh,
                         synth::to_string(g.kind), g.amplitude, g.period, g.wavelength,
                         synth::to_string(g.direction), synth::to_string(g.along),
                         m.generate_frames_set ? g.frames : -1, m.generate_fps_set ? g.fps : -1.0,
                         g.phase, g.ramp, 0, 0);
    }
  }
  return {};
}

mesh::Motion resolve_one(const Recipe& recipe, std::size_t k,
                         const std::vector<mesh::Motion>& earlier, const RunOptions& options) {
  const MotionSpec& m = recipe.motions[k];
  switch (m.kind) {
    case MotionSpec::Kind::Cache: {
      report_progress(options.progress, {.stage = "load", .fraction = 0, .detail = m.cache});
      io::ReadOptions ro;
      ro.mesh_path = m.mesh;
      ro.fps = m.fps;
      return io::read_motion(m.cache, ro);
    }
    case MotionSpec::Kind::Scene: {
      sim::SceneOverrides so;
      so.frames = m.frames;
      so.resolution = m.resolution;
      sim::Scene scene = sim::load_scene(m.scene, so);
      scene.frames += m.skip;  // the warm-up is simulated, then dropped
      report_progress(options.progress, {.stage = "simulate", .fraction = 0, .detail = scene.name});
      sim::SimulateOptions sopt;
      sopt.progress = options.progress;
      mesh::Motion motion = sim::simulate(scene, sopt).motion;
      if (m.skip > 0) {
        const Frames kept = motion.X.rightCols(motion.X.cols() - m.skip);
        motion.X = kept;
        motion.start_frame += m.skip;
      }
      return motion;
    }
    case MotionSpec::Kind::Generator: {
      synth::GenerateOptions g = m.generate;
      mesh::TriMesh rest;
      if (!m.generate_mesh.empty()) {
        rest = io::read_obj(m.generate_mesh);
      } else {
        const mesh::Motion& of =
            earlier.at(static_cast<std::size_t>(recipe.motion_index(m.mesh_of)));
        rest = of.mesh;
        if (!m.generate_frames_set) g.frames = of.frame_count();
        if (!m.generate_fps_set) g.fps = of.fps;
      }
      try {
        return synth::generate(rest, g);
      } catch (const UsageError& e) {
        throw InputError(
            {.file = recipe.file, .key = "motions[" + std::to_string(k) + "].generate"}, e.what());
      }
    }
  }
  throw InternalError("unknown motion kind");
}

/// The DecompositionCache key of the recipe's motions and decomposition options.
std::string decomposition_key(const Recipe& recipe) {
  std::vector<std::string> keys;
  std::string out;
  for (std::size_t k = 0; k < recipe.motions.size(); ++k) {
    keys.push_back(cache_key(recipe, k, keys));
    out += fmt::format("{}={};", recipe.motions[k].name, keys.back());
  }
  const synth::DecomposeOptions& d = recipe.decompose;
  const ica::IcaOptions& i = d.ica;
  if (i.init == ica::InitMode::Given) return {};  // a hand-given start: not cached
  out += fmt::format("|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}", synth::to_string(d.domain),
                     i.components, i.variance, static_cast<int>(i.algorithm),
                     static_cast<int>(i.fun), i.logcosh_alpha, i.tol, i.max_iter, i.seed,
                     i.restarts, static_cast<int>(i.init), i.restart_tolerance,
                     static_cast<int>(i.route), i.oversampling, i.power_iterations);
  out +=
      fmt::format("|{}|{}|{}|{}|{}|{}|{}", i.rank_tolerance, d.frames_per_component, i.max_restarts,
                  i.refine, i.refine_angles, i.refine_sweeps, i.refine_tolerance);
  return out;
}

}  // namespace

std::vector<mesh::Motion> resolve_motions(const Recipe& recipe, const RunOptions& options) {
  std::vector<mesh::Motion> motions;
  std::vector<std::string> keys;
  for (std::size_t k = 0; k < recipe.motions.size(); ++k) {
    const std::string key = cache_key(recipe, k, keys);
    keys.push_back(key);
    std::shared_ptr<const mesh::Motion> cached = options.cache ? options.cache->find(key) : nullptr;
    mesh::Motion motion;
    if (cached) {
      motion = *cached;
    } else {
      try {
        motion = resolve_one(recipe, k, motions, options);
      } catch (const FormatError&) {
        throw;
      } catch (const InputError& e) {
        if (e.where().file == recipe.file) throw;
        throw InputError({.file = recipe.file, .key = motion_key(recipe, k)}, e.what());
      }
      if (options.cache) options.cache->insert(key, std::make_shared<const mesh::Motion>(motion));
    }
    motion.name = recipe.motions[k].name;
    motions.push_back(std::move(motion));
  }
  // One mesh for all (METHOD.md §4.1).
  for (std::size_t k = 1; k < motions.size(); ++k) {
    try {
      synth::check_compatible({motions[0], motions[k]});
    } catch (const InputError& e) {
      throw InputError({.file = recipe.file, .key = motion_key(recipe, k)}, e.problem(),
                       "the mesh of " + motion_key(recipe, 0));
    }
  }
  return motions;
}

namespace {

void check_edits(const Recipe& recipe, const std::vector<Index>& frames, Index components) {
  for (std::size_t i = 0; i < recipe.edits.size(); ++i) {
    if (auto p = synth::find_edit_problem(frames, components, recipe.edits[i])) {
      std::string key = p->key;
      // The recipe spells selection keys flat.
      if (key.rfind("selection.", 0) == 0) key = key.substr(10);
      throw InputError({.file = recipe.file, .key = "edits[" + std::to_string(i) + "]." + key},
                       p->what, p->expected);
    }
  }
}

std::vector<Index> frame_counts(const std::vector<mesh::Motion>& motions) {
  std::vector<Index> out;
  for (const auto& m : motions) out.push_back(m.frame_count());
  return out;
}

}  // namespace

void check_against(const Recipe& recipe, const std::vector<mesh::Motion>& motions) {
  check_edits(recipe, frame_counts(motions), -1);
}

synth::SynthesisResult run_edits(const Recipe& recipe, const synth::Decomposition& d,
                                 const ProgressCallback& progress) {
  std::vector<Index> frames;
  for (const auto& span : d.spans) frames.push_back(span.frames);
  if (frames.size() != recipe.motions.size())
    throw InputError({.file = recipe.file, .key = "motions"},
                     fmt::format("the decomposition has {} motions, the recipe {}", frames.size(),
                                 recipe.motions.size()),
                     "the decomposition of this recipe's motions");
  check_edits(recipe, frames, d.component_count());
  synth::SynthesisOptions options = recipe.synthesis;
  options.progress = progress;
  return synth::synthesize(d, recipe.edits, options);
}

namespace {

/// Removes files this run wrote if a later step fails.
class WrittenFiles {
 public:
  ~WrittenFiles() {
    if (committed_) return;
    for (const auto& p : files_) {
      std::error_code ec;
      fs::remove(p, ec);
    }
  }
  /// Records `path` and, for caches, the topology OBJ written beside it when it is new.
  void before_write(const std::string& path) {
    pending_.clear();
    pending_.push_back(path);
    const fs::path p(path);
    const std::string ext = p.extension().string();
    if (ext == ".pc2" || ext == ".mdd" || ext == ".npy") {
      const fs::path obj = fs::path(p).replace_extension(".obj");
      std::error_code ec;
      if (!fs::exists(obj, ec)) pending_.push_back(obj.string());
    }
  }
  void after_write() {
    for (auto& p : pending_) {
      std::error_code ec;
      if (fs::exists(p, ec)) files_.push_back(p);
    }
    pending_.clear();
  }
  void commit() { committed_ = true; }
  const std::vector<std::string>& files() const { return files_; }

 private:
  std::vector<std::string> files_;
  std::vector<std::string> pending_;
  bool committed_ = false;
};

std::string join(const std::string& dir, const std::string& path) {
  if (dir.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(dir) / path).string();
}

void check_output_path(const std::string& path, const std::string& what) {
  const std::string ext = fs::path(path).extension().string();
  if (ext != ".pc2" && ext != ".mdd" && ext != ".npy" && ext != ".glb" && ext != ".obj")
    throw UsageError(what + " '" + path +
                     "' has an unknown format (expected .pc2, .mdd, .npy, "
                     ".glb or .obj)");
}

void ensure_parent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw IoError(parent.string(), "cannot create the directory: " + ec.message());
}

}  // namespace

RecipeResult run_recipe(const Recipe& recipe, const RunOptions& options) {
  RecipeResult result;
  // Check the outputs named on the command line before any work.
  if (!options.output.empty()) check_output_path(options.output, "output");

  std::vector<mesh::Motion> motions = resolve_motions(recipe, options);
  check_against(recipe, motions);

  synth::DecomposeOptions dopt = recipe.decompose;
  dopt.progress = options.progress;
  const std::string key =
      options.cache && options.decompositions ? decomposition_key(recipe) : std::string();
  if (!key.empty()) result.decomposition = options.decompositions->find(key);
  // A cached decomposition holds its own copy of the motions, equal to `motions` by the key.
  if (!result.decomposition) {
    try {
      result.decomposition =
          std::make_shared<const synth::Decomposition>(synth::decompose_motions(motions, dopt));
    } catch (const UsageError& e) {
      throw InputError({.file = recipe.file, .key = "decompose"}, e.what(),
                       "components ≤ the data's rank (or components = 0 for a variance target)");
    }
    if (!key.empty()) options.decompositions->insert(key, result.decomposition);
  } else {
    report_progress(options.progress, {.stage = "decompose", .fraction = 1, .detail = "cached"});
  }
  const synth::Decomposition& d = *result.decomposition;
  result.synthesis = run_edits(recipe, d, options.progress);

  synth::MeasureOptions mopt{.ground_height = recipe.ground_height};
  std::vector<const mesh::Motion*> inputs;
  for (const auto& m : d.motions) inputs.push_back(&m);
  for (const auto& m : result.synthesis.motions)
    result.measures.push_back(synth::measure_motion(m, inputs, mopt));
  for (const auto& m : d.motions)
    result.input_measures.push_back(synth::measure_motion(m, inputs, mopt));

  if (!options.write_outputs && options.output.empty() && options.debug_dir.empty()) return result;

  // Everything was computed: now write, removing this run's files again if any write fails.
  const auto motion_named = [&](const std::string& name) -> const mesh::Motion& {
    const int k = recipe.motion_index(name);
    const mesh::Motion* edited = result.synthesis.find(k);
    return edited ? *edited : d.motions.at(static_cast<std::size_t>(k));
  };
  std::vector<std::pair<std::string, const mesh::Motion*>> writes;
  if (!options.output.empty()) {
    const std::string name = recipe.outputs.empty() ? recipe.motions[recipe.edits[0].target].name
                                                    : recipe.outputs[0].motion;
    writes.emplace_back(options.output, &motion_named(name));
  }
  if (options.write_outputs) {
    for (const OutputSpec& o : recipe.outputs)
      writes.emplace_back(join(options.output_dir, o.path), &motion_named(o.motion));
  }
  WrittenFiles written;
  report_progress(options.progress, {.stage = "write", .fraction = 0, .detail = ""});
  for (const auto& [path, motion] : writes) {
    ensure_parent(path);
    written.before_write(path);
    io::write_motion(path, *motion);
    written.after_write();
  }
  if (!options.debug_dir.empty()) {
    std::error_code ec;
    fs::create_directories(options.debug_dir, ec);
    if (ec) throw IoError(options.debug_dir, "cannot create the directory: " + ec.message());
    const auto debug = [&](const std::string& name) {
      return (fs::path(options.debug_dir) / name).string();
    };
    written.before_write(debug("edited_sources.npy"));
    io::write_npy_matrix(debug("edited_sources.npy"), result.synthesis.edited_sources);
    written.after_write();
    nlohmann::json plans = nlohmann::json::array();
    for (std::size_t k = 0; k < result.synthesis.plans.size(); ++k) {
      const synth::EditPlan& p = result.synthesis.plans[k];
      const Eigen::MatrixXd q = result.synthesis.selection(k);
      const std::string name = k == 0 ? "selection.npy" : fmt::format("selection_{}.npy", k);
      written.before_write(debug(name));
      io::write_npy_matrix(debug(name), q);
      written.after_write();
      nlohmann::json counts = nlohmann::json::array();
      for (Index j = 0; j < q.cols(); ++j) counts.push_back(static_cast<int>(q.col(j).sum()));
      plans.push_back({{"edit", result.synthesis.plan_edit[k]},
                       {"target", recipe.motions.at(p.target).name},
                       {"target_frames", {p.target_frames.begin, p.target_frames.end}},
                       {"alpha", p.weights.alpha},
                       {"beta", p.weights.beta},
                       {"selection_file", name},
                       {"selected_per_frame", counts}});
    }
    const std::string text =
        nlohmann::json{{"components", d.component_count()}, {"plans", plans}}.dump(2);
    written.before_write(debug("plans.json"));
    io::atomic_write(debug("plans.json"), [&](std::ostream& os) { os << text << "\n"; });
    written.after_write();
  }
  written.commit();
  result.written = written.files();
  report_progress(options.progress, {.stage = "write", .fraction = 1, .detail = ""});
  return result;
}

}  // namespace clothmix::app
