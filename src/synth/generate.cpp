#include "clothmix/synth/generate.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "clothmix/core/error.hpp"

namespace clothmix::synth {

namespace {
// Arc-length intervals of the wave's shape table over the cloth's extent L.
constexpr int kWaveIntervals = 512;
using Vec2 = Eigen::Vector2d;
}  // namespace

std::string to_string(GeneratorKind kind) {
  switch (kind) {
    case GeneratorKind::Wave:
      return "wave";
    case GeneratorKind::Sway:
      return "sway";
    case GeneratorKind::Twist:
      return "twist";
  }
  return "wave";
}

GeneratorKind parse_generator_kind(const std::string& text) {
  if (text == "wave") return GeneratorKind::Wave;
  if (text == "sway") return GeneratorKind::Sway;
  if (text == "twist") return GeneratorKind::Twist;
  throw UsageError("unknown generator kind '" + text + "' (expected wave, sway or twist)");
}

std::string to_string(Axis axis) {
  switch (axis) {
    case Axis::X:
      return "x";
    case Axis::Y:
      return "y";
    case Axis::Z:
      return "z";
  }
  return "x";
}

Axis parse_axis(const std::string& text) {
  if (text == "x" || text == "X") return Axis::X;
  if (text == "y" || text == "Y") return Axis::Y;
  if (text == "z" || text == "Z") return Axis::Z;
  throw UsageError("unknown axis '" + text + "' (expected x, y or z)");
}

void check_generate(const GenerateOptions& o) {
  if (!(o.period > 0) || !std::isfinite(o.period))
    throw UsageError("period " + std::to_string(o.period) + " (expected > 0 seconds)");
  if (!(o.fps > 0) || !std::isfinite(o.fps))
    throw UsageError("fps " + std::to_string(o.fps) + " (expected > 0)");
  if (o.frames < 1) throw UsageError("frames " + std::to_string(o.frames) + " (expected ≥ 1)");
  if (!std::isfinite(o.amplitude) || !std::isfinite(o.phase))
    throw UsageError("amplitude and phase must be finite");
  if (!(o.ramp >= 0) || !std::isfinite(o.ramp))
    throw UsageError("ramp " + std::to_string(o.ramp) + " (expected ≥ 0 seconds)");
  if (!(o.wavelength >= 0) || !std::isfinite(o.wavelength))
    throw UsageError("wavelength " + std::to_string(o.wavelength) + " (expected ≥ 0 metres)");
  if (o.kind == GeneratorKind::Twist && std::abs(o.amplitude) > std::numbers::pi) {
    throw UsageError("twist amplitude " + std::to_string(o.amplitude) +
                     " rad (expected |amplitude| ≤ π: more than a half turn tears the cloth)");
  }
  if (o.kind != GeneratorKind::Twist && o.direction == o.along) {
    throw UsageError("direction " + to_string(o.direction) + " equals the distance axis " +
                     to_string(o.along) + " (expected a direction across the cloth)");
  }
}

mesh::Motion generate(const mesh::TriMesh& rest, const GenerateOptions& o) {
  check_generate(o);
  const Index n = rest.vertex_count();
  if (n == 0) throw UsageError("cannot generate a motion of an empty mesh");
  const int ia = static_cast<int>(o.along);
  const int id = static_cast<int>(o.direction);
  const double cmin = rest.V.row(ia).minCoeff();
  const double length = rest.V.row(ia).maxCoeff() - cmin;
  if (!(length > 0)) {
    throw UsageError("the mesh has no extent along " + to_string(o.along) +
                     " (expected a cloth that extends away from its pinned edge)");
  }
  // The pinned edge: vertices at the minimum along `along`; its centre is the pivot.
  Vec3 pivot = Vec3::Zero();
  int pinned = 0;
  for (Index v = 0; v < n; ++v) {
    if (rest.V(ia, v) - cmin <= 1e-9 * length) {
      pivot += rest.V.col(v);
      ++pinned;
    }
  }
  pivot /= static_cast<double>(pinned);
  const double wavelength = o.wavelength > 0 ? o.wavelength : length;
  const double two_pi = 2 * std::numbers::pi;

  mesh::Motion m;
  m.mesh = rest;
  m.fps = o.fps;
  m.start_frame = 0;
  m.name = o.name;
  m.X.resize(3 * n, o.frames);
  for (Index f = 0; f < o.frames; ++f) {
    const double t = static_cast<double>(f) / o.fps;
    double ramp = 1;
    if (o.ramp > 0 && t < o.ramp) {
      const double x = t / o.ramp;
      ramp = x * x * (3 - 2 * x);
    }
    const double amp = o.amplitude * ramp;
    auto frame = frame_points(m.X, f);
    frame = rest.V;
    switch (o.kind) {
      case GeneratorKind::Wave: {
        // A bending wave: every material line along `along` keeps its length. Its tangent turns
        // by θ(d) = atan(∂u/∂d) of the lateral field u = A (d/L) sin(2π(t/T − d/λ) + φ), and the
        // shape is integrated along arc length from the pinned edge:
        //   along(d) = ∫₀ᵈ cos θ,  direction(d) = ∫₀ᵈ sin θ   (composite Simpson, exact table).
        const auto angle = [&](double d) {
          const double psi = two_pi * (t / o.period - d / wavelength) + o.phase;
          const double slope =
              amp * (std::sin(psi) / length - (d / length) * (two_pi / wavelength) * std::cos(psi));
          return std::atan(slope);
        };
        const auto simpson = [&](double d0, double d1) {
          const double t0 = angle(d0), tm = angle(0.5 * (d0 + d1)), t1 = angle(d1);
          const double w = (d1 - d0) / 6;
          return Vec2(w * (std::cos(t0) + 4 * std::cos(tm) + std::cos(t1)),
                      w * (std::sin(t0) + 4 * std::sin(tm) + std::sin(t1)));
        };
        std::vector<Vec2> table(static_cast<std::size_t>(kWaveIntervals) + 1, Vec2::Zero());
        const double h = length / kWaveIntervals;
        for (int k = 0; k < kWaveIntervals; ++k) {
          table[static_cast<std::size_t>(k) + 1] =
              table[static_cast<std::size_t>(k)] + simpson(k * h, (k + 1) * h);
        }
        for (Index v = 0; v < n; ++v) {
          const double dist = std::clamp(rest.V(ia, v) - cmin, 0.0, length);
          const int k = std::min(kWaveIntervals - 1, static_cast<int>(dist / h));
          const Vec2 at = table[static_cast<std::size_t>(k)] + simpson(k * h, dist);
          frame(ia, v) += at(0) - dist;
          frame(id, v) += at(1);
        }
        break;
      }
      case GeneratorKind::Sway: {
        const double theta = amp * std::sin(two_pi * t / o.period + o.phase);
        const double c = std::cos(theta), s = std::sin(theta);
        for (Index v = 0; v < n; ++v) {
          const double ra = rest.V(ia, v) - pivot(ia);
          const double rd = rest.V(id, v) - pivot(id);
          frame(ia, v) = pivot(ia) + c * ra - s * rd;
          frame(id, v) = pivot(id) + s * ra + c * rd;
        }
        break;
      }
      case GeneratorKind::Twist: {
        const int ib = (ia + 1) % 3;
        const int ic = (ia + 2) % 3;
        const double wave = amp * std::sin(two_pi * t / o.period + o.phase);
        for (Index v = 0; v < n; ++v) {
          const double theta = wave * (rest.V(ia, v) - cmin) / length;
          const double c = std::cos(theta), s = std::sin(theta);
          const double rb = rest.V(ib, v) - pivot(ib);
          const double rc = rest.V(ic, v) - pivot(ic);
          frame(ib, v) = pivot(ib) + c * rb - s * rc;
          frame(ic, v) = pivot(ic) + s * rb + c * rc;
        }
        break;
      }
    }
  }
  return m;
}

}  // namespace clothmix::synth
