// The HTTP server over a fake backend: routing, static files, and every safety rule of
// docs/viewer.md, with requests written byte for byte.
#include "clothmix/server/server.hpp"

#include <gtest/gtest.h>

#include <mutex>
#include <thread>

#include "clothmix/core/error.hpp"
#include "clothmix/server/protocol.hpp"
#include "server_test_util.hpp"

namespace clothmix::server {
namespace {

namespace fs = std::filesystem;

class FakeBackend : public ViewBackend {
 public:
  ApiResponse get(const std::string& resource) override {
    std::lock_guard lock(mutex_);
    gets.push_back(resource);
    if (resource == "state") return {200, R"({"status":"ready"})", "application/json"};
    if (resource == "boom") throw std::runtime_error("kaboom");
    if (resource == "usage") throw UsageError("p: expected a fraction");
    if (resource == "bad") throw BadRequest("alpha: expected a number");
    throw BadRequest("no such API resource: " + resource, 404);
  }
  ApiResponse post(const std::string& resource, const std::string& body) override {
    std::lock_guard lock(mutex_);
    posts.emplace_back(resource, body);
    return {200, R"({"ok":true})", "application/json"};
  }
  std::mutex mutex_;
  std::vector<std::string> gets;
  std::vector<std::pair<std::string, std::string>> posts;
};

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::TempDir("server");
    root_ = dir_.path() / "page";
    fs::create_directories(root_ / "assets");
    test::write_file(root_ / "index.html", "<html>the page</html>");
    test::write_file(root_ / "assets" / "app.js", "console.log('app')");
    test::write_file(dir_.path() / "secret.txt", "TOP-SECRET");
    ServerOptions options;
    options.viewer_dir = root_;
    options.max_body_bytes = 1024;
    options.io_timeout_ms = 300;  // unfinished garbage requests are dropped quickly
    server_ = std::make_unique<ViewServer>(backend_, options);
    port_ = server_->bind();
    thread_ = std::thread([this] { server_->run(); });
  }
  void TearDown() override {
    server_->stop();
    thread_.join();
  }
  FakeBackend backend_;
  test::TempDir dir_;
  fs::path root_;
  std::unique_ptr<ViewServer> server_;
  std::thread thread_;
  int port_ = 0;
};

TEST_F(ServerTest, binds_loopback_on_a_free_port_and_prints_its_url) {
  EXPECT_GT(port_, 0);
  EXPECT_EQ(server_->url(), "http://127.0.0.1:" + std::to_string(port_) + "/");
}

TEST_F(ServerTest, serves_the_page_and_its_assets_with_content_types) {
  const auto index = test::get(port_, "/");
  EXPECT_EQ(index.status, 200);
  EXPECT_EQ(index.body, "<html>the page</html>");
  EXPECT_NE(index.head.find("Content-Type: text/html"), std::string::npos);
  EXPECT_NE(index.head.find("Content-Security-Policy"), std::string::npos);
  const auto js = test::get(port_, "/assets/app.js");
  EXPECT_EQ(js.status, 200);
  EXPECT_NE(js.head.find("Content-Type: text/javascript"), std::string::npos);
  EXPECT_NE(js.head.find("X-Content-Type-Options: nosniff"), std::string::npos);
}

TEST_F(ServerTest, never_serves_a_file_outside_the_page) {
  for (const char* target :
       {"/../secret.txt", "/%2e%2e/secret.txt", "/%2E%2e%2Fsecret.txt", "/..%2fsecret.txt",
        "/%252e%252e/secret.txt", "/%252e%252e%252fsecret.txt", "/..\\secret.txt",
        "/%5c..%5csecret.txt", "/assets/../../secret.txt", "//secret.txt",
        "/%2f%2e%2e%2fsecret.txt", "/.%2e/secret.txt", "/assets/%2e%2e/%2e%2e/secret.txt"}) {
    const auto r = test::get(port_, target);
    EXPECT_NE(r.status, 200) << target;
    EXPECT_EQ(r.body.find("TOP-SECRET"), std::string::npos) << target;
  }
  const std::string absolute = dir_.path().string() + "/secret.txt";
  EXPECT_EQ(test::get(port_, absolute).body.find("TOP-SECRET"), std::string::npos);
  EXPECT_EQ(test::get(port_, "http://127.0.0.1:" + std::to_string(port_) + absolute)
                .body.find("TOP-SECRET"),
            std::string::npos);
  EXPECT_EQ(test::get(port_, "/etc/passwd").status, 404);
}

TEST_F(ServerTest, routes_api_gets_and_posts_to_the_backend) {
  const auto state = test::get(port_, "/api/state");
  EXPECT_EQ(state.status, 200);
  EXPECT_EQ(state.body, R"({"status":"ready"})");
  EXPECT_NE(state.head.find("Cache-Control: no-store"), std::string::npos);
  const auto posted = test::post(port_, "/api/params", R"({"alpha":0.3})");
  EXPECT_EQ(posted.status, 200);
  ASSERT_EQ(backend_.posts.size(), 1u);
  EXPECT_EQ(backend_.posts[0].first, "params");
  EXPECT_EQ(backend_.posts[0].second, R"({"alpha":0.3})");
}

