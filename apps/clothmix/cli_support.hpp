#pragma once
// Shared pieces of the CLI: global flags, exit codes, and a progress printer.
#include <chrono>
#include <functional>
#include <string>

#include "clothmix/core/progress.hpp"

namespace clothmix::cli {

/// Process exit codes (docs/cli.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,      ///< an internal error (a bug): please report it
  kExitUsage = 2,        ///< bad command line or options that do not fit together
  kExitInput = 3,        ///< an input file or scene/recipe is malformed or inconsistent
  kExitIo = 4,           ///< a file could not be read or written
  kExitDiverged = 5,     ///< the simulation diverged
  kExitCancelled = 130,  ///< stopped by the user
};

struct GlobalOptions {
  bool quiet = false;    ///< no progress output
  bool verbose = false;  ///< more detail on stderr
};

/// A progress printer for stderr: a redrawn bar on a terminal, a line at most every 2 s
/// otherwise (pipelines and CI logs), nothing when quiet.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(const GlobalOptions& global);
  ~ProgressPrinter();
  ProgressPrinter(const ProgressPrinter&) = delete;
  ProgressPrinter& operator=(const ProgressPrinter&) = delete;

  /// A callback for options structs; always returns true.
  ProgressCallback callback();
  /// Ends the current bar line.
  void finish();

 private:
  void print(const ProgressEvent& event);
  bool quiet_;
  bool tty_;
  bool open_line_ = false;
  std::string last_stage_;
  std::chrono::steady_clock::time_point last_print_{};
};

/// Runs `body`, mapping clothmix exceptions to an exit code and a one-line message on stderr.
int run_guarded(const std::string& command, const std::function<void()>& body);

/// Thrown out of a sub-command callback to make main() return `code`.
struct ExitRequest {
  int code;
};

/// For sub-command callbacks: run_guarded, then throw ExitRequest when the code is not 0.
void run_command(const std::string& command, const std::function<void()>& body);

}  // namespace clothmix::cli
