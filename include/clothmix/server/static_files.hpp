#pragma once
// Serving the built viewer page safely: request paths are mapped into one directory and nothing
// outside it (docs/viewer.md, "Safety"). Every function here is pure or reads only the file system.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace clothmix::server {

/// Maps the path of a GET request (as received, possibly still percent-encoded) to a file inside
/// `root`, or std::nullopt when it must be refused. Refused: anything not starting with '/', a
/// '..' or '.' segment, a backslash, a NUL or control character, a ':' (drive letters), an empty
/// segment ('//'), a '%' left after decoding once (double encoding), a malformed escape, and any
/// path whose canonical form (symlinks resolved) is not inside canonical(root). "/" and paths
/// ending in "/" map to index.html. The file must exist and be a regular file.
std::optional<std::filesystem::path> resolve_static_path(const std::filesystem::path& root,
                                                         const std::string& request_path);

/// Decodes %XX escapes once; std::nullopt for a malformed escape ('%' not followed by two hex
/// digits). '+' is kept (paths do not use form encoding).
std::optional<std::string> percent_decode(const std::string& text);

/// The Content-Type for a file name by its extension (text/html, text/javascript, text/css,
/// image/png, image/svg+xml, application/json, …; application/octet-stream otherwise).
std::string content_type_for(const std::filesystem::path& file);

/// True when `name` is acceptable as the stem of a file the server writes (POST /api/save):
/// 1–64 characters of [A-Za-z0-9_-.], not starting with '.' or '-', without "..".
bool is_safe_file_stem(const std::string& name);

/// Where to look for the built page, in order: `override_dir` (--viewer-dir) when non-empty,
/// then each of `candidates` (the build tree, then the install prefix). Returns the first
/// directory holding index.html, or std::nullopt.
std::optional<std::filesystem::path> find_viewer_dir(const std::string& override_dir,
                                                     const std::vector<std::string>& candidates);

/// The places the page is looked for by default: the build tree it was built in, the install
/// prefix (share/clothmix/viewer), and share/clothmix/viewer beside the running executable's
/// directory (a relocated install). Pass to find_viewer_dir.
std::vector<std::string> default_viewer_dirs();

}  // namespace clothmix::server
