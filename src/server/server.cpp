// The viewer's HTTP server on cpp-httplib (docs/viewer.md): routing, static files, safety.
#include "clothmix/server/server.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "clothmix/core/error.hpp"
#include "clothmix/server/protocol.hpp"
#include "clothmix/server/static_files.hpp"

// After Eigen (via protocol.hpp): httplib.h brings <resolv.h>, whose `_res` macro breaks Eigen's
// headers when they come later.
#include <httplib.h>

namespace clothmix::server {
namespace {

std::string error_json(const std::string& message) {
  return nlohmann::json{{"error", message}}.dump();
}

void set_error(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(error_json(message), "application/json");
}

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

// A resource name of the API: [a-z0-9_] segments joined by single '/'.
bool valid_resource(const std::string& resource) {
  static const std::regex kResource("[a-z0-9_]+(/[a-z0-9_]+)*");
  return std::regex_match(resource, kResource);
}

// Runs an API call, mapping exceptions to statuses; never lets one escape.
void answer(httplib::Response& res, const std::function<ApiResponse()>& call) {
  try {
    ApiResponse r = call();
    res.status = r.status;
    res.set_content(std::move(r.body), r.content_type);
  } catch (const BadRequest& e) {
    set_error(res, e.status(), e.what());
  } catch (const UsageError& e) {
    set_error(res, 400, e.what());
  } catch (const InputError& e) {
    set_error(res, 400, e.what());
  } catch (const IoError& e) {
    set_error(res, 500, e.what());
  } catch (const std::exception& e) {
    set_error(res, 500, std::string("internal error: ") + e.what());
  } catch (...) {
    set_error(res, 500, "internal error");
  }
  res.set_header("Cache-Control", "no-store");
}

}  // namespace

bool host_header_allowed(const std::string& host_header, const std::string& bind_host, int port) {
  if (host_header.empty()) return false;
  const std::string suffix = ":" + std::to_string(port);
  std::vector<std::string> names;
  if (bind_host == "0.0.0.0" || bind_host == "::") {
    // Bound to every interface on purpose (--host): any name that reaches this port is accepted.
    return host_header.size() > suffix.size() &&
           host_header.compare(host_header.size() - suffix.size(), suffix.size(), suffix) == 0;
  }
  names.push_back(bind_host.find(':') != std::string::npos ? "[" + bind_host + "]" : bind_host);
  if (is_loopback(bind_host)) {
    names.insert(names.end(), {"127.0.0.1", "localhost", "[::1]"});
  }
  return std::any_of(names.begin(), names.end(),
                     [&](const std::string& n) { return host_header == n + suffix; });
}

struct ViewServer::Impl {
  httplib::Server http;
  std::atomic<int> bound_fd{-1};     ///< the listening socket, captured while binding
  std::atomic<bool> binding{false};  ///< inside bind(): the socket callback records the fd
  std::atomic<bool> run_entered{false};
  std::atomic<bool> run_exited{false};
  std::atomic<bool> listened{false};  ///< httplib owns (and closes) the socket once listening
  std::atomic<bool> stop_requested{false};
  std::mutex stop_mutex;
  bool stopped = false;  ///< httplib's stop() already called (guarded by stop_mutex)
};

ViewServer::ViewServer(ViewBackend& backend, ServerOptions options)
    : backend_(backend), options_(std::move(options)), impl_(std::make_unique<Impl>()) {
  auto& http = impl_->http;
  // SO_REUSEADDR only: cpp-httplib's default also sets SO_REUSEPORT, which lets a second server
  // bind a port already in use instead of reporting it.
  http.set_socket_options([impl = impl_.get()](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (impl->binding) impl->bound_fd = static_cast<int>(sock);
  });
  http.set_payload_max_length(options_.max_body_bytes);
  http.set_keep_alive_max_count(100);
  const int timeout_ms = std::max(1, options_.io_timeout_ms);
  http.set_read_timeout(timeout_ms / 1000, (timeout_ms % 1000) * 1000);
  http.set_write_timeout(timeout_ms / 1000, (timeout_ms % 1000) * 1000);
  http.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                            {"Referrer-Policy", "no-referrer"},
                            {"X-Frame-Options", "DENY"}});

  // Before routing (and before any body is read): only requests naming this server, and POSTs
  // only as JSON from this server's own page.
  http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (!host_header_allowed(req.get_header_value("Host"), options_.host, port_)) {
      set_error(res, 403, "Host header does not name this server");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.method == "POST") {
      const std::string type = req.get_header_value("Content-Type");
      if (type.rfind("application/json", 0) != 0) {
        set_error(res, 415, "POST bodies must be application/json");
        return httplib::Server::HandlerResponse::Handled;
      }
      const std::string origin = req.get_header_value("Origin");
      if (!origin.empty() && origin != "http://" + req.get_header_value("Host")) {
        set_error(res, 403, "cross-origin requests are refused");
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  http.Get(R"(/api/(.*))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string resource = req.matches[1];
    if (!valid_resource(resource)) return set_error(res, 404, "no such API resource");
    answer(res, [&] { return backend_.get(resource); });
  });
  http.Post(R"(/api/(.*))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string resource = req.matches[1];
    if (!valid_resource(resource)) return set_error(res, 404, "no such API resource");
    answer(res, [&] { return backend_.post(resource, req.body); });
  });
  // Everything else is a file of the page. The raw request target is checked (decoded once
  // here), so encoded and double-encoded traversals are refused, not normalised.
  http.Get(R"(/.*)", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string target = req.target.empty() ? req.path : req.target;
    const auto file = resolve_static_path(options_.viewer_dir, target);
    if (!file) return set_error(res, 404, "not found");
    std::ifstream in(*file, std::ios::binary);
    if (!in) return set_error(res, 404, "not found");
    std::ostringstream data;
    data << in.rdbuf();
    res.set_content(data.str(), content_type_for(*file));
    res.set_header("Cache-Control", "no-cache");
    if (file->extension() == ".html") {
      res.set_header("Content-Security-Policy",
                     "default-src 'self'; img-src 'self' data: blob:; style-src 'self' "
                     "'unsafe-inline'; connect-src 'self'; frame-ancestors 'none'");
    }
  });

  http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty()) return;
    const std::string message = res.status == 413   ? "request body too large"
                                : res.status == 404 ? "not found"
                                                    : "request refused";
    res.set_content(error_json(message), "application/json");
  });
  http.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                                std::exception_ptr) { set_error(res, 500, "internal error"); });
}

