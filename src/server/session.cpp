// A mixing session behind `clothmix view` (docs/viewer.md): load + decompose once in the
// background, re-synthesise the recipe's edits (app::run_edits) on every parameter change of one
// of them, save through the code of `clothmix blend`.
#include "clothmix/server/session.hpp"

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <system_error>

#include "clothmix/io/motion_io.hpp"
#include "clothmix/mesh/measures.hpp"
#include "clothmix/mesh/topology.hpp"
#include "clothmix/server/static_files.hpp"
#include "clothmix/synth/measures.hpp"

namespace clothmix::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

ApiResponse json_response(const json& j, int status = 200) {
  return {status, j.dump(), "application/json"};
}

ApiResponse binary_response(std::string body) {
  return {200, std::move(body), "application/octet-stream"};
}

double finite_or_null_guard(double x) { return std::isfinite(x) ? x : -1.0; }

// The page's starting parameters from one edit of the recipe, ranges resolved against the
// motions; a recipe selection of chosen components becomes solo, and solo / mute move out of the
// selection into ViewParams (effective_edit puts them back).
ViewParams initial_params(const synth::EditSpec& spec, const synth::Decomposition& d) {
  ViewParams p;
  p.edit = spec;
  p.solo = spec.selection.solo;
  p.mute = spec.selection.mute;
  p.edit.selection.solo.clear();
  p.edit.selection.mute.clear();
  const auto sorted = [](std::vector<int> v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
  };
  p.solo = sorted(p.solo);
  p.mute = sorted(p.mute);
  const auto frames = [&](int motion) {
    return d.spans.at(static_cast<std::size_t>(motion)).frames;
  };
  p.edit.target_frames = spec.target_frames.resolved(frames(spec.target));
  for (auto& s : p.edit.sources) s.frames = s.frames.resolved(frames(s.motion));
  if (spec.selection.mode == synth::SelectionMode::Components && p.solo.empty()) {
    p.solo = sorted(spec.selection.components);
    p.edit.selection.mode = synth::SelectionMode::All;
    p.edit.selection.components.clear();
  }
  return p;
}

}  // namespace

Session::Session(app::Recipe recipe, SessionOptions options)
    : recipe_(std::move(recipe)), options_(std::move(options)) {
  if (recipe_.edits.empty()) {
    throw InputError({recipe_.file, {}, {}, "edits"}, "the recipe has no edit to show",
                     "at least one [[edits]] entry");
  }
}

Session::Session(app::Recipe recipe, std::shared_ptr<const synth::Decomposition> decomposition,
                 SessionOptions options)
    : Session(std::move(recipe), std::move(options)) {
  decomposition_ = std::move(decomposition);
}

Session::~Session() {
  cancel_ = true;
  if (loader_.joinable()) loader_.join();
}

void Session::start() {
  std::unique_lock lock(mutex_);
  if (status_ != Status::Idle) return;
  if (decomposition_) {
    status_ = Status::Loading;
    lock.unlock();
    try {
      prepare(decomposition_);
    } catch (const std::exception& e) {
      std::lock_guard relock(mutex_);
      status_ = Status::Failed;
      error_ = e.what();
    }
    return;
  }
  status_ = Status::Loading;
  progress_ = {"load", 0, "starting"};
  lock.unlock();
  loader_ = std::thread([this] { load(); });
}

bool Session::wait_ready() {
  if (loader_.joinable()) loader_.join();
  std::lock_guard lock(mutex_);
  return status_ == Status::Ready;
}

void Session::load() {
  const ProgressCallback progress = [this](const ProgressEvent& event) {
    {
      std::lock_guard lock(mutex_);
      progress_ = event;
    }
    if (options_.progress) options_.progress(event);
    return !cancel_.load();
  };
  try {
    app::RunOptions run;
    run.progress = progress;
    run.write_outputs = false;
    std::vector<mesh::Motion> motions = app::resolve_motions(recipe_, run);
    app::check_against(recipe_, motions);
    synth::DecomposeOptions decompose = recipe_.decompose;
    decompose.progress = progress;
    auto d = std::make_shared<const synth::Decomposition>(
        synth::decompose_motions(std::move(motions), decompose));
    prepare(std::move(d));
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex_);
    status_ = Status::Failed;
    error_ = e.what();
  }
}

