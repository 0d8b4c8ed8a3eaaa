#pragma once
// The local HTTP server of `clothmix view` (cpp-httplib): the built page from one directory and
// the JSON / binary API of a ViewBackend, with the safety rules of docs/viewer.md — loopback by
// default, static paths confined to the page's directory, bounded request bodies, a Host-header
// check against DNS rebinding, JSON-only POSTs, and a 400 with a message for bad parameters.
#include <atomic>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

namespace clothmix::server {

/// One answer of the API.
struct ApiResponse {
  int status = 200;
  std::string body;
  std::string content_type = "application/json";
};

/// What the server asks of the mixing session. Implementations must be safe to call from several
/// threads at once (the server runs a thread pool) and may throw: BadRequest → its status,
/// clothmix::UsageError / InputError → 400, anything else → 500; the server never lets an
/// exception escape a handler.
class ViewBackend {
 public:
  virtual ~ViewBackend() = default;
  /// GET /api/{resource}: resource is one or more [a-z0-9_] segments joined by '/'.
  virtual ApiResponse get(const std::string& resource) = 0;
  /// POST /api/{resource} with a JSON body (already checked to be at most the size limit).
  virtual ApiResponse post(const std::string& resource, const std::string& body) = 0;
};

struct ServerOptions {
  std::string host = "127.0.0.1";    ///< address to bind; loopback unless the user says otherwise
  int port = 0;                      ///< 0 = any free port
  std::filesystem::path viewer_dir;  ///< the built page (index.html + assets); required
  std::size_t max_body_bytes = 1 << 20;  ///< larger request bodies get 413
  /// A connection that sends nothing for this long (an unfinished request line, headers or
  /// body) is dropped, and so is one that cannot take the answer for this long.
  int io_timeout_ms = 10000;
};

/// Serves `backend` and the page. bind() then run() (blocking) from one thread, stop() from any.
class ViewServer {
 public:
  ViewServer(ViewBackend& backend, ServerOptions options);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  /// Binds the socket; returns the port. Throws IoError naming host:port when it cannot bind, and
  /// UsageError when viewer_dir has no index.html.
  int bind();
  /// Serves until stop(). Call after bind().
  void run();
  /// Stops run() (safe from another thread or a signal-watching thread).
  void stop();
  /// The bound port (after bind()).
  int port() const { return port_; }
  /// "http://HOST:PORT/" for the bound socket (IPv6 hosts in brackets).
  std::string url() const;

 private:
  struct Impl;
  ViewBackend& backend_;
  ServerOptions options_;
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
};

/// True when a request's Host header names this server: the bound host or, for a loopback
/// bind, 127.0.0.1 / localhost / [::1], each with ":port". Other names (DNS rebinding) are
/// refused. An empty Host is refused.
bool host_header_allowed(const std::string& host_header, const std::string& bind_host, int port);

}  // namespace clothmix::server
