// Parsing and formatting of mixing recipes (docs/recipes.md).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <toml.hpp>

#include "clothmix/app/recipe.hpp"
#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"
#include "clothmix/io/text_file.hpp"
#include "clothmix/io/toml_table.hpp"

namespace clothmix::app {

namespace fs = std::filesystem;

int Recipe::motion_index(const std::string& motion_name) const {
  for (std::size_t k = 0; k < motions.size(); ++k)
    if (motions[k].name == motion_name) return static_cast<int>(k);
  return -1;
}

namespace {

using TValue = toml::value;

using Reader = io::TomlTable;

/// [begin, end) frames of key `k`; end = -1 means the motion's end.
std::optional<synth::FrameRange> read_range(Reader& r, const std::string& k) {
  const TValue* x = r.find(k);
  if (!x) return std::nullopt;
  if (!x->is_array() || x->as_array().size() != 2 || !x->as_array()[0].is_integer() ||
      !x->as_array()[1].is_integer())
    r.fail(k, r.key(k) + " is not [begin, end]",
           "two integers [begin, end): 0-based frames, end exclusive, −1 = the motion's end");
  const auto b = x->as_array()[0].as_integer();
  const auto e = x->as_array()[1].as_integer();
  if (b < 0) r.fail(k, fmt::format("{} begins at frame {}", r.key(k), b), "begin ≥ 0");
  if (e != -1 && e <= b)
    r.fail(k, fmt::format("{} = [{}, {}] is empty", r.key(k), b, e), "begin < end (or end = −1)");
  return synth::FrameRange{b, e};
}

/// Component indices of key `k`.
std::optional<std::vector<int>> read_int_list(Reader& r, const std::string& k) {
  const TValue* x = r.find(k);
  if (!x) return std::nullopt;
  if (!x->is_array())
    r.fail(k, r.key(k) + " is a " + io::toml_type_name(*x), "an array of integers");
  std::vector<int> out;
  for (const auto& e : x->as_array()) {
    if (!e.is_integer() || e.as_integer() < 0 || e.as_integer() > 1000000)
      r.fail_at(e, r.key(k), r.key(k) + " holds a non-index", "component indices ≥ 0");
    out.push_back(static_cast<int>(e.as_integer()));
  }
  return out;
}

std::string resolve(const std::string& base, const std::string& path) {
  if (path.empty()) return path;
  const fs::path p(path);
  if (p.is_absolute() || base.empty()) return p.lexically_normal().string();
  return (fs::path(base) / p).lexically_normal().string();
}

ica::Nonlinearity parse_fun(const std::string& s) {
  if (s == "logcosh") return ica::Nonlinearity::LogCosh;
  if (s == "exp") return ica::Nonlinearity::Exp;
  if (s == "cube") return ica::Nonlinearity::Cube;
  throw UsageError("unknown fun '" + s + "' (expected logcosh, exp or cube)");
}
std::string fun_name(ica::Nonlinearity f) {
  switch (f) {
    case ica::Nonlinearity::LogCosh:
      return "logcosh";
    case ica::Nonlinearity::Exp:
      return "exp";
    case ica::Nonlinearity::Cube:
      return "cube";
  }
  return "logcosh";
}
ica::Algorithm parse_algorithm(const std::string& s) {
  if (s == "parallel") return ica::Algorithm::Parallel;
  if (s == "deflation") return ica::Algorithm::Deflation;
  throw UsageError("unknown algorithm '" + s + "' (expected parallel or deflation)");
}

void parse_generator(Reader& g, MotionSpec& m, const std::string& base) {
  using synth::GeneratorKind;
  synth::GenerateOptions& o = m.generate;
  o.name = m.name;
  o.kind = g.choice<GeneratorKind>("kind", synth::parse_generator_kind).value_or(o.kind);
  o.amplitude = g.number_or("amplitude", o.amplitude);
  o.period = g.number_or("period", o.period, 1e-6, 1e6);
  o.wavelength = g.number_or("wavelength", o.wavelength, 0, 1e6);
  o.direction = g.choice<synth::Axis>("direction", synth::parse_axis).value_or(o.direction);
  o.along = g.choice<synth::Axis>("along", synth::parse_axis).value_or(o.along);
  if (auto f = g.integer("frames", 1, 10000000)) {
    o.frames = *f;
    m.generate_frames_set = true;
  }
  if (auto f = g.number("fps", 1e-3, 1e5)) {
    o.fps = *f;
    m.generate_fps_set = true;
  }
  o.phase = g.number_or("phase", o.phase);
  o.ramp = g.number_or("ramp", o.ramp, 0, 1e6);
  m.mesh_of = g.string("mesh_of").value_or("");
  if (auto p = g.string("mesh")) {
    m.written_generate_mesh = *p;
    m.generate_mesh = resolve(base, *p);
  }
  g.finish(
      "kind, amplitude, period, wavelength, direction, along, frames, fps, phase, ramp, "
      "mesh_of, mesh");
  if (o.kind != GeneratorKind::Twist && o.direction == o.along)
    g.fail("direction", "direction equals along (" + synth::to_string(o.along) + ")",
           "a displacement direction across the cloth");
}

synth::EditSource parse_source(Reader& r, const Recipe& recipe, bool flat) {
  synth::EditSource src;
  const std::string name_key = flat ? "source" : "motion";
  const auto name = r.string(name_key);
  if (!name) r.fail(name_key, "missing " + r.key(name_key), "the name of a source motion");
  src.motion = recipe.motion_index(*name);
  if (src.motion < 0)
    r.fail(name_key, "no motion named '" + *name + "'", "a name from [[motions]]");
  src.frames = read_range(r, flat ? "source_frames" : "frames").value_or(synth::FrameRange{});
  src.weight = r.number_or(flat ? "source_weight" : "weight", 1.0, 0, 1e12);
  return src;
}

synth::EditSpec parse_edit(Reader& r, const Recipe& recipe) {
  synth::EditSpec e;
  const auto target = r.string("target");
  if (!target) r.fail("target", "missing " + r.key("target"), "the name of the target motion");
  e.target = recipe.motion_index(*target);
  if (e.target < 0)
    r.fail("target", "no motion named '" + *target + "'", "a name from [[motions]]");
  e.target_frames = read_range(r, "target_frames").value_or(synth::FrameRange{});
  e.mode = r.choice<synth::EditMode>("mode", synth::parse_edit_mode).value_or(e.mode);
  const bool flat = r.has("source");
  const bool listed = r.has("sources");
  if (flat && listed) r.fail("sources", "both source and sources are given", "one of them");
  if (!flat && !listed) r.fail("source", "missing " + r.key("source"), "source or sources");
  if (flat) {
    e.sources.push_back(parse_source(r, recipe, true));
  } else {
    const toml::array* list = r.array("sources", "an array of tables");
    for (std::size_t k = 0; k < list->size(); ++k) {
      Reader s((*list)[k], r.key("sources") + "[" + std::to_string(k) + "]", r.file());
      e.sources.push_back(parse_source(s, recipe, false));
      s.finish("motion, frames, weight");
    }
    if (e.sources.empty()) r.fail("sources", "sources is empty", "at least one source");
  }
  e.alpha = r.number("alpha");
  e.beta = r.number("beta");
  e.constrain = r.boolean("constrain").value_or(e.constrain);
  synth::SelectionSpec& sel = e.selection;
  sel.mode =
      r.choice<synth::SelectionMode>("selection", synth::parse_selection_mode).value_or(sel.mode);
  sel.p = r.number_or("p", sel.p, 1e-12, 1.0);
  sel.measure = r.choice<synth::IntervalMeasure>("measure", synth::parse_interval_measure)
                    .value_or(sel.measure);
  sel.rank_on = r.choice<synth::RankOn>("rank_on", synth::parse_rank_on).value_or(sel.rank_on);
  sel.split = r.integer("split", 0, 100000000).value_or(0);
  if (auto c = read_int_list(r, "components")) sel.components = *c;
  if (auto c = read_int_list(r, "solo")) sel.solo = *c;
  if (auto c = read_int_list(r, "mute")) sel.mute = *c;
  if (sel.mode == synth::SelectionMode::Components && sel.components.empty())
    r.fail("components", "selection = \"components\" without components",
           "components = [i, j, …] (0-based component indices)");
  e.mapping =
      r.choice<synth::RangeMapping>("mapping", synth::parse_range_mapping).value_or(e.mapping);
  e.symmetric = r.boolean("symmetric").value_or(false);
  r.finish(
      "target, target_frames, mode, source, source_frames, source_weight, sources, alpha, "
      "beta, constrain, selection, p, measure, rank_on, split, components, solo, mute, mapping, "
      "symmetric");
  // Everything but the motions' lengths can be checked now.
  const std::vector<Index> unknown_lengths(recipe.motions.size(),
                                           std::numeric_limits<Index>::max() / 4);
  if (auto p = synth::find_edit_problem(unknown_lengths, -1, e)) {
    std::string k = p->key;
    if (k.rfind("selection.", 0) == 0) k = k.substr(10);
    if (flat && k.rfind("sources[0].", 0) == 0) k = "source" + k.substr(10);
    if (flat && k.rfind("sources[0]", 0) == 0) k = "source";
    const std::string top = k.substr(0, k.find_first_of(".["));
    r.fail(top, p->what, p->expected);
  }
  return e;
}

}  // namespace

Recipe parse_recipe(const std::string& text, const std::string& file, const std::string& base_dir,
                    const RecipeOverrides& overrides) {
  const TValue root = io::parse_toml(text, file);

  Recipe recipe;
  recipe.file = file;
  Reader top(root, "", file);
  recipe.name = top.string("name").value_or(fs::path(file).stem().string());
  recipe.description = top.string("description").value_or("");
  const std::string input_dir = top.string("input_dir").value_or("");
  recipe.base_dir = !overrides.input_dir.empty() ? overrides.input_dir
                    : !input_dir.empty()         ? resolve(base_dir, input_dir)
                                                 : base_dir;
  const std::string& base = recipe.base_dir;

  // [[motions]]
  const toml::array* motions = top.array("motions", "an array of tables");
  if (!motions || motions->empty())
    top.fail("motions", "no [[motions]]", "at least two [[motions]] entries with a name");
  for (std::size_t k = 0; k < motions->size(); ++k) {
    Reader r((*motions)[k], "motions[" + std::to_string(k) + "]", file);
    MotionSpec m;
    const auto name = r.string("name");
    if (!name || name->empty()) r.fail("name", "missing name", "name = \"…\" (unique)");
    m.name = *name;
    if (recipe.motion_index(m.name) >= 0)
      r.fail("name", "motion name '" + m.name + "' is used twice", "unique names");
    const int kinds = int(r.has("cache")) + int(r.has("scene")) + int(r.has("generate"));
    if (kinds != 1)
      r.fail(r.has("cache") ? "cache" : "name",
             kinds == 0 ? "motion '" + m.name + "' has no source"
                        : "motion '" + m.name + "' has more than one source",
             "exactly one of cache, scene or generate");
    if (r.has("cache")) {
      m.kind = MotionSpec::Kind::Cache;
      m.written_cache = *r.string("cache");
      m.cache = resolve(base, m.written_cache);
      m.written_mesh = r.string("mesh").value_or("");
      m.mesh = resolve(base, m.written_mesh);
      m.fps = r.number("fps", 1e-3, 1e5);
      r.finish("name, cache, mesh, fps");
    } else if (r.has("scene")) {
      m.kind = MotionSpec::Kind::Scene;
      m.written_scene = *r.string("scene");
      m.scene = resolve(base, m.written_scene);
      if (auto f = r.integer("frames", 2, 10000000)) m.frames = static_cast<int>(*f);
      if (auto res = r.integer("resolution", 2, 100000)) m.resolution = static_cast<int>(*res);
      if (overrides.scene_frames) m.frames = overrides.scene_frames;
      if (overrides.scene_resolution) m.resolution = overrides.scene_resolution;
      m.skip = static_cast<int>(r.integer("skip", 0, 10000000).value_or(0));
      r.finish("name, scene, frames, resolution, skip");
    } else {
      m.kind = MotionSpec::Kind::Generator;
      Reader g(*r.table("generate"), r.key("generate"), file);
      parse_generator(g, m, base);
      if (m.generate_mesh.empty()) {
        if (m.mesh_of.empty()) {
          if (recipe.motions.empty())
            g.fail("mesh_of", "a generated first motion needs a mesh",
                   "mesh_of = \"NAME\" of an earlier motion, or mesh = \"rest.obj\"");
          m.mesh_of = recipe.motions.front().name;
        }
        const int of = recipe.motion_index(m.mesh_of);
        if (of < 0)
          g.fail("mesh_of", "no earlier motion named '" + m.mesh_of + "'",
                 "the name of a motion listed before this one");
      }
      r.finish("name, generate");
    }
    recipe.motions.push_back(std::move(m));
  }

  // [decompose]
  if (const TValue* t = top.table("decompose")) {
    Reader r(*t, "decompose", file);
    recipe.decompose.domain =
        r.choice<synth::Domain>("domain", synth::parse_domain).value_or(synth::Domain::Velocity);
    ica::IcaOptions& ica = recipe.decompose.ica;
    ica.components = static_cast<int>(r.integer("components", 0, 100000).value_or(0));
    ica.variance = r.number_or("variance", ica.variance, 1e-9, 1.0);
    ica.seed = static_cast<std::uint64_t>(
        r.integer("seed", 0, std::numeric_limits<std::int64_t>::max()).value_or(1));
    ica.max_iter = static_cast<int>(r.integer("max_iter", 1, 1000000).value_or(ica.max_iter));
    ica.tol = r.number_or("tol", ica.tol, 1e-15, 1.0);
    ica.restarts = static_cast<int>(r.integer("restarts", 1, 1000).value_or(ica.restarts));
    ica.fun = r.choice<ica::Nonlinearity>("fun", parse_fun).value_or(ica.fun);
    ica.algorithm = r.choice<ica::Algorithm>("algorithm", parse_algorithm).value_or(ica.algorithm);
    recipe.decompose.frames_per_component =
        static_cast<int>(r.integer("frames_per_component", 0, 1000000)
                             .value_or(recipe.decompose.frames_per_component));
    r.finish(
        "domain, components, variance, seed, max_iter, tol, restarts, fun, algorithm, "
        "frames_per_component");
  }
  recipe.synthesis.reconstruct =
      top.choice<synth::ReconstructMode>("reconstruct", synth::parse_reconstruct_mode)
          .value_or(synth::ReconstructMode::Residual);
  recipe.synthesis.residual =
      top.choice<synth::ResidualMode>("residual", synth::parse_residual_mode)
          .value_or(synth::ResidualMode::Follow);

  // [[edits]]
  const toml::array* edits = top.array("edits", "an array of tables");
  if (!edits || edits->empty()) top.fail("edits", "no [[edits]]", "at least one [[edits]] entry");
  for (std::size_t i = 0; i < edits->size(); ++i) {
    Reader r((*edits)[i], "edits[" + std::to_string(i) + "]", file);
    recipe.edits.push_back(parse_edit(r, recipe));
  }

  // [[outputs]]
  if (const toml::array* outputs = top.array("outputs", "an array of tables")) {
    for (std::size_t i = 0; i < outputs->size(); ++i) {
      Reader r((*outputs)[i], "outputs[" + std::to_string(i) + "]", file);
      OutputSpec o;
      o.motion = r.string("motion").value_or(recipe.motions[recipe.edits[0].target].name);
      if (recipe.motion_index(o.motion) < 0)
        r.fail("motion", "no motion named '" + o.motion + "'", "a name from [[motions]]");
      const auto path = r.string("path");
      if (!path || path->empty()) r.fail("path", "missing path", "path = \"out/NAME.pc2\"");
      o.path = *path;
      const std::string ext = fs::path(o.path).extension().string();
      if (ext != ".pc2" && ext != ".mdd" && ext != ".npy" && ext != ".glb" && ext != ".obj")
        r.fail("path", "unknown output format '" + ext + "'", ".pc2, .mdd, .npy, .glb or .obj");
      r.finish("motion, path");
      recipe.outputs.push_back(std::move(o));
    }
  }
  if (const TValue* t = top.table("measures")) {
    Reader r(*t, "measures", file);
    recipe.ground_height = r.number_or("ground", 0.0);
    r.finish("ground");
  }
  top.finish(
      "name, description, input_dir, motions, decompose, reconstruct, residual, edits, outputs, "
      "measures");
  return recipe;
}

Recipe load_recipe(const std::string& path, const RecipeOverrides& overrides) {
  const std::string text = io::read_text_file(path, "recipe");
  const std::string dir = fs::path(path).parent_path().string();
  return parse_recipe(text, path, dir.empty() ? "." : dir, overrides);
}

// ---------------------------------------------------------------------------------------------
// Formatting.

namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string real(double v) { return fmt::format("{}", v); }  // shortest round-trip form

std::string relative_to(const std::string& path, const std::string& dir) {
  if (path.empty()) return path;
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec);
  if (ec) return path;
  const fs::path rel = abs.lexically_relative(fs::absolute(dir.empty() ? "." : dir, ec));
  return rel.empty() ? abs.generic_string() : rel.generic_string();
}