synth::SynthesisResult Session::synthesize_edits(const synth::Decomposition& d,
                                                 const std::vector<synth::EditSpec>& edits) const {
  // Exactly what `clothmix blend` runs after decomposing: app::run_edits on the recipe with these
  // edits, so a saved recipe reproduces the shown result to the last bit.
  app::Recipe r = recipe_;
  r.edits = edits;
  return app::run_edits(r, d);
}

void Session::prepare(std::shared_ptr<const synth::Decomposition> d) {
  std::vector<synth::EditSpec> edits;
  std::vector<ViewParams> params;
  for (const synth::EditSpec& e : recipe_.edits) {
    params.push_back(initial_params(e, *d));
    edits.push_back(effective_edit(params.back(), d->component_count()));
  }
  const auto t0 = std::chrono::steady_clock::now();
  synth::SynthesisResult result = synthesize_edits(*d, edits);
  const auto t1 = std::chrono::steady_clock::now();

  const mesh::TriMesh& m = d->motions.front().mesh;
  const mesh::Topology topology = mesh::build_topology(m.F, m.V.cols());

  std::lock_guard lock(mutex_);
  decomposition_ = std::move(d);
  edits_ = std::move(edits);
  result_ = std::move(result);
  params_ = std::move(params);
  chosen_ = 0;
  edges_ = topology.edges;
  rest_lengths_ = mesh::edge_lengths(m.V, edges_);
  compute_ms_ = std::chrono::duration<double, std::milli>(t1 - t0).count();
  version_ = 1;
  status_ = Status::Ready;
  progress_ = {"ready", 1, ""};
}

void Session::require_ready_locked() const {
  if (status_ == Status::Failed) throw BadRequest("the session failed to load: " + error_, 503);
  if (status_ != Status::Ready) throw BadRequest("still loading (see GET /api/state)", 503);
}

const Frames& Session::shown_locked() const {
  const int target = edits_.at(chosen_).target;
  const mesh::Motion* m = result_.find(target);
  return m != nullptr ? m->X : decomposition_->motions[static_cast<std::size_t>(target)].X;
}

std::size_t Session::plan_of_edit_locked(std::size_t edit) const {
  for (std::size_t k = 0; k < result_.plan_edit.size(); ++k) {
    if (result_.plan_edit[k] == static_cast<int>(edit)) return k;
  }
  return result_.plans.size();
}

void Session::resynthesize(std::size_t index, const ViewParams& params) {
  std::vector<synth::EditSpec> edits = edits_;
  edits.at(index) = effective_edit(params, decomposition_->component_count());
  const auto t0 = std::chrono::steady_clock::now();
  // Throws (InputError / UsageError naming the key) before anything is replaced.
  synth::SynthesisResult result = synthesize_edits(*decomposition_, edits);
  const auto t1 = std::chrono::steady_clock::now();
  edits_ = std::move(edits);
  result_ = std::move(result);
  params_.at(index) = params;
  compute_ms_ = std::chrono::duration<double, std::milli>(t1 - t0).count();
  ++version_;
}

