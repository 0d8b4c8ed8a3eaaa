#pragma once
// Writing without partial output: everything goes to a temporary file beside the target, which is
// renamed over the target only when the writer finished; on any failure it is removed.
#include <functional>
#include <ostream>
#include <string>

namespace clothmix::io {

/// Calls `write` with a binary stream to a temporary file in the directory of `path`, then renames
/// it to `path`. Throws IoError (naming `path`) when the file cannot be created, written or
/// renamed; rethrows whatever `write` throws. Either way no temporary or partial file remains.
void atomic_write(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace clothmix::io