std::string range_text(const synth::FrameRange& r) {
  return fmt::format("[{}, {}]", r.begin, r.end);
}

}  // namespace

std::string format_recipe(const Recipe& recipe, const std::string& dir) {
  std::ostringstream out;
  out << "# clothmix mixing recipe (docs/recipes.md)\n";
  if (!recipe.name.empty()) out << "name = " << quoted(recipe.name) << "\n";
  if (!recipe.description.empty()) out << "description = " << quoted(recipe.description) << "\n";
  out << "reconstruct = " << quoted(synth::to_string(recipe.synthesis.reconstruct)) << "\n";
  out << "residual = " << quoted(synth::to_string(recipe.synthesis.residual)) << "\n";
  for (const MotionSpec& m : recipe.motions) {
    out << "\n[[motions]]\nname = " << quoted(m.name) << "\n";
    switch (m.kind) {
      case MotionSpec::Kind::Cache:
        out << "cache = " << quoted(relative_to(m.cache, dir)) << "\n";
        if (!m.mesh.empty()) out << "mesh = " << quoted(relative_to(m.mesh, dir)) << "\n";
        if (m.fps) out << "fps = " << real(*m.fps) << "\n";
        break;
      case MotionSpec::Kind::Scene:
        out << "scene = " << quoted(relative_to(m.scene, dir)) << "\n";
        if (m.frames) out << "frames = " << *m.frames << "\n";
        if (m.resolution) out << "resolution = " << *m.resolution << "\n";
        if (m.skip > 0) out << "skip = " << m.skip << "\n";
        break;
      case MotionSpec::Kind::Generator: {
        const synth::GenerateOptions& g = m.generate;
        out << "generate = { kind = " << quoted(synth::to_string(g.kind))
            << ", amplitude = " << real(g.amplitude) << ", period = " << real(g.period)
            << ", wavelength = " << real(g.wavelength)
            << ", direction = " << quoted(synth::to_string(g.direction))
            << ", along = " << quoted(synth::to_string(g.along)) << ", phase = " << real(g.phase)
            << ", ramp = " << real(g.ramp);
        if (m.generate_frames_set) out << ", frames = " << g.frames;
        if (m.generate_fps_set) out << ", fps = " << real(g.fps);
        if (!m.generate_mesh.empty())
          out << ", mesh = " << quoted(relative_to(m.generate_mesh, dir));
        else
          out << ", mesh_of = " << quoted(m.mesh_of);
        out << " }\n";
        break;
      }
    }
  }
  const ica::IcaOptions& ica = recipe.decompose.ica;
  out << "\n[decompose]\ndomain = " << quoted(synth::to_string(recipe.decompose.domain)) << "\n"
      << "components = " << ica.components << "\nvariance = " << real(ica.variance) << "\n"
      << "seed = " << ica.seed << "\nmax_iter = " << ica.max_iter << "\ntol = " << real(ica.tol)
      << "\nrestarts = " << ica.restarts << "\nfun = " << quoted(fun_name(ica.fun)) << "\n"
      << "algorithm = "
      << quoted(ica.algorithm == ica::Algorithm::Parallel ? "parallel" : "deflation") << "\n"
      << "frames_per_component = " << recipe.decompose.frames_per_component << "\n";
  for (const synth::EditSpec& e : recipe.edits) {
    out << "\n[[edits]]\ntarget = " << quoted(recipe.motions.at(e.target).name) << "\n"
        << "target_frames = " << range_text(e.target_frames) << "\n"
        << "mode = " << quoted(synth::to_string(e.mode)) << "\n";
    if (e.alpha) out << "alpha = " << real(*e.alpha) << "\n";
    if (e.beta) out << "beta = " << real(*e.beta) << "\n";
    out << "constrain = " << (e.constrain ? "true" : "false") << "\n"
        << "selection = " << quoted(synth::to_string(e.selection.mode)) << "\n"
        << "p = " << real(e.selection.p) << "\n"
        << "measure = " << quoted(synth::to_string(e.selection.measure)) << "\n"
        << "rank_on = " << quoted(synth::to_string(e.selection.rank_on)) << "\n"
        << "split = " << e.selection.split << "\n";
    if (!e.selection.components.empty()) {
      out << "components = [";
      for (std::size_t k = 0; k < e.selection.components.size(); ++k)
        out << (k ? ", " : "") << e.selection.components[k];
      out << "]\n";
    }
    for (const auto& [key, list] :
         {std::pair{"solo", &e.selection.solo}, std::pair{"mute", &e.selection.mute}}) {
      if (list->empty()) continue;
      out << key << " = [";
      for (std::size_t k = 0; k < list->size(); ++k) out << (k ? ", " : "") << (*list)[k];
      out << "]\n";
    }
    out << "mapping = " << quoted(synth::to_string(e.mapping)) << "\n"
        << "symmetric = " << (e.symmetric ? "true" : "false") << "\n";
    out << "sources = [\n";
    for (const synth::EditSource& s : e.sources) {
      out << "  { motion = " << quoted(recipe.motions.at(s.motion).name)
          << ", frames = " << range_text(s.frames) << ", weight = " << real(s.weight) << " },\n";
    }
    out << "]\n";
  }
  for (const OutputSpec& o : recipe.outputs)
    out << "\n[[outputs]]\nmotion = " << quoted(o.motion) << "\npath = " << quoted(o.path) << "\n";
  if (recipe.ground_height != 0)
    out << "\n[measures]\nground = " << real(recipe.ground_height) << "\n";
  return out.str();
}

void save_recipe(const Recipe& recipe, const std::string& path) {
  const std::string dir = fs::path(path).parent_path().string();
  const std::string text = format_recipe(recipe, dir.empty() ? "." : dir);
  io::atomic_write(path, [&](std::ostream& os) { os << text; });
}

}  // namespace clothmix::app
