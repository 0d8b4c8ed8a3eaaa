#pragma once
// The exception hierarchy at clothmix's boundaries. Bad input and I/O failures throw; numerical
// outcomes that are not errors (iterations, convergence, residuals) come back in report structs.
// The CLI maps each type to an exit code (docs/cli.md); bindings map them to Python exceptions.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace clothmix {

/// Base of every clothmix error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where in an input a problem was found: a file, and optionally a line, a frame or a key.
struct Location {
  std::string file;  ///< path as given by the user (may be empty for in-memory data)
  std::optional<std::int64_t> line;   ///< 1-based line of a text file
  std::optional<std::int64_t> frame;  ///< 0-based frame of an animation
  std::string key;                    ///< key of a scene/recipe file, e.g. "material.density"
};

/// Input that does not have the expected form or content. The message reads
/// "FILE:LINE: frame F: key K: WHAT (expected EXPECTED)" with the parts that are known.
class InputError : public Error {
 public:
  InputError(Location where, std::string what, std::string expected = {});
  const Location& where() const noexcept { return where_; }
  const std::string& problem() const noexcept { return problem_; }
  const std::string& expected() const noexcept { return expected_; }

 private:
  Location where_;
  std::string problem_;
  std::string expected_;
};

/// An input whose binary or text format is wrong (bad magic, truncated payload, size mismatch).
class FormatError : public InputError {
 public:
  using InputError::InputError;
};

/// A file could not be opened, read, written or renamed.
class IoError : public Error {
 public:
  IoError(std::string path, std::string what);
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

/// Options or arguments that make no sense together (e.g. more components than the data rank).
class UsageError : public Error {
 public:
  using Error::Error;
};

/// A simulation that cannot go on: NaN, energy blow-up, a step size below the floor.
class SimulationDiverged : public Error {
 public:
  SimulationDiverged(std::int64_t frame, std::string cause);
  std::int64_t frame() const noexcept { return frame_; }
  const std::string& cause() const noexcept { return cause_; }

 private:
  std::int64_t frame_;
  std::string cause_;
};

/// Work stopped because the progress callback asked for it.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

/// An internal invariant did not hold: a bug in clothmix, not in the input.
class InternalError : public Error {
 public:
  using Error::Error;
};

/// Formats "FILE:LINE: frame F: key K: " for the parts of `where` that are set.
std::string format_location(const Location& where);

}  // namespace clothmix