std::string Session::state_json_locked() const {
  json j;
  switch (status_) {
    case Status::Idle:
    case Status::Loading:
      j["status"] = "loading";
      j["progress"] = {{"stage", progress_.stage},
                       {"fraction", progress_.fraction},
                       {"detail", progress_.detail}};
      return j.dump();
    case Status::Failed:
      j["status"] = "error";
      j["error"] = error_;
      return j.dump();
    case Status::Ready:
      break;
  }
  const synth::Decomposition& d = *decomposition_;
  const synth::EditSpec& e = edits_.at(chosen_);
  j["status"] = "ready";
  j["recipe"] = fs::path(recipe_.file).filename().string();
  j["edit_count"] = edits_.size();
  j["edit"] = chosen_;
  j["domain"] = synth::to_string(d.domain);
  json motions = json::array();
  for (int k = 0; k < d.motion_count(); ++k) {
    const auto& m = d.motions[static_cast<std::size_t>(k)];
    const auto& span = d.spans[static_cast<std::size_t>(k)];
    motions.push_back({{"name", m.name.empty() ? "motion " + std::to_string(k) : m.name},
                       {"frames", span.frames},
                       {"offset", span.offset},
                       {"fps", m.fps}});
  }
  j["motions"] = motions;
  json sources = json::array();
  for (const auto& s : e.sources) sources.push_back(s.motion);
  j["roles"] = {{"target", e.target},
                {"source", e.sources.empty() ? -1 : e.sources[0].motion},
                {"sources", sources}};
  const auto& mesh = d.motions.front().mesh;
  j["mesh"] = {{"vertices", mesh.V.cols()}, {"triangles", mesh.F.cols()}};
  j["params"] = json::parse(params_to_json(params_.at(chosen_)));
  // Every edit: its motions and parameters (the page's edit selector and its state per edit).
  json edits = json::array();
  for (std::size_t k = 0; k < edits_.size(); ++k) {
    json edit_sources = json::array();
    for (const auto& s : edits_[k].sources) edit_sources.push_back(s.motion);
    edits.push_back({{"index", k},
                     {"target", edits_[k].target},
                     {"sources", edit_sources},
                     {"params", json::parse(params_to_json(params_[k]))}});
  }
  j["edits"] = edits;
  const std::size_t plan_index = plan_of_edit_locked(chosen_);
  const synth::EditPlan* plan =
      plan_index < result_.plans.size() ? &result_.plans[plan_index] : nullptr;
  const synth::Weights w = plan == nullptr ? synth::resolve_weights(e) : plan->weights;
  j["weights"] = {{"alpha", w.alpha}, {"beta", w.beta}};

  // Per component: share of the variance, and the fraction of edited frames that mix it.
  const Index a = d.component_count();
  Eigen::VectorXd selected = Eigen::VectorXd::Zero(a);
  if (plan != nullptr) {
    Eigen::MatrixXd q = Eigen::MatrixXd::Zero(a, static_cast<Index>(plan->columns.size()));
    for (const auto& qk : plan->q) {
      if (qk.rows() == q.rows() && qk.cols() == q.cols()) q = q.cwiseMax(qk);
    }
    if (q.cols() > 0) selected = q.rowwise().mean();
  }
  const auto& variance = d.model.report.component_variance;
  json components = json::array();
  for (Index i = 0; i < a; ++i) {
    const double share =
        static_cast<std::size_t>(i) < variance.size() ? variance[static_cast<std::size_t>(i)] : 0;
    components.push_back({{"index", i}, {"share", share}, {"selected", selected(i)}});
  }
  j["components"] = components;

  const Frames& X = shown_locked();
  const auto strain = mesh::animation_strain(X, edges_, rest_lengths_);
  const double rms = mesh::rms_vertex_distance(X, d.motions[static_cast<std::size_t>(e.target)].X);
  j["result"] = {{"version", version_},
                 {"frames", X.cols()},
                 {"fps", d.motions[static_cast<std::size_t>(e.target)].fps},
                 {"compute_ms", compute_ms_},
                 {"max_strain", finite_or_null_guard(strain.max)},
                 {"mean_strain", finite_or_null_guard(strain.mean)},
                 {"rms_to_target_mm", finite_or_null_guard(1000 * rms)}};
  return j.dump();
}

ApiResponse Session::get(const std::string& resource) {
  std::lock_guard lock(mutex_);
  if (resource == "state") return {200, state_json_locked(), "application/json"};
  require_ready_locked();
  if (resource == "mesh") return mesh_locked();
  if (resource == "signals") return signals_locked();
  if (resource == "signals/edited") {
    return binary_response(encode_rows("CMXC", result_.edited_sources));
  }
  const std::string frames_prefix = "frames/";
  const std::string strain_prefix = "strain/";
  if (resource.rfind(frames_prefix, 0) == 0) return frames_locked(resource.substr(7));
  if (resource.rfind(strain_prefix, 0) == 0) return strain_locked(resource.substr(7));
  throw BadRequest("no such API resource: " + resource, 404);
}

ApiResponse Session::post(const std::string& resource, const std::string& body) {
  std::lock_guard lock(mutex_);
  if (resource == "params") {
    require_ready_locked();
    const std::size_t index = edit_index_json(body, edits_.size()).value_or(chosen_);
    const ViewParams next =
        apply_params_json(body, params_.at(index), decomposition_->component_count());
    resynthesize(index, next);
    chosen_ = index;  // only once the change is accepted
    return {200, state_json_locked(), "application/json"};
  }
  if (resource == "save") {
    require_ready_locked();
    return save_locked(body);
  }
  throw BadRequest("no such API resource: " + resource, 404);
}

