#pragma once
// Procedural "designer" motions over a rest pose, the artificial motions the paper mixes with a
// simulation (METHOD.md §1, §4). For a flag pinned along one edge the displacement is zero on the
// pinned edge and grows with the distance d from it (measured along `along`), so the pinned
// vertices stay put. The motions are (nearly) isometric, as cloth is: the wave bends the cloth
// without stretching it, the sway is rigid, and the twist's stretch is bounded (see Twist).
#include <string>

#include "clothmix/mesh/motion.hpp"

namespace clothmix::synth {

enum class GeneratorKind {
  /// Travelling bending wave. The lateral field u(d) = A (d/L) sin(2π (t/T − d/λ) + φ) gives the
  /// tangent angle θ(d) = atan(∂u/∂d) of each material line along `along`, and the shape is
  /// integrated along arc length from the pinned edge (along(d) = ∫₀ᵈ cos θ, direction(d) =
  /// ∫₀ᵈ sin θ): lines keep their length (edge strain only from the mesh's chords, ~(κh)²/24),
  /// the lateral displacement is ≈ u for small slopes, and the free edge is drawn in as it bends.
  Wave,
  Sway,  ///< rigid rotation about the pinned edge line by θ(t) = A sin(2π t/T) (radians), the
         ///< edge line being the pinned edge's centre along the axis ⊥ to `along` and `direction`
  /// Rotation about the axis through the pinned edge's centre along `along`:
  /// θ(d, t) = A (d / L) sin(2π t/T) (radians). Not isometric: a line at distance r from the axis
  /// stretches by √(1 + (r A / L)²) − 1 at the peak (|A| ≤ π is enforced).
  Twist,
};

enum class Axis { X, Y, Z };

std::string to_string(GeneratorKind kind);                    ///< "wave", "sway", "twist"
GeneratorKind parse_generator_kind(const std::string& text);  ///< throws UsageError
std::string to_string(Axis axis);                             ///< "x", "y", "z"
Axis parse_axis(const std::string& text);                     ///< throws UsageError

struct GenerateOptions {
  GeneratorKind kind = GeneratorKind::Wave;
  /// Wave: peak displacement at the free edge (d = L), metres. Sway and Twist: peak angle, radians.
  double amplitude = 0.1;
  double period = 1.0;       ///< T, seconds per cycle (> 0)
  double wavelength = 0;     ///< Wave: λ in metres; 0 = the mesh's extent L along `along`
  Axis direction = Axis::Z;  ///< Wave and Sway: the displacement direction (⊥ to `along`)
  Axis along = Axis::X;      ///< distance axis: d = coordinate − its minimum (the pinned edge)
  Index frames = 120;        ///< F ≥ 1
  double fps = 24.0;         ///< > 0
  double phase = 0;          ///< radians added to the time argument
  /// Seconds over which the amplitude ramps up smoothly from 0 (so frame 0 equals the rest pose
  /// and the first velocities are small); 0 = no ramp.
  double ramp = 0;
  std::string name = "designer";  ///< Motion::name of the result
};

/// Throws UsageError for a non-positive period/fps/frames, a non-finite amplitude, a direction
/// equal to `along` for Wave / Sway, or a Twist amplitude beyond π.
void check_generate(const GenerateOptions& options);

/// A motion of `rest` (its V at t = 0 displaced; mesh copied into the result), 3N × F.
/// Deterministic; the weight w(d) = d / L is linear in the distance from the pinned edge.
mesh::Motion generate(const mesh::TriMesh& rest, const GenerateOptions& options);

}  // namespace clothmix::synth
