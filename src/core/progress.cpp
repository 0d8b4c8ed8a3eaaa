#include "clothmix/core/progress.hpp"

#include "clothmix/core/error.hpp"

namespace clothmix {

void report_progress(const ProgressCallback& cb, const ProgressEvent& event) {
  if (cb && !cb(event)) throw Cancelled();
}

}  // namespace clothmix
