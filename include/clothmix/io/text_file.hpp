#pragma once
// Reading a whole text file (scenes, recipes) with errors that name the file.
#include <string>

namespace clothmix::io {

/// The whole content of the file at `path`, read in binary mode. Throws IoError naming `path`
/// ("cannot open the WHAT" / "cannot read the WHAT") when it cannot be opened or read.
std::string read_text_file(const std::string& path, const std::string& what);

}  // namespace clothmix::io
