#include "clothmix/synth/generate.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "clothmix/core/error.hpp"

namespace clothmix::synth {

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
      case GeneratorKind::Wave:
        for (Index v = 0; v < n; ++v) {
          const double dist = rest.V(ia, v) - cmin;
          frame(id, v) += amp * (dist / length) *
                          std::sin(two_pi * (t / o.period - dist / wavelength) + o.phase);
        }
        break;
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
