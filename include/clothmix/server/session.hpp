#pragma once
// A mixing session behind `clothmix view`: one recipe, its motions decomposed once (in the
// background, with progress), its edits re-synthesised on the held decomposition whenever the
// page changes a parameter of one of them (app::run_edits, the code `clothmix blend` runs after
// decomposing, so what is shown is bit for bit what a saved recipe gives), and "save" through the
// same code (app::save_recipe + app::run_edits + io::write_motion). Thread-safe: every call takes
// the lock.
#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "clothmix/app/recipe.hpp"
#include "clothmix/server/protocol.hpp"
#include "clothmix/server/server.hpp"
#include "clothmix/synth/reconstruct.hpp"

namespace clothmix::server {

struct SessionOptions {
  /// Directory "save" writes into (NAME.toml + NAME.pc2); empty = the recipe's directory.
  std::filesystem::path save_dir;
  /// Progress of the background load, also reported to the page (may be empty).
  ProgressCallback progress;
};

class Session : public ViewBackend {
 public:
  /// Takes a loaded recipe (app::load_recipe). It must have at least one edit. Nothing is
  /// computed until start().
  Session(app::Recipe recipe, SessionOptions options = {});
  /// Uses motions already resolved and decomposed (tests, or a caller that has them).
  Session(app::Recipe recipe, std::shared_ptr<const synth::Decomposition> decomposition,
          SessionOptions options = {});
  ~Session() override;
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Resolves the motions and decomposes them on a background thread (status "loading" until
  /// done); returns at once. With a decomposition given, prepares the first result synchronously.
  void start();
  /// Blocks until loading has finished (ready or error). Returns true when ready.
  bool wait_ready();

  ApiResponse get(const std::string& resource) override;
  ApiResponse post(const std::string& resource, const std::string& body) override;

  /// The result shown now (target motion of the chosen edit), 3N × F. Throws BadRequest(503)
  /// while loading.
  Frames result_positions();
  /// The edits synthesised now (solo / mute in their selections), as a saved recipe holds them.
  std::vector<synth::EditSpec> current_edits();

 private:
  void load();                                                     // background thread body
  void prepare(std::shared_ptr<const synth::Decomposition> d);     // under lock
  void resynthesize(std::size_t index, const ViewParams& params);  // under lock
  synth::SynthesisResult synthesize_edits(const synth::Decomposition& d,
                                          const std::vector<synth::EditSpec>& edits) const;
  const Frames& shown_locked() const;  // under lock: the result of the chosen edit's target
  std::size_t plan_of_edit_locked(std::size_t edit) const;
  std::string state_json_locked() const;
  void require_ready_locked() const;
  Frames view_frames_locked(const std::string& which, const char* resource) const;
  ApiResponse frames_locked(const std::string& which);
  ApiResponse strain_locked(const std::string& which);
  ApiResponse signals_locked() const;
  ApiResponse mesh_locked() const;
  ApiResponse save_locked(const std::string& body);
  Frames aligned_source_locked(std::size_t source) const;

  app::Recipe recipe_;
  SessionOptions options_;
  mutable std::mutex mutex_;
  std::thread loader_;
  std::atomic<bool> cancel_{false};
  enum class Status { Idle, Loading, Ready, Failed } status_ = Status::Idle;
  ProgressEvent progress_;
  std::string error_;
  std::shared_ptr<const synth::Decomposition> decomposition_;
  std::vector<synth::EditSpec> edits_;  ///< the recipe's edits as shown (effective_edit of params_)
  synth::SynthesisResult result_;       ///< of edits_
  std::vector<ViewParams> params_;      ///< per edit, what the page controls
  std::size_t chosen_ = 0;              ///< the edit the page shows and changes
  std::int64_t version_ = 0;
  double compute_ms_ = 0;
  Eigen::Matrix2Xi edges_;
  Eigen::VectorXd rest_lengths_;
};

}  // namespace clothmix::server
