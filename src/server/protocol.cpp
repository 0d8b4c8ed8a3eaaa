// The viewer's wire formats: binary buffers and the parameters as JSON (docs/viewer.md).
#include "clothmix/server/protocol.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>

namespace clothmix::server {
namespace {

using nlohmann::json;

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

void put_f32(char* out, double value) {
  const auto f = static_cast<float>(value);
  std::uint32_t bits = 0;
  std::memcpy(&bits, &f, 4);
  for (int i = 0; i < 4; ++i) out[i] = static_cast<char>((bits >> (8 * i)) & 0xffu);
}

std::uint32_t checked_u32(Index n, const char* what) {
  if (n < 0 || n > static_cast<Index>(0xffffffffu)) {
    throw BadRequest(std::string(what) + " does not fit the binary header", 500);
  }
  return static_cast<std::uint32_t>(n);
}

[[noreturn]] void bad(const std::string& key, const std::string& what) {
  throw BadRequest(key + ": " + what);
}

double number_of(const json& v, const std::string& key) {
  if (!v.is_number()) bad(key, "expected a number, got " + v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x)) bad(key, "expected a finite number");
  return x;
}

std::optional<double> optional_number(const json& v, const std::string& key) {
  if (v.is_null()) return std::nullopt;
  return number_of(v, key);
}

Index integer_of(const json& v, const std::string& key) {
  if (!v.is_number_integer()) bad(key, "expected an integer, got " + v.dump());
  return v.get<Index>();
}

synth::FrameRange range_of(const json& v, const std::string& key) {
  if (!v.is_array() || v.size() != 2) bad(key, "expected [begin, end] frames");
  const Index b = integer_of(v[0], key + "[0]");
  const Index e = integer_of(v[1], key + "[1]");
  if (b < 0 || e <= b)
    bad(key, "expected 0 ≤ begin < end, got [" + v[0].dump() + ", " + v[1].dump() + "]");
  return {b, e};
}

std::vector<int> components_of(const json& v, const std::string& key, std::int64_t count) {
  if (!v.is_array()) bad(key, "expected an array of component indices");
  std::set<int> out;
  for (const auto& item : v) {
    const Index i = integer_of(item, key);
    if (i < 0 || i >= count) {
      bad(key, "component " + std::to_string(i) + " is not in [0, " + std::to_string(count) + ")");
    }
    out.insert(static_cast<int>(i));
  }
  return {out.begin(), out.end()};
}

template <typename Parse>
auto enum_of(const json& v, const std::string& key, Parse parse) {
  if (!v.is_string()) bad(key, "expected a string, got " + v.dump());
  try {
    return parse(v.get<std::string>());
  } catch (const UsageError& e) {
    bad(key, e.what());
  }
}

json range_json(const synth::FrameRange& r) { return json::array({r.begin, r.end}); }

}  // namespace

std::string encode_matrix_header(const char (&magic)[5], std::uint32_t rows,
                                 std::uint32_t columns) {
  std::string out(magic, 4);
  put_u32(out, kProtocolVersion);
  put_u32(out, rows);
  put_u32(out, columns);
  return out;
}

std::string encode_frames(const Eigen::Ref<const Eigen::MatrixXd>& X) {
  // Column f of X (3N values) is row f of the buffer: X's column-major storage order.
  std::string out = encode_matrix_header("CMXF", checked_u32(X.cols(), "frame count"),
                                         checked_u32(X.rows(), "coordinate count"));
  const std::size_t header = out.size();
  out.resize(header + 4 * static_cast<std::size_t>(X.size()));
  char* p = out.data() + header;
  for (Index f = 0; f < X.cols(); ++f) {
    for (Index r = 0; r < X.rows(); ++r, p += 4) put_f32(p, X(r, f));
  }
  return out;
}

std::string encode_rows(const char (&magic)[5], const Eigen::Ref<const Eigen::MatrixXd>& M) {
  std::string out = encode_matrix_header(magic, checked_u32(M.rows(), "row count"),
                                         checked_u32(M.cols(), "column count"));
  const std::size_t header = out.size();
  out.resize(header + 4 * static_cast<std::size_t>(M.size()));
  char* p = out.data() + header;
  for (Index r = 0; r < M.rows(); ++r) {
    for (Index c = 0; c < M.cols(); ++c, p += 4) put_f32(p, M(r, c));
  }
  return out;
}

