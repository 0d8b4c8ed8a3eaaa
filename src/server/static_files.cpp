// Static files of the viewer page: path checks (docs/viewer.md, "Safety") and content types.
#include "clothmix/server/static_files.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <system_error>
#include <utility>

namespace clothmix::server {
namespace fs = std::filesystem;

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// True when `inner` is `root` or below it (both canonical).
bool is_within(const fs::path& root, const fs::path& inner) {
  auto r = root.begin();
  auto i = inner.begin();
  for (; r != root.end(); ++r, ++i) {
    if (i == inner.end() || *r != *i) return false;
  }
  return true;
}

}  // namespace

std::optional<std::string> percent_decode(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out.push_back(text[i]);
      continue;
    }
    if (i + 2 >= text.size()) return std::nullopt;  // needs two hex digits after '%'
    const int hi = hex_value(text[i + 1]);
    const int lo = hex_value(text[i + 2]);
    if (hi < 0 || lo < 0) return std::nullopt;
    out.push_back(static_cast<char>(hi * 16 + lo));
    i += 2;
  }
  return out;
}

std::optional<fs::path> resolve_static_path(const fs::path& root, const std::string& request_path) {
  if (request_path.empty() || request_path.front() != '/') return std::nullopt;
  // Drop a query string or fragment (the page never sends one; browsers may).
  std::string raw = request_path.substr(0, request_path.find_first_of("?#"));
  const auto decoded = percent_decode(raw);
  if (!decoded) return std::nullopt;
  const std::string& path = *decoded;
  // A '%' surviving one decoding is a double-encoded path: refuse rather than guess.
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '%' || c == '\\' || c == ':' || u < 0x20 || u == 0x7f) return std::nullopt;
  }
  // Split into segments; refuse empty ('//'), '.' and '..' segments. A trailing '/' means index.
  std::vector<std::string> segments;
  std::size_t start = 1;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    std::string segment = path.substr(start, end - start);
    if (segment.empty()) {
      if (end != path.size()) return std::nullopt;  // '//' inside the path
    } else {
      if (segment == "." || segment == "..") return std::nullopt;
      segments.push_back(std::move(segment));
    }
    start = end + 1;
  }
  if (path.back() == '/') segments.emplace_back("index.html");

  std::error_code ec;
  const fs::path canonical_root = fs::canonical(root, ec);
  if (ec) return std::nullopt;
  fs::path candidate = canonical_root;
  for (const auto& s : segments) candidate /= s;
  const fs::path resolved = fs::canonical(candidate, ec);  // resolves symlinks; fails if missing
  if (ec) return std::nullopt;
  if (!is_within(canonical_root, resolved) || resolved == canonical_root) return std::nullopt;
  if (!fs::is_regular_file(resolved, ec) || ec) return std::nullopt;
  return resolved;
}

std::string content_type_for(const fs::path& file) {
  static constexpr std::array<std::pair<const char*, const char*>, 12> kTypes{{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".png", "image/png"},
      {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"},
      {".woff2", "font/woff2"},
      {".txt", "text/plain; charset=utf-8"},
      {".wasm", "application/wasm"},
  }};
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const auto& [e, type] : kTypes) {
    if (ext == e) return type;
  }
  return "application/octet-stream";
}

bool is_safe_file_stem(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  if (name.front() == '.' || name.front() == '-') return false;
  if (name.find("..") != std::string::npos) return false;
  return std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) != 0 || c == '_' || c == '-' || c == '.';
  });
}

std::optional<fs::path> find_viewer_dir(const std::string& override_dir,
                                        const std::vector<std::string>& candidates) {
  std::error_code ec;
  auto holds_page = [&](const fs::path& dir) {
    return fs::is_regular_file(dir / "index.html", ec);
  };
  if (!override_dir.empty()) {
    if (holds_page(override_dir)) return fs::path(override_dir);
    return std::nullopt;
  }
  for (const auto& c : candidates) {
    if (!c.empty() && holds_page(c)) return fs::path(c);
  }
  return std::nullopt;
}

std::vector<std::string> default_viewer_dirs() {
  std::vector<std::string> dirs;
#ifdef CLOTHMIX_VIEWER_BUILD_DIR
  dirs.emplace_back(CLOTHMIX_VIEWER_BUILD_DIR);
#endif
#ifdef CLOTHMIX_VIEWER_INSTALL_DIR
  dirs.emplace_back(CLOTHMIX_VIEWER_INSTALL_DIR);
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back((exe.parent_path().parent_path() / "share/clothmix/viewer").string());
  return dirs;
}

}  // namespace clothmix::server
