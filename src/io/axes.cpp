#include "clothmix/io/axes.hpp"

#include <algorithm>
#include <cctype>
#include <string>

#include "clothmix/core/error.hpp"

namespace clothmix::io {

bool AxisMap::identity() const {
  return axis == std::array<int, 3>{0, 1, 2} && sign == std::array<double, 3>{1, 1, 1} &&
         scale == 1.0;
}

bool AxisMap::mirrors() const {
  // Parity of the permutation times the product of the signs.
  int inversions = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (axis[i] > axis[j]) ++inversions;
  const double det = (inversions % 2 ? -1.0 : 1.0) * sign[0] * sign[1] * sign[2];
  return det < 0;
}

AxisMap import_map(const AxisOptions& axes) {
  AxisMap m;
  const bool left = axes.handedness == Handedness::Left;
  if (axes.up == UpAxis::Y) {
    m.axis = {0, 1, 2};
    m.sign = {1, 1, left ? -1.0 : 1.0};
  } else {
    // Z-up right-handed: (x, y, z) -> (x, z, -y); left-handed mirrors the depth axis y first.
    m.axis = {0, 2, 1};
    m.sign = {1, 1, left ? 1.0 : -1.0};
  }
  m.scale = axes.scale;
  return m;
}

AxisMap export_map(const AxisOptions& axes) {
  const AxisMap in = import_map(axes);
  AxisMap out;
  for (int k = 0; k < 3; ++k) {
    // in: out[k] = s_k in[a_k]  =>  inverse: in[a_k] = s_k out[k].
    out.axis[in.axis[k]] = k;
    out.sign[in.axis[k]] = in.sign[k];
  }
  out.scale = 1.0 / axes.scale;
  return out;
}

void apply(const AxisMap& map, Eigen::Ref<Eigen::Matrix3Xd> points) {
  if (map.identity()) return;
  for (Index i = 0; i < points.cols(); ++i) {
    const Vec3 p = points.col(i);
    for (int k = 0; k < 3; ++k) {
      double v = p(map.axis[k]);
      if (map.sign[k] < 0) v = -v;
      if (map.scale != 1.0) v *= map.scale;
      points(k, i) = v;
    }
  }
}

void apply_frames(const AxisMap& map, Frames& x) {
  if (map.identity()) return;
  for (Index j = 0; j < x.cols(); ++j) apply(map, frame_points(x, j));
}

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}
}  // namespace

UpAxis parse_up_axis(const std::string& text) {
  const auto t = lower(text);
  if (t == "y") return UpAxis::Y;
  if (t == "z") return UpAxis::Z;
  throw UsageError("up axis '" + text + "' (expected y or z)");
}

Handedness parse_handedness(const std::string& text) {
  const auto t = lower(text);
  if (t == "right" || t == "r") return Handedness::Right;
  if (t == "left" || t == "l") return Handedness::Left;
  throw UsageError("handedness '" + text + "' (expected right or left)");
}

}  // namespace clothmix::io
