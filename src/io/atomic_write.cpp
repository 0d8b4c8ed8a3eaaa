#include "clothmix/io/atomic_write.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <system_error>

#include "clothmix/core/error.hpp"

namespace clothmix::io {

namespace fs = std::filesystem;

namespace {

// Creates a new, empty file beside `target` (exclusively, honouring the umask) and returns its
// path.
fs::path create_temporary(const fs::path& target) {
  std::random_device entropy;
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  for (int attempt = 0; attempt < 100; ++attempt) {
    const auto tag = std::to_string(entropy()) + std::to_string(::getpid());
    const fs::path tmp = dir / ("." + target.filename().string() + ".tmp-" + tag);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return tmp;
    }
    if (errno != EEXIST) {
      throw IoError(target.string(), std::string("cannot create a temporary file in '") +
                                         dir.string() + "': " + std::strerror(errno));
    }
  }
  throw IoError(target.string(), "cannot find a free temporary file name");
}

}  // namespace

void atomic_write(const std::string& path, const std::function<void(std::ostream&)>& write) {
  if (path.empty()) throw IoError(path, "empty output path");
  const fs::path target(path);
  std::error_code ec;
  if (fs::is_directory(target, ec)) throw IoError(path, "is a directory");
  const fs::path tmp = create_temporary(target);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw IoError(path, "cannot open a temporary file for writing");
      out.exceptions(std::ios::badbit);
      write(out);
      out.flush();
      if (!out) throw IoError(path, "write failed (disk full?)");
      out.close();
      if (out.fail()) throw IoError(path, "closing the file failed");
    }
    fs::rename(tmp, target, ec);
    if (ec) throw IoError(path, "cannot rename the temporary file into place: " + ec.message());
  } catch (const std::ios_base::failure& e) {
    fs::remove(tmp, ec);
    throw IoError(path, std::string("write failed: ") + e.what());
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
}

}  // namespace clothmix::io
