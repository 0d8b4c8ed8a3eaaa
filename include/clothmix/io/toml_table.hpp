#pragma once
// Reading TOML documents (scenes, recipes) with errors that name the file, the line and the key,
// and that reject unknown keys. One reader serves every TOML format of the project.
#include <cmath>
#include <cstdint>
#include <optional>
#include <set>
#include <string>

#include <toml.hpp>

#include "clothmix/core/error.hpp"
#include "clothmix/core/types.hpp"

namespace clothmix::io {

/// Parses a whole TOML document. A syntax error becomes an InputError naming `file` and the
/// line ("TOML syntax error: …", expected "a valid TOML file").
toml::value parse_toml(const std::string& text, const std::string& file);

/// The TOML type of `v` in words ("integer", "table", …), for messages.
std::string toml_type_name(const toml::value& v);

/// Reads the keys of one TOML table. Every read marks its key as used; finish() then rejects the
/// keys that were never read, so a misspelt key is an error, not a silent default. Errors are
/// InputError with Location{file, line of the value (or of the table), key "prefix.key"}.
///
/// Two forms per type: `number(k)` gives std::nullopt when the key is absent, `number_or(k, def)`
/// the default. Ranges are inclusive; a value outside is an error naming the range.
class TomlTable {
 public:
  /// `v` must be a table (else an error naming `prefix`); `prefix` is the dotted path of the
  /// table in the document ("" for the root), `file` the document's name for messages.
  TomlTable(const toml::value& v, std::string prefix, std::string file);

  /// "prefix.k", or "k" at the root.
  std::string key(const std::string& k) const;
  const std::string& prefix() const { return prefix_; }
  const std::string& file() const { return file_; }

  /// Throws an InputError at the line of `at`, naming `full_key`.
  [[noreturn]] void fail_at(const toml::value& at, const std::string& full_key,
                            const std::string& what, const std::string& expected) const;
  /// Throws an InputError for key `k` of this table, at its value's line (or the table's).
  [[noreturn]] void fail(const std::string& k, const std::string& what,
                         const std::string& expected) const;
  /// The same at the line of `at` (the table's line when `at` is nullptr).
  [[noreturn]] void fail(const std::string& k, const toml::value* at, const std::string& what,
                         const std::string& expected) const;

  /// The value of `k`, or nullptr; peek() does not mark the key as used, find() does.
  const toml::value* peek(const std::string& k) const;
  const toml::value* find(const std::string& k);
  bool has(const std::string& k) const { return peek(k) != nullptr; }

  /// An integer or floating value, finite and in [lo, hi].
  std::optional<double> number(const std::string& k, double lo = -HUGE_VAL, double hi = HUGE_VAL);
  double number_or(const std::string& k, double def, double lo = -HUGE_VAL, double hi = HUGE_VAL);
  /// `x` (an element of key `k`, e.g. of an array) as a number in [lo, hi].
  double to_number(const std::string& k, const toml::value& x, double lo = -HUGE_VAL,
                   double hi = HUGE_VAL) const;

  std::optional<std::int64_t> integer(const std::string& k, std::int64_t lo, std::int64_t hi);
  std::int64_t integer_or(const std::string& k, std::int64_t def, std::int64_t lo, std::int64_t hi);

  std::optional<bool> boolean(const std::string& k);
  bool boolean_or(const std::string& k, bool def);

  std::optional<std::string> string(const std::string& k);
  std::string string_or(const std::string& k, const std::string& def);

  /// An array of three numbers [x, y, z].
  std::optional<Vec3> vec3(const std::string& k);
  Vec3 vec3_or(const std::string& k, const Vec3& def);
  Vec3 to_vec3(const std::string& k, const toml::value& x) const;

  /// A string turned into T by `parse`, which throws UsageError for unknown values; the error
  /// is reported at the key's line.
  template <class T, class F>
  std::optional<T> choice(const std::string& k, F parse) {
    const auto s = string(k);
    if (!s) return std::nullopt;
    try {
      return parse(*s);
    } catch (const UsageError& e) {
      fail(k, e.what(), "");
    }
  }

  /// A sub-table (nullptr when absent; an error when `k` is not a table).
  const toml::value* table(const std::string& k);
  /// An array (nullptr when absent; an error naming `expected` when `k` is not an array).
  const toml::array* array(const std::string& k, const std::string& expected = "an array");

  /// Rejects every key that was not read, naming the first (sorted) one and `allowed`.
  void finish(const std::string& allowed) const;

 private:
  [[noreturn]] void wrong_type(const std::string& k, const toml::value& x,
                               const std::string& expected) const;

  const toml::value& v_;
  std::string prefix_;
  std::string file_;
  std::set<std::string> used_;
};

}  // namespace clothmix::io
