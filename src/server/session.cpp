// A mixing session behind `clothmix view` (docs/viewer.md): load + decompose once in the
// background, re-synthesise edit 0 with a synth::Mixer on every parameter change, save through
// the code of `clothmix blend`.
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

// The page's starting parameters from the recipe's edit 0, ranges resolved against the motions;
// a recipe selection of chosen components becomes solo.
ViewParams initial_params(const synth::EditSpec& spec, const synth::Decomposition& d) {
  ViewParams p;
  p.edit = spec;
  const auto frames = [&](int motion) {
    return d.spans.at(static_cast<std::size_t>(motion)).frames;
  };
  p.edit.target_frames = spec.target_frames.resolved(frames(spec.target));
  for (auto& s : p.edit.sources) s.frames = s.frames.resolved(frames(s.motion));
  if (spec.selection.mode == synth::SelectionMode::Components) {
    p.solo = spec.selection.components;
    std::sort(p.solo.begin(), p.solo.end());
    p.solo.erase(std::unique(p.solo.begin(), p.solo.end()), p.solo.end());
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
  std::vector<synth::EditSpec> edits = recipe_.edits;
  ViewParams params = initial_params(recipe_.edits.front(), *d);
  edits.front() = effective_edit(params, d->component_count());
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
  const int target = edits_.front().target;
  const mesh::Motion* m = result_.find(target);
  return m != nullptr ? m->X : decomposition_->motions[static_cast<std::size_t>(target)].X;
}

void Session::resynthesize(const ViewParams& params) {
  std::vector<synth::EditSpec> edits = edits_;
  edits.front() = effective_edit(params, decomposition_->component_count());
  const auto t0 = std::chrono::steady_clock::now();
  // Throws (InputError / UsageError naming the key) before anything is replaced.
  synth::SynthesisResult result = synthesize_edits(*decomposition_, edits);
  const auto t1 = std::chrono::steady_clock::now();
  edits_ = std::move(edits);
  result_ = std::move(result);
  params_ = params;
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
  const synth::EditSpec& e = edits_.front();
  j["status"] = "ready";
  j["recipe"] = fs::path(recipe_.file).filename().string();
  j["edit_count"] = edits_.size();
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
  j["params"] = json::parse(params_to_json(params_));
  const synth::Weights w =
      result_.plans.empty() ? synth::resolve_weights(e) : result_.plans.front().weights;
  j["weights"] = {{"alpha", w.alpha}, {"beta", w.beta}};

  // Per component: share of the variance, and the fraction of edited frames that mix it.
  const Index a = d.component_count();
  Eigen::VectorXd selected = Eigen::VectorXd::Zero(a);
  if (!result_.plans.empty()) {
    const synth::EditPlan& plan = result_.plans.front();
    Eigen::MatrixXd q = Eigen::MatrixXd::Zero(a, static_cast<Index>(plan.columns.size()));
    for (const auto& qk : plan.q) {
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
    const ViewParams next = apply_params_json(body, params_, decomposition_->component_count());
    resynthesize(next);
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

Frames Session::aligned_source_locked(std::size_t source) const {
  const synth::Decomposition& d = *decomposition_;
  const synth::EditSpec& e = edits_.front();
  const synth::EditSource& s = e.sources.at(source);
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

ApiResponse Session::frames_locked(const std::string& which) {
  const synth::EditSpec& e = edits_.front();
  if (which == "result") return binary_response(encode_frames(shown_locked()));
  if (which == "target") {
    return binary_response(
        encode_frames(decomposition_->motions[static_cast<std::size_t>(e.target)].X));
  }
  if (which == "source") return binary_response(encode_frames(aligned_source_locked(0)));
  throw BadRequest("frames: unknown motion '" + which + "' (expected result, target or source)",
                   404);
}

ApiResponse Session::strain_locked(const std::string& which) {
  const synth::EditSpec& e = edits_.front();
  Frames X;
  if (which == "result") {
    X = shown_locked();
  } else if (which == "target") {
    X = decomposition_->motions[static_cast<std::size_t>(e.target)].X;
  } else if (which == "source") {
    X = aligned_source_locked(0);
  } else {
    throw BadRequest("strain: unknown motion '" + which + "' (expected result, target or source)",
                     404);
  }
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
  const fs::path cache_path = dir / (name + ".pc2");
  std::error_code ec;
  if (!recipe_.file.empty() && fs::equivalent(recipe_path, recipe_.file, ec)) {
    throw BadRequest("name: '" + name + ".toml' is the recipe being viewed; choose another name",
                     409);
  }
  if (!overwrite && (fs::exists(recipe_path) || fs::exists(cache_path))) {
    throw BadRequest("name: " + recipe_path.filename().string() + " or " +
                         cache_path.filename().string() +
                         " already exists (set overwrite to replace it)",
                     409);
  }

  // The saved recipe: the loaded one with edit 0 as shown and one output, the result's cache.
  app::Recipe saved = recipe_;
  const Index a = decomposition_->component_count();
  saved.edits.front() = effective_edit(params_, a);
  const int target = saved.edits.front().target;
  app::OutputSpec output;
  output.motion = saved.motions.at(static_cast<std::size_t>(target)).name;
  output.path = cache_path.filename().string();  // relative to blend's --output-dir
  saved.outputs = {output};
  app::save_recipe(saved, recipe_path.string());

  // The cache, exactly as `clothmix blend` makes it: the saved recipe read back and its edits run
  // on the decomposition held (the same inputs and ICA that blend recomputes from the recipe).
  const app::Recipe reread = app::load_recipe(recipe_path.string());
  const synth::SynthesisResult synthesis = app::run_edits(reread, *decomposition_);
  const mesh::Motion* result = synthesis.find(target);
  if (result == nullptr) throw InternalError("the saved recipe did not edit its target motion");
  io::write_motion(cache_path.string(), *result);
  const Frames& shown = shown_locked();
  const double difference = (result->X - shown).cwiseAbs().maxCoeff();
  return json_response({{"recipe", recipe_path.string()},
                        {"cache", cache_path.string()},
                        {"max_difference_to_shown", difference}});
}

}  // namespace clothmix::server
