#include "clothmix/core/error.hpp"

#include <string>

#include "clothmix/core/assert.hpp"

namespace clothmix {

std::string format_location(const Location& where) {
  std::string out;
  if (!where.file.empty()) {
    out += where.file;
    if (where.line) out += ":" + std::to_string(*where.line);
    out += ": ";
  } else if (where.line) {
    out += "line " + std::to_string(*where.line) + ": ";
  }
  if (where.frame) out += "frame " + std::to_string(*where.frame) + ": ";
  if (!where.key.empty()) out += "key '" + where.key + "': ";
  return out;
}

namespace {
std::string input_message(const Location& where, const std::string& what,
                          const std::string& expected) {
  std::string msg = format_location(where) + what;
  if (!expected.empty()) msg += " (expected " + expected + ")";
  return msg;
}
}  // namespace

InputError::InputError(Location where, std::string what, std::string expected)
    : Error(input_message(where, what, expected)),
      where_(std::move(where)),
      problem_(std::move(what)),
      expected_(std::move(expected)) {}

IoError::IoError(std::string path, std::string what)
    : Error(path + ": " + what), path_(std::move(path)) {}

SimulationDiverged::SimulationDiverged(std::int64_t frame, std::string cause)
    : Error("simulation diverged at frame " + std::to_string(frame) + ": " + cause),
      frame_(frame),
      cause_(std::move(cause)) {}

namespace detail {
void assert_failed(const char* cond, const char* file, int line, const std::string& msg) {
  throw InternalError(std::string(file) + ":" + std::to_string(line) + ": internal check '" + cond +
                      "' failed: " + msg);
}
}  // namespace detail

}  // namespace clothmix
