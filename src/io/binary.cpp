#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>

#include "clothmix/core/error.hpp"
#include "io/detail/binary.hpp"

namespace clothmix::io::detail {

std::ifstream open_binary(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(path, "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw IoError(path,
                  std::filesystem::exists(path, ec) ? "cannot open for reading" : "no such file");
  }
  return in;
}

std::vector<char> read_all(std::istream& in, const std::string& name) {
  std::vector<char> data;
  constexpr std::size_t kChunk = 1 << 20;
  std::size_t used = 0;
  while (in) {
    data.resize(used + kChunk);
    in.read(data.data() + used, static_cast<std::streamsize>(kChunk));
    used += static_cast<std::size_t>(in.gcount());
  }
  if (in.bad()) throw IoError(name, "read failed");
  data.resize(used);
  data.shrink_to_fit();
  return data;
}

std::string extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void store_floats(std::ostream& out, const float* data, std::size_t count, std::endian order) {
  if (order == std::endian::native) {
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(count * 4));
    return;
  }
  std::vector<char> buf(count * 4);
  for (std::size_t i = 0; i < count; ++i) {
    unsigned char b[4];
    std::memcpy(b, data + i, 4);
    buf[4 * i + 0] = static_cast<char>(b[3]);
    buf[4 * i + 1] = static_cast<char>(b[2]);
    buf[4 * i + 2] = static_cast<char>(b[1]);
    buf[4 * i + 3] = static_cast<char>(b[0]);
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

}  // namespace clothmix::io::detail