Frames Session::result_positions() {
  std::lock_guard lock(mutex_);
  require_ready_locked();
  return shown_locked();
}

std::vector<synth::EditSpec> Session::current_edits() {
  std::lock_guard lock(mutex_);
  require_ready_locked();
  return edits_;
}

Frames Session::aligned_source_locked(std::size_t source) const {
  const synth::Decomposition& d = *decomposition_;
  const synth::EditSpec& e = edits_.at(chosen_);
  if (source >= e.sources.size()) {
    throw BadRequest("source " + std::to_string(source) + ": the edit has " +
                         std::to_string(e.sources.size()) + " source(s)",
                     404);
  }
  const synth::EditSource& s = e.sources[source];
  const Index target_frames = d.spans[static_cast<std::size_t>(e.target)].frames;
  const synth::FrameRange range = e.target_frames.resolved(target_frames);
  const auto refs = synth::map_frames(d, e.target, range, s, e.mapping);
  Frames out(d.data.rows(), target_frames);
  for (Index j = 0; j < target_frames; ++j) {
    const Index k = std::clamp<Index>(j - range.begin, 0, static_cast<Index>(refs.size()) - 1);
    const synth::ColumnRef ref = d.column_ref(refs[static_cast<std::size_t>(k)].col0);
    out.col(j) = d.motions[static_cast<std::size_t>(ref.motion)].X.col(ref.frame);
  }
  return out;
}

Frames Session::view_frames_locked(const std::string& which, const char* resource) const {
  const synth::EditSpec& e = edits_.at(chosen_);
  if (which == "result") return shown_locked();
  if (which == "target") return decomposition_->motions[static_cast<std::size_t>(e.target)].X;
  if (which == "source") return aligned_source_locked(0);
  // source/K: source K of the chosen edit (K decimal, at most 4 digits).
  const std::string prefix = "source/";
  if (which.rfind(prefix, 0) == 0 && which.size() > prefix.size() &&
      which.size() <= prefix.size() + 4 &&
      std::all_of(which.begin() + static_cast<std::ptrdiff_t>(prefix.size()), which.end(),
                  [](char c) { return c >= '0' && c <= '9'; })) {
    return aligned_source_locked(std::stoul(which.substr(prefix.size())));
  }
  throw BadRequest(std::string(resource) + ": unknown motion '" + which +
                       "' (expected result, target, source or source/K)",
                   404);
}

ApiResponse Session::frames_locked(const std::string& which) {
  return binary_response(encode_frames(view_frames_locked(which, "frames")));
}

ApiResponse Session::strain_locked(const std::string& which) {
  const Frames X = view_frames_locked(which, "strain");
  // Per vertex: the mean strain |l − l0| / l0 of its edges, every frame (rows = frames).
  const Index n = X.rows() / 3;
  Eigen::VectorXd degree = Eigen::VectorXd::Zero(n);
  for (Index k = 0; k < edges_.cols(); ++k) {
    degree(edges_(0, k)) += 1;
    degree(edges_(1, k)) += 1;
  }
  degree = degree.cwiseMax(1.0);
  Eigen::MatrixXd per_vertex = Eigen::MatrixXd::Zero(X.cols(), n);
  for (Index f = 0; f < X.cols(); ++f) {
    const Points V = frame_points(X, f);
    const Eigen::VectorXd s = mesh::edge_strain(V, edges_, rest_lengths_);
    for (Index k = 0; k < edges_.cols(); ++k) {
      per_vertex(f, edges_(0, k)) += s(k);
      per_vertex(f, edges_(1, k)) += s(k);
    }
    per_vertex.row(f).array() /= degree.transpose().array();
  }
  return binary_response(encode_rows("CMXS", per_vertex));
}

ApiResponse Session::signals_locked() const {
  return binary_response(encode_rows("CMXC", decomposition_->model.sources));
}

ApiResponse Session::mesh_locked() const {
  const auto& mesh = decomposition_->motions.front().mesh;
  std::vector<int> triangles(mesh.F.data(), mesh.F.data() + mesh.F.size());
  return json_response({{"vertices", mesh.V.cols()}, {"triangles", triangles}});
}

