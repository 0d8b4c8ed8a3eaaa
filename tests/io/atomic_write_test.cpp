#include "clothmix/io/atomic_write.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "clothmix/core/error.hpp"
#include "clothmix/io/text_file.hpp"
#include "io_test_util.hpp"

namespace clothmix::io {
namespace {

using test::ScratchDir;
using ::testing::HasSubstr;

TEST(AtomicWrite, writes_the_whole_file) {
  ScratchDir dir;
  atomic_write(dir.file("out.bin"), [](std::ostream& out) { out << "hello"; });
  EXPECT_EQ(test::read_file(dir.file("out.bin")), "hello");
  EXPECT_EQ(dir.files(), std::vector<std::string>{"out.bin"});
}

TEST(AtomicWrite, leaves_nothing_when_the_writer_throws) {
  ScratchDir dir;
  EXPECT_THROW(atomic_write(dir.file("out.bin"),
                            [](std::ostream& out) {
                              out << "partial";
                              throw std::runtime_error("boom");
                            }),
               std::runtime_error);
  EXPECT_TRUE(dir.files().empty());
}

TEST(AtomicWrite, keeps_the_old_file_when_the_writer_throws) {
  ScratchDir dir;
  test::write_file(dir.file("out.bin"), "old");
  EXPECT_THROW(
      atomic_write(dir.file("out.bin"), [](std::ostream&) { throw InputError({}, "bad"); }),
      InputError);
  EXPECT_EQ(test::read_file(dir.file("out.bin")), "old");
  EXPECT_EQ(dir.files(), std::vector<std::string>{"out.bin"});
}

TEST(AtomicWrite, replaces_an_existing_file) {
  ScratchDir dir;
  test::write_file(dir.file("out.bin"), "old contents");
  atomic_write(dir.file("out.bin"), [](std::ostream& out) { out << "new"; });
  EXPECT_EQ(test::read_file(dir.file("out.bin")), "new");
}

TEST(AtomicWrite, reports_a_missing_directory_as_io_error) {
  ScratchDir dir;
  const auto msg = test::thrown_message<IoError>([&] {
    atomic_write(dir.file("no/such/dir/out.bin"), [](std::ostream& out) { out << "x"; });
  });
  EXPECT_THAT(msg, HasSubstr("out.bin"));
}

TEST(AtomicWrite, refuses_a_directory_as_target) {
  ScratchDir dir;
  EXPECT_THROW(atomic_write(dir.path().string(), [](std::ostream& out) { out << "x"; }), IoError);
}

TEST(ReadTextFile, returns_the_whole_content_and_names_a_missing_file) {
  ScratchDir dir;
  atomic_write(dir.file("scene.toml"), [](std::ostream& out) { out << "a = 1\nb = \"x\"\n"; });
  EXPECT_EQ(read_text_file(dir.file("scene.toml"), "scene file"), "a = 1\nb = \"x\"\n");
  try {
    read_text_file(dir.file("missing.toml"), "recipe");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.toml"));
    EXPECT_THAT(e.what(), HasSubstr("cannot open the recipe"));
  }
}

}  // namespace
}  // namespace clothmix::io
