#include "clothmix/io/toml_table.hpp"

#include <gtest/gtest.h>

namespace clothmix::io {
namespace {

const char* kDoc = R"(name = "flag"
fps = 24
scale = 0.5
on = true
origin = [1, 2.5, -3]

[solver]
iterations = 7
mode = "fast"
typo = 1
)";

/// The InputError thrown by `f`, so its location and text can be checked.
template <class F>
InputError error_of(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError thrown";
  return InputError({}, "none");
}

TEST(TomlTable, ReadsEachTypeWithDefaultsForAbsentKeys) {
  const toml::value doc = parse_toml(kDoc, "scene.toml");
  TomlTable top(doc, "", "scene.toml");
  EXPECT_EQ(top.string("name"), "flag");
  EXPECT_DOUBLE_EQ(top.number_or("fps", 1.0, 1, 100), 24.0);  // an integer reads as a number
  EXPECT_DOUBLE_EQ(*top.number("scale"), 0.5);
  EXPECT_EQ(top.boolean("on"), true);
  EXPECT_EQ(top.vec3_or("origin", Vec3::Zero()), Vec3(1, 2.5, -3));
  EXPECT_FALSE(top.number("absent").has_value());
  EXPECT_EQ(top.integer_or("absent_int", 5, 0, 10), 5);
  EXPECT_EQ(top.string_or("absent_str", "x"), "x");
  ASSERT_NE(top.table("solver"), nullptr);
  EXPECT_NO_THROW(top.finish("name, fps, scale, on, origin, solver"));
}

TEST(TomlTable, ErrorsNameTheFileLineAndKey) {
  const toml::value doc = parse_toml(kDoc, "scene.toml");
  TomlTable top(doc, "", "scene.toml");
  TomlTable solver(*top.table("solver"), "solver", "scene.toml");

  InputError range = error_of([&] { (void)solver.integer("iterations", 10, 20); });
  EXPECT_EQ(range.where().file, "scene.toml");
  EXPECT_EQ(range.where().key, "solver.iterations");
  EXPECT_EQ(range.where().line, 8);
  EXPECT_EQ(range.expected(), "an integer in [10, 20]");

  InputError type = error_of([&] { (void)top.number("name"); });
  EXPECT_EQ(type.where().line, 1);
  EXPECT_EQ(type.problem(), "name is a string");
  EXPECT_EQ(type.expected(), "a number");

  InputError vec = error_of([&] { (void)top.vec3("scale"); });
  EXPECT_EQ(vec.expected(), "an array of 3 numbers [x, y, z]");

  (void)solver.integer_or("iterations", 1, 0, 100);
  (void)solver.string("mode");
  InputError unknown = error_of([&] { solver.finish("iterations, mode"); });
  EXPECT_EQ(unknown.where().key, "solver.typo");
  EXPECT_EQ(unknown.where().line, 10);
  EXPECT_EQ(unknown.problem(), "unknown key 'solver.typo'");
  EXPECT_EQ(unknown.expected(), "one of: iterations, mode");
}

TEST(TomlTable, ChoiceReportsTheParsersMessageAtTheKey) {
  const toml::value doc = parse_toml(kDoc, "r.toml");
  TomlTable top(doc, "", "r.toml");
  TomlTable solver(*top.table("solver"), "solver", "r.toml");
  const auto parse = [](const std::string& s) -> int {
    if (s == "slow") return 1;
    throw UsageError("unknown mode '" + s + "'");
  };
  InputError e = error_of([&] { (void)solver.choice<int>("mode", parse); });
  EXPECT_EQ(e.where().key, "solver.mode");
  EXPECT_EQ(e.problem(), "unknown mode 'fast'");
}

TEST(TomlTable, SyntaxErrorsNameTheLine) {
  InputError e = error_of([] { (void)parse_toml("a = 1\nb = = 2\n", "bad.toml"); });
  EXPECT_EQ(e.where().file, "bad.toml");
  EXPECT_EQ(e.where().line, 2);
  EXPECT_EQ(e.expected(), "a valid TOML file");
  EXPECT_NE(e.problem().find("TOML syntax error"), std::string::npos) << e.problem();
}

TEST(TomlTable, ANonTableIsRejected) {
  const toml::value doc = parse_toml("x = 3\n", "t.toml");
  InputError e = error_of([&] { TomlTable t(doc.at("x"), "x", "t.toml"); });
  EXPECT_EQ(e.where().key, "x");
  EXPECT_EQ(e.expected(), "a table");
}

}  // namespace
}  // namespace clothmix::io