ApiResponse Session::save_locked(const std::string& body) {
  json j;
  try {
    j = json::parse(body);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    throw BadRequest(std::string("body is not JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("name") || !j["name"].is_string()) {
    throw BadRequest("name: expected {\"name\": \"file stem\"}");
  }
  for (const auto& [key, v] : j.items()) {
    if (key != "name" && key != "overwrite") {
      throw BadRequest(key + ": unknown key (expected name, overwrite)");
    }
    if (key == "overwrite" && !v.is_boolean()) throw BadRequest("overwrite: expected true/false");
  }
  const std::string name = j["name"].get<std::string>();
  if (!is_safe_file_stem(name)) {
    throw BadRequest("name: '" + name +
                     "' is not a plain file name (1–64 of A-Z a-z 0-9 _ - ., no '..')");
  }
  const bool overwrite = j.value("overwrite", false);
  fs::path dir = options_.save_dir;
  if (dir.empty()) {
    dir = recipe_.file.empty() ? fs::current_path() : fs::path(recipe_.file).parent_path();
    if (dir.empty()) dir = fs::current_path();
  }
  const fs::path recipe_path = dir / (name + ".toml");
  std::error_code ec;
  if (!recipe_.file.empty() && fs::equivalent(recipe_path, recipe_.file, ec)) {
    throw BadRequest("name: '" + name + ".toml' is the recipe being viewed; choose another name",
                     409);
  }

  // The saved recipe: the loaded one with every edit as shown (all sources, ranges, parameters,
  // solo / mute) and one output per edited motion: STEM.pc2 for the chosen edit's target, and
  // STEM.MOTION.pc2 for every other motion an edit changes (another edit's target, the mirror of
  // a symmetric swap), so nothing shown is lost.
  app::Recipe saved = recipe_;
  saved.edits = edits_;
  const int target = saved.edits.at(chosen_).target;
  std::vector<std::pair<int, fs::path>> caches = {{target, dir / (name + ".pc2")}};
  for (int m : result_.edited_motions) {  // result_ is the synthesis of edits_, as shown
    if (m == target) continue;
    std::string stem = saved.motions.at(static_cast<std::size_t>(m)).name;
    if (!is_safe_file_stem(name + "." + stem)) stem = "motion" + std::to_string(m);
    caches.emplace_back(m, dir / (name + "." + stem + ".pc2"));
  }
  if (!overwrite) {
    std::vector<fs::path> written_paths = {recipe_path};
    for (const auto& c : caches) written_paths.push_back(c.second);
    for (const fs::path& p : written_paths) {
      if (fs::exists(p)) {
        throw BadRequest(
            "name: " + p.filename().string() + " already exists (set overwrite to replace it)",
            409);
      }
    }
  }
  saved.outputs.clear();
  for (const auto& [m, path] : caches) {
    app::OutputSpec output;
    output.motion = saved.motions.at(static_cast<std::size_t>(m)).name;
    output.path = path.filename().string();  // relative to blend's --output-dir
    saved.outputs.push_back(output);
  }
  app::save_recipe(saved, recipe_path.string());

  // The caches, exactly as `clothmix blend` makes them: the saved recipe read back and its edits
  // run on the decomposition held (the same inputs and ICA that blend recomputes from the recipe).
  const app::Recipe reread = app::load_recipe(recipe_path.string());
  const synth::SynthesisResult synthesis = app::run_edits(reread, *decomposition_);
  json written = json::array();
  for (const auto& [m, path] : caches) {
    const mesh::Motion* result = synthesis.find(m);
    if (result == nullptr) throw InternalError("the saved recipe did not edit a motion it showed");
    io::write_motion(path.string(), *result);
    written.push_back(
        {{"motion", saved.motions.at(static_cast<std::size_t>(m)).name}, {"cache", path.string()}});
  }
  const Frames& shown = shown_locked();
  const double difference = (synthesis.find(target)->X - shown).cwiseAbs().maxCoeff();
  return json_response({{"recipe", recipe_path.string()},
                        {"cache", caches.front().second.string()},
                        {"caches", written},
                        {"max_difference_to_shown", difference}});
}

}  // namespace clothmix::server
