#include "clothmix/io/toml_table.hpp"

#include <algorithm>
#include <sstream>
#include <vector>

#include <fmt/format.h>

namespace clothmix::io {

toml::value parse_toml(const std::string& text, const std::string& file) {
  try {
    std::istringstream in(text);
    return toml::parse(in, file);
  } catch (const toml::syntax_error& e) {
    Location loc{.file = file};
    if (e.location().line() > 0) loc.line = e.location().line();
    // toml11 formats a multi-line report; keep its first line without the "[error] " tag.
    std::string msg = e.what();
    msg = msg.substr(0, msg.find('\n'));
    if (msg.rfind("[error] ", 0) == 0) msg = msg.substr(8);
    throw InputError(loc, "TOML syntax error: " + msg, "a valid TOML file");
  } catch (const toml::exception& e) {
    throw InputError({.file = file}, std::string("TOML error: ") + e.what(), "a valid TOML file");
  }
}

std::string toml_type_name(const toml::value& v) { return toml::stringize(v.type()); }

TomlTable::TomlTable(const toml::value& v, std::string prefix, std::string file)
    : v_(v), prefix_(std::move(prefix)), file_(std::move(file)) {
  if (!v_.is_table())
    fail_at(v_, prefix_,
            (prefix_.empty() ? "the document" : prefix_) + " is a " + toml_type_name(v_),
            "a table");
}

std::string TomlTable::key(const std::string& k) const {
  return prefix_.empty() ? k : prefix_ + "." + k;
}

void TomlTable::fail_at(const toml::value& at, const std::string& full_key, const std::string& what,
                        const std::string& expected) const {
  Location loc{.file = file_, .key = full_key};
  if (at.location().line() > 0) loc.line = at.location().line();
  throw InputError(loc, what, expected);
}

void TomlTable::fail(const std::string& k, const std::string& what,
                     const std::string& expected) const {
  const toml::value* at = peek(k);
  fail_at(at ? *at : v_, key(k), what, expected);
}

void TomlTable::fail(const std::string& k, const toml::value* at, const std::string& what,
                     const std::string& expected) const {
  fail_at(at ? *at : v_, key(k), what, expected);
}

void TomlTable::wrong_type(const std::string& k, const toml::value& x,
                           const std::string& expected) const {
  fail_at(x, key(k), key(k) + " is a " + toml_type_name(x), expected);
}

const toml::value* TomlTable::peek(const std::string& k) const {
  const auto& t = v_.as_table();
  const auto it = t.find(k);
  return it == t.end() ? nullptr : &it->second;
}

const toml::value* TomlTable::find(const std::string& k) {
  used_.insert(k);
  return peek(k);
}

double TomlTable::to_number(const std::string& k, const toml::value& x, double lo,
                            double hi) const {
  double d = 0;
  if (x.is_integer())
    d = static_cast<double>(x.as_integer());
  else if (x.is_floating())
    d = x.as_floating();
  else
    wrong_type(k, x, "a number");
  if (!std::isfinite(d) || d < lo || d > hi)
    fail_at(x, key(k), fmt::format("{} = {} is out of range", key(k), d),
            fmt::format("a number in [{}, {}]", lo, hi));
  return d;
}

std::optional<double> TomlTable::number(const std::string& k, double lo, double hi) {
  const toml::value* x = find(k);
  if (!x) return std::nullopt;
  return to_number(k, *x, lo, hi);
}

double TomlTable::number_or(const std::string& k, double def, double lo, double hi) {
  return number(k, lo, hi).value_or(def);
}

std::optional<std::int64_t> TomlTable::integer(const std::string& k, std::int64_t lo,
                                               std::int64_t hi) {
  const toml::value* x = find(k);
  if (!x) return std::nullopt;
  if (!x->is_integer()) wrong_type(k, *x, "an integer");
  const std::int64_t i = x->as_integer();
  if (i < lo || i > hi)
    fail_at(*x, key(k), fmt::format("{} = {} is out of range", key(k), i),
            fmt::format("an integer in [{}, {}]", lo, hi));
  return i;
}

std::int64_t TomlTable::integer_or(const std::string& k, std::int64_t def, std::int64_t lo,
                                   std::int64_t hi) {
  return integer(k, lo, hi).value_or(def);
}

std::optional<bool> TomlTable::boolean(const std::string& k) {
  const toml::value* x = find(k);
  if (!x) return std::nullopt;
  if (!x->is_boolean()) wrong_type(k, *x, "true or false");
  return x->as_boolean();
}

bool TomlTable::boolean_or(const std::string& k, bool def) { return boolean(k).value_or(def); }

std::optional<std::string> TomlTable::string(const std::string& k) {
  const toml::value* x = find(k);
  if (!x) return std::nullopt;
  if (!x->is_string()) wrong_type(k, *x, "a string");
  return x->as_string().str;
}

std::string TomlTable::string_or(const std::string& k, const std::string& def) {
  return string(k).value_or(def);
}

Vec3 TomlTable::to_vec3(const std::string& k, const toml::value& x) const {
  if (!x.is_array() || x.as_array().size() != 3)
    fail_at(x, key(k), key(k) + " is not a 3-vector", "an array of 3 numbers [x, y, z]");
  Vec3 r;
  for (int i = 0; i < 3; ++i) r(i) = to_number(k, x.as_array()[static_cast<std::size_t>(i)]);
  return r;
}

std::optional<Vec3> TomlTable::vec3(const std::string& k) {
  const toml::value* x = find(k);
  if (!x) return std::nullopt;
  return to_vec3(k, *x);
}

Vec3 TomlTable::vec3_or(const std::string& k, const Vec3& def) { return vec3(k).value_or(def); }

const toml::value* TomlTable::table(const std::string& k) {
  const toml::value* x = find(k);
  if (x && !x->is_table()) wrong_type(k, *x, "a table");
  return x;
}

const toml::array* TomlTable::array(const std::string& k, const std::string& expected) {
  const toml::value* x = find(k);
  if (!x) return nullptr;
  if (!x->is_array()) wrong_type(k, *x, expected);
  return &x->as_array();
}

void TomlTable::finish(const std::string& allowed) const {
  std::vector<std::string> unknown;
  for (const auto& [k, val] : v_.as_table())
    if (!used_.count(k)) unknown.push_back(k);
  if (unknown.empty()) return;
  std::sort(unknown.begin(), unknown.end());
  fail(unknown.front(), "unknown key '" + key(unknown.front()) + "'", "one of: " + allowed);
}

}  // namespace clothmix::io
