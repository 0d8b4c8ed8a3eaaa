#pragma once
// Private helpers for the binary readers: whole-stream reads that never trust a header count, and
// endian-aware loads and stores.
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

namespace clothmix::io::detail {

/// Opens `path` for binary reading; throws IoError when it cannot.
std::ifstream open_binary(const std::string& path);

/// Reads everything left in `in`, growing the buffer only as data arrives (so a lying header
/// cannot make a reader allocate). Throws IoError naming `name` on a stream failure.
std::vector<char> read_all(std::istream& in, const std::string& name);

/// Lowercase extension of `path` including the dot (".pc2"), or "".
std::string extension(const std::string& path);

template <typename T>
T load(const char* p, std::endian order) {
  static_assert(std::is_trivially_copyable_v<T> &&
                (sizeof(T) == 4 || sizeof(T) == 8 || sizeof(T) == 2 || sizeof(T) == 1));
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (order != std::endian::native) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <typename T>
void store(std::ostream& out, T value, std::endian order) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (order != std::endian::native) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  out.write(reinterpret_cast<const char*>(b), sizeof(T));
}

/// Writes `count` float32 values, converting the byte order when needed.
void store_floats(std::ostream& out, const float* data, std::size_t count, std::endian order);

}  // namespace clothmix::io::detail
