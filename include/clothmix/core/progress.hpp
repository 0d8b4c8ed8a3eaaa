#pragma once
// Progress reporting and cancellation, passed in options structs (no global state). The CLI
// prints a progress bar from it, the server streams it, and returning false asks the work to stop
// (it then throws clothmix::Cancelled at the next safe point).
#include <functional>
#include <string>

namespace clothmix {

struct ProgressEvent {
  std::string stage;    ///< short name of the current stage, e.g. "simulate", "whiten", "fastica"
  double fraction = 0;  ///< 0..1 within the stage (best estimate)
  std::string detail;   ///< one line for humans, e.g. "frame 12/120, 3 steps, 41 CG its"
};

/// Return true to continue, false to cancel.
using ProgressCallback = std::function<bool(const ProgressEvent&)>;

/// Calls `cb` if set; throws Cancelled when it returns false.
void report_progress(const ProgressCallback& cb, const ProgressEvent& event);

}  // namespace clothmix
