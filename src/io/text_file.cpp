#include "clothmix/io/text_file.hpp"

#include <fstream>
#include <sstream>

#include "clothmix/core/error.hpp"

namespace clothmix::io {

std::string read_text_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open the " + what);
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError(path, "cannot read the " + what);
  return text.str();
}

}  // namespace clothmix::io
