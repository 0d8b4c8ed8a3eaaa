#pragma once
// The viewer's wire formats (docs/viewer.md): binary float32 buffers with a 16-byte header, and
// the mixing parameters as JSON. JSON stays inside src/ (nlohmann_json is a private dependency),
// so the parameter functions take and return JSON text.
#include <cstdint>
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

/// What the viewer controls: edit 0 of the recipe, plus solo / mute of components.
struct ViewParams {
  synth::EditSpec edit;   ///< the user's edit (selection as chosen in the page)
  std::vector<int> solo;  ///< components mixed alone (non-empty: selection = these components)
  std::vector<int> mute;  ///< components never mixed (needs selection "all")
};

/// Applies a JSON object of parameter changes (POST /api/params body) to `current` and returns
/// the result. Keys (all optional): mode, alpha, beta (number or null), constraint (bool), p,
/// selection ("all" | "per_frame" | "per_interval"), measure ("abs" | "squared"), rank_on
/// ("source" | "target"), split (frames ≥ 0), mapping ("clamp" | "loop" | "resample"),
/// target_frames / source_frames ([begin, end), 0 ≤ begin < end), solo / mute (component
/// indices < component_count). With the constraint on, a given α decides and β is derived.
/// Throws BadRequest naming the key and what was expected for anything else (unknown keys too).
ViewParams apply_params_json(const std::string& body, const ViewParams& current,
                             std::int64_t component_count);

/// The edit that is synthesised for `params`: solo → selection = Components(solo); mute with
/// selection "all" → Components(all but mute). Throws BadRequest for mute with another selection.
synth::EditSpec effective_edit(const ViewParams& params, std::int64_t component_count);

/// ViewParams as the JSON object the page receives (the same keys apply_params_json accepts).
std::string params_to_json(const ViewParams& params);

}  // namespace clothmix::server