TEST_F(ServerTest, api_resource_names_are_checked_before_the_backend_sees_them) {
  for (const char* target : {"/api/../state", "/api/%2e%2e/state", "/api/State", "/api//state",
                             "/api/frames/../../x", "/api/"}) {
    EXPECT_EQ(test::get(port_, target).status, 404) << target;
  }
  for (const auto& g : backend_.gets) EXPECT_EQ(g.find('.'), std::string::npos) << g;
}

TEST_F(ServerTest, bad_parameters_are_400_with_the_message) {
  const auto bad = test::get(port_, "/api/bad");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(bad.body, R"({"error":"alpha: expected a number"})");
  const auto usage = test::get(port_, "/api/usage");
  EXPECT_EQ(usage.status, 400);
  EXPECT_NE(usage.body.find("p: expected a fraction"), std::string::npos);
  EXPECT_EQ(test::get(port_, "/api/nothing").status, 404);
}

TEST_F(ServerTest, a_backend_exception_is_a_500_and_the_server_keeps_serving) {
  const auto boom = test::get(port_, "/api/boom");
  EXPECT_EQ(boom.status, 500);
  EXPECT_NE(boom.body.find("kaboom"), std::string::npos);
  EXPECT_EQ(test::get(port_, "/api/state").status, 200);
}

TEST_F(ServerTest, bodies_over_the_limit_are_refused_with_413) {
  const auto big = test::post(port_, "/api/params", std::string(4096, ' '));
  EXPECT_EQ(big.status, 413);
  EXPECT_TRUE(backend_.posts.empty());
  EXPECT_EQ(test::post(port_, "/api/params", std::string(1000, ' ')).status, 200);
}

TEST_F(ServerTest, posts_must_be_json) {
  EXPECT_EQ(test::post(port_, "/api/params", "alpha=1", "application/x-www-form-urlencoded").status,
            415);
  EXPECT_EQ(test::post(port_, "/api/params", "{}", "text/plain").status, 415);
  EXPECT_TRUE(backend_.posts.empty());
}

TEST_F(ServerTest, cross_origin_posts_are_refused_same_origin_ones_accepted) {
  EXPECT_EQ(
      test::post(port_, "/api/save", R"({"name":"x"})", "application/json", "http://evil.example")
          .status,
      403);
  EXPECT_TRUE(backend_.posts.empty());
  EXPECT_EQ(test::post(port_, "/api/save", R"({"name":"x"})", "application/json",
                       "http://127.0.0.1:" + std::to_string(port_))
                .status,
            200);
}

TEST_F(ServerTest, a_foreign_host_header_is_refused_against_dns_rebinding) {
  EXPECT_EQ(test::get(port_, "/api/state", "evil.example:" + std::to_string(port_)).status, 403);
  EXPECT_EQ(test::get(port_, "/", "evil.example").status, 403);
  EXPECT_EQ(test::get(port_, "/api/state", "localhost:" + std::to_string(port_)).status, 200);
}

TEST_F(ServerTest, garbage_requests_do_not_stop_the_server) {
  const std::string host = "Host: 127.0.0.1:" + std::to_string(port_) + "\r\n";
  // Each is refused with a 4xx, or its connection is dropped (status 0: no answer, e.g. a request
  // line that never ends); none reaches the backend, and the server answers the next request.
  for (const std::string& garbage :
       {std::string("NONSENSE\r\n\r\n"), std::string("GET\r\n\r\n"), std::string(20000, 'A'),
        "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n" + host + "\r\n",
        "POST /api/params HTTP/1.1\r\n" + host +
            "Content-Type: application/json\r\nContent-Length: -5\r\n\r\n",
        "POST /api/params HTTP/1.1\r\n" + host +
            "Content-Type: application/json\r\nContent-Length: 100\r\n\r\n{\"al",
        "GET /api/state HTTP/1.1\r\n" + host + "X-Long: " + std::string(100000, 'x') + "\r\n\r\n",
        "GET /api/state HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port_)}) {
    const auto r = test::raw_request(port_, garbage);
    EXPECT_TRUE(r.status == 0 || (r.status >= 400 && r.status < 500))
        << r.status << " for " << garbage.substr(0, 60);
    EXPECT_EQ(test::get(port_, "/api/state").status, 200) << garbage.substr(0, 60);
  }
  EXPECT_TRUE(backend_.posts.empty());
}

TEST(ViewServer, refuses_to_bind_without_a_built_page) {
  FakeBackend backend;
  test::TempDir dir("server_nopage");
  ServerOptions options;
  options.viewer_dir = dir.path();
  ViewServer server(backend, options);
  EXPECT_THROW(server.bind(), UsageError);
}

TEST(ViewServer, reports_a_port_in_use) {
  FakeBackend backend;
  test::TempDir dir("server_busy");
  test::write_file(dir.path() / "index.html", "x");
  ServerOptions options;
  options.viewer_dir = dir.path();
  ViewServer first(backend, options);
  options.port = first.bind();
  ViewServer second(backend, options);
  EXPECT_THROW(second.bind(), IoError);
}

}  // namespace
}  // namespace clothmix::server
