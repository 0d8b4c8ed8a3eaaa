#pragma once
// Helpers of the server tests: a temporary directory, and a raw HTTP/1.1 client over a socket so
// that request bytes (encoded paths, headers, bodies) reach the server exactly as written.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace clothmix::server::test {

class TempDir {
 public:
  TempDir() = default;
  explicit TempDir(const std::string& stem) {
    static std::atomic<int> counter{0};
    path_ =
        std::filesystem::temp_directory_path() /
        ("clothmix_" + stem + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  TempDir(TempDir&& other) noexcept : path_(std::move(other.path_)) { other.path_.clear(); }
  TempDir& operator=(TempDir&& other) noexcept {
    std::swap(path_, other.path_);
    return *this;
  }
  ~TempDir() {
    if (!path_.empty()) {
      std::error_code ec;
      std::filesystem::remove_all(path_, ec);
    }
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct RawResponse {
  int status = 0;    ///< 0 when no status line came back
  std::string head;  ///< status line and headers
  std::string body;
};

/// True when `all` holds a status line, headers and a body of the announced Content-Length.
inline bool response_complete(const std::string& all) {
  const auto split = all.find("\r\n\r\n");
  if (split == std::string::npos) return false;
  std::string head = all.substr(0, split);
  std::transform(head.begin(), head.end(), head.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const auto at = head.find("\r\ncontent-length:");
  if (at == std::string::npos) return false;  // read until the server closes
  const std::size_t length = std::strtoull(head.c_str() + at + 17, nullptr, 10);
  return all.size() >= split + 4 + length;
}

/// Sends `request` as is to 127.0.0.1:port and reads until the server closes. The write side is
/// left open (a half-close reads as a gone client to cpp-httplib, which then drops its answer);
/// connect, send and every read time out after `timeout_s` so that a test never hangs.
inline RawResponse raw_request(int port, const std::string& request, int timeout_s = 10) {
  RawResponse r;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return r;
  timeval tv{};
  tv.tv_sec = timeout_s;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));  // also bounds connect()
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return r;
  }
  std::size_t sent = 0;
  while (sent < request.size()) {
    const auto n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  std::string all;
  char buf[65536];
  for (;;) {
    const auto n = ::recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) break;
    all.append(buf, static_cast<std::size_t>(n));
    if (response_complete(all)) break;  // a kept-alive connection would only time out
  }
  ::close(fd);
  const auto split = all.find("\r\n\r\n");
  r.head = all.substr(0, split);
  r.body = split == std::string::npos ? std::string() : all.substr(split + 4);
  if (r.head.rfind("HTTP/1.1 ", 0) == 0 && r.head.size() >= 12) {
    r.status = std::stoi(r.head.substr(9, 3));
  }
  return r;
}

/// A GET with the usual headers and Connection: close.
inline RawResponse get(int port, const std::string& target, const std::string& host = {}) {
  const std::string h = host.empty() ? "127.0.0.1:" + std::to_string(port) : host;
  return raw_request(port,
                     "GET " + target + " HTTP/1.1\r\nHost: " + h + "\r\nConnection: close\r\n\r\n");
}

/// A POST of `body` with `content_type` (and an Origin header when non-empty).
inline RawResponse post(int port, const std::string& target, const std::string& body,
                        const std::string& content_type = "application/json",
                        const std::string& origin = {}) {
  std::string req = "POST " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                    "\r\nConnection: close\r\nContent-Type: " + content_type +
                    "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  if (!origin.empty()) req += "Origin: " + origin + "\r\n";
  return raw_request(port, req + "\r\n" + body);
}

}  // namespace clothmix::server::test