ViewParams apply_params_json(const std::string& body, const ViewParams& current,
                             std::int64_t component_count) {
  json j;
  try {
    j = json::parse(body);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    throw BadRequest(std::string("body is not JSON: ") + e.what());
  }
  if (!j.is_object()) throw BadRequest("body: expected a JSON object of parameters");
  ViewParams p = current;
  synth::EditSpec& e = p.edit;
  bool alpha_given = false;
  bool beta_given = false;
  for (const auto& [key, v] : j.items()) {
    if (key == "mode") {
      e.mode = enum_of(v, key, synth::parse_edit_mode);
    } else if (key == "alpha") {
      e.alpha = optional_number(v, key);
      alpha_given = true;
    } else if (key == "beta") {
      e.beta = optional_number(v, key);
      beta_given = true;
    } else if (key == "constraint") {
      if (!v.is_boolean()) bad(key, "expected true or false");
      e.constrain = v.get<bool>();
    } else if (key == "p") {
      const double x = number_of(v, key);
      if (!(x > 0 && x <= 1)) bad(key, "expected a fraction in (0, 1]");
      e.selection.p = x;
    } else if (key == "selection") {
      const auto mode = enum_of(v, key, synth::parse_selection_mode);
      if (mode == synth::SelectionMode::Components) {
        bad(key, "expected all, per_frame or per_interval (use solo for chosen components)");
      }
      e.selection.mode = mode;
    } else if (key == "measure") {
      e.selection.measure = enum_of(v, key, synth::parse_interval_measure);
    } else if (key == "rank_on") {
      e.selection.rank_on = enum_of(v, key, synth::parse_rank_on);
    } else if (key == "split") {
      const Index s = integer_of(v, key);
      if (s < 0) bad(key, "expected a frame count ≥ 0 (0 = one interval)");
      e.selection.split = s;
    } else if (key == "mapping") {
      e.mapping = enum_of(v, key, synth::parse_range_mapping);
    } else if (key == "target_frames") {
      e.target_frames = range_of(v, key);
    } else if (key == "source_frames") {
      if (e.sources.empty()) bad(key, "the edit has no source");
      e.sources[0].frames = range_of(v, key);
    } else if (key == "sources_frames") {
      if (!v.is_array() || v.size() != e.sources.size()) {
        bad(key, "expected one [begin, end] per source (" + std::to_string(e.sources.size()) + ")");
      }
      for (std::size_t k = 0; k < e.sources.size(); ++k) {
        e.sources[k].frames = range_of(v[k], key + "[" + std::to_string(k) + "]");
      }
    } else if (key == "edit") {
      // Chooses the edit (edit_index_json); nothing to change in it.
    } else if (key == "solo") {
      p.solo = components_of(v, key, component_count);
    } else if (key == "mute") {
      p.mute = components_of(v, key, component_count);
    } else {
      bad(key,
          "unknown parameter (expected edit, mode, alpha, beta, constraint, p, selection, "
          "measure, rank_on, split, mapping, target_frames, source_frames, sources_frames, solo "
          "or mute)");
    }
  }
  // With the constraint on, α decides and β follows from α + pβ = 1 (METHOD.md (14)); the page
  // sends both, so a given α clears β rather than over-determining the pair.
  if (e.constrain && e.alpha && (alpha_given || !beta_given)) e.beta.reset();
  if (e.constrain && !alpha_given && beta_given && e.beta) e.alpha.reset();
  return p;
}

std::optional<std::size_t> edit_index_json(const std::string& body, std::size_t edit_count) {
  json j;
  try {
    j = json::parse(body);
  } catch (const json::exception& e) {
    throw BadRequest(std::string("body is not JSON: ") + e.what());
  }
  if (!j.is_object()) throw BadRequest("body: expected a JSON object of parameters");
  if (!j.contains("edit")) return std::nullopt;
  const Index k = integer_of(j["edit"], "edit");
  if (k < 0 || static_cast<std::size_t>(k) >= edit_count) {
    bad("edit", "edit " + std::to_string(k) + " is not in [0, " + std::to_string(edit_count) + ")");
  }
  return static_cast<std::size_t>(k);
}

synth::EditSpec effective_edit(const ViewParams& params, std::int64_t component_count) {
  synth::EditSpec e = params.edit;
  for (const auto* list : {&params.solo, &params.mute}) {
    for (int c : *list) {
      if (c < 0 || c >= component_count) {
        bad(list == &params.solo ? "solo" : "mute", "component " + std::to_string(c) +
                                                        " is not in [0, " +
                                                        std::to_string(component_count) + ")");
      }
    }
  }
  e.selection.solo = params.solo;
  e.selection.mute = params.mute;
  return e;
}

std::string params_to_json(const ViewParams& params) {
  const synth::EditSpec& e = params.edit;
  json j;
  j["mode"] = synth::to_string(e.mode);
  j["alpha"] = e.alpha ? json(*e.alpha) : json(nullptr);
  j["beta"] = e.beta ? json(*e.beta) : json(nullptr);
  j["constraint"] = e.constrain;
  j["p"] = e.selection.p;
  j["selection"] = synth::to_string(e.selection.mode);
  j["measure"] = synth::to_string(e.selection.measure);
  j["rank_on"] = synth::to_string(e.selection.rank_on);
  j["split"] = e.selection.split;
  j["mapping"] = synth::to_string(e.mapping);
  j["target_frames"] = range_json(e.target_frames);
  j["source_frames"] = e.sources.empty() ? json(nullptr) : range_json(e.sources[0].frames);
  json sources = json::array();
  for (const auto& src : e.sources) sources.push_back(range_json(src.frames));
  j["sources_frames"] = sources;
  j["solo"] = params.solo;
  j["mute"] = params.mute;
  return j.dump();
}

}  // namespace clothmix::server