ViewServer::~ViewServer() {
  stop();
  // A socket bound but never listened on is still ours to close (httplib closes it only in stop()
  // of a running server).
  if (impl_ && !impl_->listened) {
    const int fd = impl_->bound_fd.exchange(-1);
    if (fd >= 0) ::close(fd);
  }
}

int ViewServer::bind() {
  if (!std::filesystem::is_regular_file(options_.viewer_dir / "index.html")) {
    throw UsageError("the viewer page was not found in '" + options_.viewer_dir.string() +
                     "' (no index.html); build it (CLOTHMIX_BUILD_VIEWER) or pass --viewer-dir");
  }
  if (options_.port < 0 || options_.port > 65535) {
    throw UsageError("port " + std::to_string(options_.port) + " is not in 0..65535");
  }
  impl_->binding = true;
  bool ok = false;
  if (options_.port == 0) {
    const int port = impl_->http.bind_to_any_port(options_.host);
    ok = port > 0;
    if (ok) port_ = port;
  } else {
    ok = impl_->http.bind_to_port(options_.host, options_.port);
    if (ok) port_ = options_.port;
  }
  impl_->binding = false;
  if (!ok) {
    impl_->bound_fd = -1;  // httplib closed the sockets it could not bind
    if (options_.port == 0) throw IoError(options_.host, "cannot bind to a free port");
    throw IoError(options_.host + ":" + std::to_string(options_.port),
                  "cannot bind (address in use or not available)");
  }
  return port_;
}

void ViewServer::run() {
  // httplib's stop() does nothing until its accept loop runs, so a stop() that comes before (or
  // while) run() starts must be seen here or waited for in stop(); see stop().
  impl_->run_entered = true;
  if (!impl_->stop_requested) {
    impl_->listened = true;
    impl_->http.listen_after_bind();
  }
  impl_->run_exited = true;
}

void ViewServer::stop() {
  if (!impl_) return;
  impl_->stop_requested = true;
  if (!impl_->run_entered) return;  // run() has not started: it will see stop_requested
  // run() has started: wait until httplib's loop is up (or run() is over), then stop it.
  while (!impl_->http.is_running() && !impl_->run_exited) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::lock_guard lock(impl_->stop_mutex);
  if (!impl_->stopped && !impl_->run_exited) {
    impl_->stopped = true;
    impl_->http.stop();
  }
}

std::string ViewServer::url() const {
  const std::string host =
      options_.host.find(':') != std::string::npos ? "[" + options_.host + "]" : options_.host;
  return "http://" + host + ":" + std::to_string(port_) + "/";
}

}  // namespace clothmix::server
