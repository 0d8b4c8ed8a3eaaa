// Path safety and helpers of the viewer's static file serving (static_files.hpp).
#include "clothmix/server/static_files.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "clothmix/server/server.hpp"
#include "server_test_util.hpp"

namespace clothmix::server {
namespace {

namespace fs = std::filesystem;

class StaticFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::TempDir("static_files");
    root_ = dir_.path() / "page";
    fs::create_directories(root_ / "assets");
    test::write_file(root_ / "index.html", "<html>index</html>");
    test::write_file(root_ / "assets" / "app.js", "console.log(1)");
    test::write_file(dir_.path() / "secret.txt", "secret");
  }
  test::TempDir dir_;
  fs::path root_;
};

TEST_F(StaticFiles, root_and_trailing_slash_map_to_index) {
  EXPECT_EQ(resolve_static_path(root_, "/"), fs::canonical(root_ / "index.html"));
  EXPECT_EQ(resolve_static_path(root_, "/index.html"), fs::canonical(root_ / "index.html"));
  EXPECT_EQ(resolve_static_path(root_, "/assets/app.js"),
            fs::canonical(root_ / "assets" / "app.js"));
}

TEST_F(StaticFiles, query_string_is_ignored) {
  EXPECT_EQ(resolve_static_path(root_, "/assets/app.js?v=2"),
            fs::canonical(root_ / "assets" / "app.js"));
}

TEST_F(StaticFiles, percent_encoded_names_are_decoded_once) {
  EXPECT_EQ(resolve_static_path(root_, "/assets/%61pp.js"),
            fs::canonical(root_ / "assets" / "app.js"));
}

TEST_F(StaticFiles, refuses_dot_dot_in_every_encoding) {
  for (const char* path :
       {"/../secret.txt", "/assets/../../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E/secret.txt",
        "/.%2e/secret.txt", "/..%2fsecret.txt", "/..%2Fsecret.txt", "/%252e%252e/secret.txt",
        "/%25%32%65%25%32%65/secret.txt", "/assets/..", "/./index.html", "/assets/%2e/app.js"}) {
    EXPECT_EQ(resolve_static_path(root_, path), std::nullopt) << path;
  }
}

TEST_F(StaticFiles, refuses_backslashes_absolute_paths_and_drive_letters) {
  for (const char* path : {"/..\\secret.txt", "/%5c..%5csecret.txt", "/assets\\app.js",
                           "//etc/passwd", "/%2fetc/passwd", "etc/passwd", "",
                           "/C:/Windows/win.ini", "/c%3a/x", "http://localhost/index.html"}) {
    EXPECT_EQ(resolve_static_path(root_, path), std::nullopt) << path;
  }
}

TEST_F(StaticFiles, refuses_control_characters_and_malformed_escapes) {
  for (const char* path : {"/index.html%00.js", "/index.html%0a", "/%", "/%4", "/%zz"}) {
    EXPECT_EQ(resolve_static_path(root_, path), std::nullopt) << path;
  }
}

TEST_F(StaticFiles, refuses_missing_files_and_directories) {
  EXPECT_EQ(resolve_static_path(root_, "/nope.js"), std::nullopt);
  EXPECT_EQ(resolve_static_path(root_, "/assets"), std::nullopt);
}

TEST_F(StaticFiles, refuses_a_symlink_that_leaves_the_root) {
  fs::create_symlink(dir_.path() / "secret.txt", root_ / "link.txt");
  EXPECT_EQ(resolve_static_path(root_, "/link.txt"), std::nullopt);
}

TEST(PercentDecode, decodes_once_and_rejects_bad_escapes) {
  EXPECT_EQ(percent_decode("a%20b%2F"), "a b/");
  EXPECT_EQ(percent_decode("%252e"), "%2e");
  EXPECT_EQ(percent_decode("a+b"), "a+b");
  EXPECT_EQ(percent_decode("%"), std::nullopt);
  EXPECT_EQ(percent_decode("%a"), std::nullopt);
  EXPECT_EQ(percent_decode("%gg"), std::nullopt);
}

TEST(ContentType, by_extension) {
  EXPECT_EQ(content_type_for("a/index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_for("x.JS"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("x.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type_for("x.png"), "image/png");
  EXPECT_EQ(content_type_for("x.bin"), "application/octet-stream");
}

TEST(SafeFileStem, accepts_plain_names_only) {
  EXPECT_TRUE(is_safe_file_stem("mixed"));
  EXPECT_TRUE(is_safe_file_stem("flag_alpha-0.3"));
  for (const char* bad : {"", ".hidden", "-rf", "../x", "a/b", "a\\b", "a..b", "a b", "a:b", "ü"}) {
    EXPECT_FALSE(is_safe_file_stem(bad)) << bad;
  }
  EXPECT_FALSE(is_safe_file_stem(std::string(65, 'a')));
  EXPECT_TRUE(is_safe_file_stem(std::string(64, 'a')));
}

TEST(HostHeader, loopback_bind_accepts_loopback_names_with_the_port) {
  EXPECT_TRUE(host_header_allowed("127.0.0.1:8000", "127.0.0.1", 8000));
  EXPECT_TRUE(host_header_allowed("localhost:8000", "127.0.0.1", 8000));
  EXPECT_TRUE(host_header_allowed("[::1]:8000", "127.0.0.1", 8000));
  EXPECT_FALSE(host_header_allowed("127.0.0.1:8001", "127.0.0.1", 8000));
  EXPECT_FALSE(host_header_allowed("evil.example:8000", "127.0.0.1", 8000));
  EXPECT_FALSE(host_header_allowed("127.0.0.1", "127.0.0.1", 8000));
  EXPECT_FALSE(host_header_allowed("", "127.0.0.1", 8000));
}

TEST(HostHeader, a_named_bind_accepts_its_own_name) {
  EXPECT_TRUE(host_header_allowed("10.1.2.3:80", "10.1.2.3", 80));
  EXPECT_FALSE(host_header_allowed("localhost:80", "10.1.2.3", 80));
  EXPECT_TRUE(host_header_allowed("anything:80", "0.0.0.0", 80));
  EXPECT_FALSE(host_header_allowed("anything:81", "0.0.0.0", 80));
}

TEST_F(StaticFiles, find_viewer_dir_prefers_the_override_then_the_first_candidate_with_a_page) {
  const fs::path empty = dir_.path() / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(find_viewer_dir("", {empty.string(), root_.string()}), root_);
  EXPECT_EQ(find_viewer_dir(root_.string(), {}), root_);
  EXPECT_EQ(find_viewer_dir(empty.string(), {root_.string()}), std::nullopt);
  EXPECT_EQ(find_viewer_dir("", {empty.string()}), std::nullopt);
}

}  // namespace
}  // namespace clothmix::server
