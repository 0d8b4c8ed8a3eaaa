#pragma once
// The viewer's wire formats (docs/viewer.md): binary float32 buffers with a 16-byte header, and
// the mixing parameters as JSON. JSON stays inside src/ (nlohmann_json is a private dependency),
// so the parameter functions take and return JSON text.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "clothmix/core/error.hpp"
#include "clothmix/synth/edit.hpp"

namespace clothmix::server {

/// A request the server refuses: answered with `status` (400 unless said otherwise) and
/// {"error": what()}.
class BadRequest : public Error {
 public:
  explicit BadRequest(const std::string& what, int status = 400) : Error(what), status_(status) {}
  int status() const noexcept { return status_; }

 private:
  int status_;
};

/// Version written in every binary header.
inline constexpr std::uint32_t kProtocolVersion = 1;

/// A binary buffer: magic (4 ASCII bytes), version, rows, columns (little-endian u32), then
/// rows × columns float32 little-endian values, row-major. `values(r, c)` supplies each value.
/// Magics: "CMXF" frames (rows = frames, columns = 3 × vertices), "CMXS" strain (rows = frames,
/// columns = vertices), "CMXC" component signals (rows = components, columns = all frames).
std::string encode_matrix_header(const char (&magic)[5], std::uint32_t rows, std::uint32_t columns);

/// A CMXF buffer of positions X (3N × F, column = frame): row f holds x0 y0 z0 x1 … of frame f,
/// so one frame is one contiguous block (the layout of a three.js position attribute).
std::string encode_frames(const Eigen::Ref<const Eigen::MatrixXd>& X);

/// A buffer of `magic` with `M` written row by row (rows × columns as in M).
std::string encode_rows(const char (&magic)[5], const Eigen::Ref<const Eigen::MatrixXd>& M);

/// What the viewer controls of one edit of the recipe: the edit, plus solo / mute of components
/// (layered on the edit's selection: SelectionSpec::solo / mute).
struct ViewParams {
  synth::EditSpec edit;   ///< the user's edit (selection as chosen in the page)
  std::vector<int> solo;  ///< non-empty: only these components can be mixed
  std::vector<int> mute;  ///< components never mixed
};

/// Applies a JSON object of parameter changes (POST /api/params body) to `current` and returns
/// the result. Keys (all optional): mode, alpha, beta (number or null), constraint (bool), p,
/// selection ("all" | "per_frame" | "per_interval"), measure ("abs" | "squared"), rank_on
/// ("source" | "target"), split (frames ≥ 0), mapping ("clamp" | "loop" | "resample"),
/// target_frames / source_frames ([begin, end), 0 ≤ begin < end; source_frames is the first
/// source's), sources_frames (one [begin, end) per source of the edit), solo / mute (component
/// indices < component_count), and edit (which edit: read by edit_index_json, ignored here).
/// With the constraint on, a given α decides and β is derived. Throws BadRequest naming the key
/// and what was expected for anything else (unknown keys too).
ViewParams apply_params_json(const std::string& body, const ViewParams& current,
                             std::int64_t component_count);

/// The "edit" key of a POST /api/params body: the index of the edit the other keys change (and
/// that the page shows), or std::nullopt when absent. Throws BadRequest when the body is not a
/// JSON object or the index is not an integer in [0, edit_count).
std::optional<std::size_t> edit_index_json(const std::string& body, std::size_t edit_count);

/// The edit that is synthesised for `params`: the edit with selection.solo / selection.mute set
/// from params.solo / params.mute (solo and mute act on top of any selection mode). Throws
/// BadRequest for a component index not in [0, component_count).
synth::EditSpec effective_edit(const ViewParams& params, std::int64_t component_count);

/// ViewParams as the JSON object the page receives (the same keys apply_params_json accepts).
std::string params_to_json(const ViewParams& params);

}  // namespace clothmix::server
