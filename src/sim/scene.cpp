#include "clothmix/sim/scene.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <toml.hpp>

#include "clothmix/core/error.hpp"
#include "clothmix/io/motion_io.hpp"
#include "clothmix/io/text_file.hpp"
#include "clothmix/io/toml_table.hpp"
#include "clothmix/mesh/grid.hpp"

namespace clothmix::sim {

// ---------------------------------------------------------------------------------------------
// Materials.

std::vector<std::string> material_preset_names() {
  return {"cotton", "silk", "denim", "leather", "paper", "foil"};
}

Material material_preset(const std::string& name) {
  Material m;
  m.name = name;
  if (name == "cotton") {
    // defaults
  } else if (name == "silk") {
    m.density = 0.08;
    m.stretch_stiffness = 3000;
    m.shear_stiffness = 80;
    m.bend_stiffness = 2e-6;
    m.bend_damping = 0.01;
  } else if (name == "denim") {
    m.density = 0.40;
    m.stretch_stiffness = 20000;
    m.shear_stiffness = 1500;
    m.bend_stiffness = 2e-4;
  } else if (name == "leather") {
    m.density = 0.90;
    m.stretch_stiffness = 40000;
    m.shear_stiffness = 5000;
    m.bend_stiffness = 2e-3;
    m.bend_damping = 0.05;
  } else if (name == "paper") {
    m.density = 0.08;
    m.stretch_stiffness = 100000;
    m.shear_stiffness = 40000;
    m.bend_stiffness = 5e-4;
    m.stretch_damping = 0.001;
    m.shear_damping = 0.001;
    m.bend_damping = 0.05;
  } else if (name == "foil") {
    m.density = 0.045;
    m.stretch_stiffness = 100000;
    m.shear_stiffness = 40000;
    m.bend_stiffness = 1e-4;
    m.stretch_damping = 0.001;
    m.shear_damping = 0.001;
    m.bend_damping = 0.2;
  } else {
    throw InputError(Location{{}, {}, {}, "material"}, fmt::format("unknown material '{}'", name),
                     "one of cotton, silk, denim, leather, paper, foil");
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Pins and colliders.

Vec3 PinPath::offset(double t) const {
  Vec3 off = Vec3::Zero();
  if (!keys.empty()) {
    if (t <= keys.front().first) {
      off = keys.front().second;
    } else if (t >= keys.back().first) {
      off = keys.back().second;
    } else {
      for (std::size_t k = 0; k + 1 < keys.size(); ++k) {
        const auto& [t0, p0] = keys[k];
        const auto& [t1, p1] = keys[k + 1];
        if (t >= t0 && t <= t1) {
          const double s = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0;
          off = (1 - s) * p0 + s * p1;
          break;
        }
      }
    }
  }
  if (frequency != 0) off += amplitude * std::sin(2 * std::numbers::pi * frequency * t + phase);
  return off;
}

double Collider::distance(const Vec3& p, Vec3* normal) const {
  switch (type) {
    case ColliderType::Ground:
      *normal = Vec3::UnitY();
      return p.y() - height;
    case ColliderType::Sphere: {
      const Vec3 d = p - center;
      const double l = d.norm();
      *normal = l > 0 ? Vec3(d / l) : Vec3::UnitY();
      return l - radius;
    }
    case ColliderType::Capsule: {
      const Vec3 ab = end - center;
      const double l2 = ab.squaredNorm();
      const double s = l2 > 0 ? std::clamp((p - center).dot(ab) / l2, 0.0, 1.0) : 0.0;
      const Vec3 d = p - (center + s * ab);
      const double l = d.norm();
      *normal = l > 0 ? Vec3(d / l) : Vec3::UnitY();
      return l - radius;
    }
  }
  *normal = Vec3::UnitY();
  return 0;
}

double push_out_of_colliders(const std::vector<Collider>& colliders, Points& x, Points& v,
                             Index i) {
  double deepest = 0;
  for (const auto& c : colliders) {
    Vec3 nrm;
    const double d = c.distance(x.col(i), &nrm);
    if (d < 0) {
      deepest = std::min(deepest, d);
      x.col(i) -= d * nrm;
      const double vn = v.col(i).dot(nrm);
      if (vn < 0) v.col(i) -= vn * nrm;
    }
  }
  return deepest;
}

// ---------------------------------------------------------------------------------------------
// Validation.

void validate(const Scene& s) {
  const auto fail = [&](const std::string& key, const std::string& what,
                        const std::string& expected) {
    throw InputError(Location{s.source, {}, {}, key}, what, expected);
  };
  mesh::validate(s.mesh, s.source);
  if (s.mesh.vertex_count() < 3 || s.mesh.triangle_count() < 1)
    fail("cloth", "the cloth mesh is empty", "at least one triangle");
  if (!(s.fps > 0) || !std::isfinite(s.fps)) fail("fps", "fps must be positive", "fps > 0");
  if (s.frames < 1) fail("frames", fmt::format("{} frames", s.frames), "frames ≥ 1");
  if (s.steps_per_frame < 1 || s.steps_per_frame > 1000)
    fail("steps_per_frame", fmt::format("{} steps per frame", s.steps_per_frame), "1..1000");
  const auto& m = s.material;
  if (!(m.density > 0)) fail("material.density", "density must be positive", "kg/m² > 0");
  if (!(m.stretch_stiffness >= 0) || !(m.shear_stiffness >= 0) || !(m.bend_stiffness >= 0))
    fail("material", "stiffnesses must be non-negative", "≥ 0");
  if (!(m.stretch_damping >= 0) || !(m.shear_damping >= 0) || !(m.bend_damping >= 0))
    fail("material", "damping must be non-negative", "≥ 0 s");
  if (!(m.strain_limit >= 0)) fail("material.strain_limit", "strain_limit is negative", "≥ 0");
  if (!(m.max_strain > 0)) fail("material.max_strain", "max_strain must be positive", "> 0");
  for (std::size_t p = 0; p < s.pins.size(); ++p)
    for (int v : s.pins[p].vertices)
      if (v < 0 || v >= s.mesh.vertex_count())
        fail(fmt::format("pin[{}].vertices", p), fmt::format("vertex {} out of range", v),
             fmt::format("0..{}", s.mesh.vertex_count() - 1));
  for (std::size_t c = 0; c < s.colliders.size(); ++c) {
    if (s.colliders[c].type != ColliderType::Ground && !(s.colliders[c].radius > 0))
      fail(fmt::format("collider[{}].radius", c), "radius must be positive", "> 0");
    if (!(s.colliders[c].friction >= 0))
      fail(fmt::format("collider[{}].friction", c), "friction must be non-negative", "≥ 0");
  }
  if (s.initial_velocity.cols() != 0 && s.initial_velocity.cols() != s.mesh.vertex_count())
    fail("cloth.velocity", "initial velocity count differs from the vertex count",
         "one per vertex");
  if (!(s.solver.cg_tolerance >= 0) || s.solver.cg_max_iterations < 1 ||
      s.solver.max_halvings < 0 || !(s.solver.thickness >= 0) || !(s.solver.max_speed > 0) ||
      s.solver.landing_levels < 0 || !(s.solver.landing_over_band >= 0) ||
      !(s.solver.landing_min_edge >= 0))
    fail("solver", "invalid solver settings",
         "tolerance ≥ 0 (0 = automatic), positive iterations and speed, landing levels, "
         "fraction and edge ≥ 0");
  if (s.solver.self_collision && (!(s.solver.self_thickness > 0) ||
                                  !(s.solver.self_friction >= 0) || s.solver.self_sweeps < 1))
    fail("solver.self_thickness", "invalid self-collision settings",
         "self_thickness > 0, self_friction ≥ 0, self_sweeps ≥ 1");
}

// ---------------------------------------------------------------------------------------------
// TOML parsing.

namespace {

using TValue = toml::value;

using Reader = io::TomlTable;

mesh::GridPlane parse_plane(Reader& r, const std::string& k) {
  const std::string s = r.string_or(k, "XZ");
  if (s == "XZ" || s == "xz") return mesh::GridPlane::XZ;
  if (s == "XY" || s == "xy") return mesh::GridPlane::XY;
  r.fail(k, r.find(k), fmt::format("unknown plane '{}'", s), "\"XZ\" or \"XY\"");
}

struct GridInfo {
  bool is_grid = false;
  int nx = 0, ny = 0;
};

std::vector<int> select_side(const GridInfo& g, const std::string& side, bool corners) {
  std::vector<int> out;
  const auto at = [&](int i, int j) { return j * g.nx + i; };
  if (side == "left" || side == "right") {
    const int i = side == "left" ? 0 : g.nx - 1;
    for (int j = 0; j < g.ny; ++j)
      if (!corners || j == 0 || j == g.ny - 1) out.push_back(at(i, j));
  } else {
    const int j = side == "top" ? 0 : g.ny - 1;
    for (int i = 0; i < g.nx; ++i)
      if (!corners || i == 0 || i == g.nx - 1) out.push_back(at(i, j));
  }
  return out;
}

PinPath parse_path(Reader& r) {
  PinPath p;
  if (const TValue* keys = r.find("keys")) {
    if (!keys->is_array()) r.fail("keys", keys, "keys is not an array", "[[t, dx, dy, dz], ...]");
    double last = -HUGE_VAL;
    for (const auto& k : keys->as_array()) {
      if (!k.is_array() || k.as_array().size() != 4)
        r.fail("keys", &k, "a key is not [t, dx, dy, dz]",
               "[[t, dx, dy, dz], ...] (seconds, metres)");
      const auto& a = k.as_array();
      const double t = r.to_number("keys", a[0], 0, HUGE_VAL);
      if (t < last) r.fail("keys", &k, "key times decrease", "keys sorted by time");
      last = t;
      Vec3 off;
      for (int i = 0; i < 3; ++i)
        off(i) = r.to_number("keys", a[static_cast<std::size_t>(i + 1)], -HUGE_VAL, HUGE_VAL);
      p.keys.emplace_back(t, off);
    }
  }
  p.amplitude = r.vec3_or("amplitude", Vec3::Zero());
  p.frequency = r.number_or("frequency", 0.0, 0.0, 1000.0);
  p.phase = r.number_or("phase", 0.0);
  r.finish("keys, amplitude, frequency, phase");
  return p;
}

Mat3 rotation(const Vec3& axis, double degrees) {
  if (axis.norm() == 0) return Mat3::Identity();
  return Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, axis.normalized())
      .toRotationMatrix();
}

}  // namespace

Scene parse_scene(const std::string& toml_text, const std::string& source,
                  const std::string& base_dir, const SceneOverrides& o) {
  const TValue root = io::parse_toml(toml_text, source);

  Scene s;
  s.source = source;
  Reader top(root, "", source);
  s.name = top.string_or("name", std::filesystem::path(source).stem().string());
  s.fps = top.number_or("fps", 24.0, 1e-3, 1e4);
  s.frames = static_cast<int>(top.integer_or("frames", 120, 1, 1000000));
  s.steps_per_frame = static_cast<int>(top.integer_or("steps_per_frame", 1, 1, 1000));
  s.seed = static_cast<std::uint64_t>(top.integer_or("seed", 1, 0, INT64_MAX));
  s.gravity = top.vec3_or("gravity", Vec3(0, -9.81, 0));
  if (o.frames) s.frames = *o.frames;
  if (o.steps_per_frame) s.steps_per_frame = *o.steps_per_frame;
  if (o.seed) s.seed = *o.seed;

  // Cloth mesh.
  GridInfo gi;
  const TValue* cloth_v = top.find("cloth");
  if (!cloth_v)
    top.fail("cloth", nullptr, "missing [cloth] table", "a [cloth] table with grid or obj");
  {
    Reader cloth(*cloth_v, "cloth", source);
    const TValue* grid_v = cloth.find("grid");
    const TValue* obj_v = cloth.find("obj");
    if ((grid_v != nullptr) == (obj_v != nullptr))
      cloth.fail("grid", grid_v ? grid_v : obj_v, "give exactly one of cloth.grid and cloth.obj",
                 "cloth.grid = {...} or cloth.obj = \"mesh.obj\"");
    if (grid_v) {
      Reader g(*grid_v, "cloth.grid", source);
      mesh::GridOptions go;
      go.width = g.number_or("width", 2.0, 1e-6, 1e6);
      go.height = g.number_or("height", go.width, 1e-6, 1e6);
      const int res = static_cast<int>(g.integer_or("resolution", 16, 2, 4096));
      go.nx = static_cast<int>(g.integer_or("nx", res, 2, 4096));
      go.ny = static_cast<int>(g.integer_or("ny", res, 2, 4096));
      if (o.resolution) {
        if (*o.resolution < 2 || *o.resolution > 4096)
          throw InputError(Location{source, {}, {}, "resolution"},
                           fmt::format("resolution {} out of range", *o.resolution), "2..4096");
        go.nx = go.ny = *o.resolution;
      }
      go.plane = parse_plane(g, "plane");
      go.origin = g.vec3_or("origin", Vec3::Zero());
      g.finish("width, height, resolution, nx, ny, plane, origin");
      s.mesh = mesh::make_grid(go);
      gi = {true, go.nx, go.ny};
    } else {
      if (!obj_v->is_string())
        cloth.fail("obj", obj_v, "cloth.obj is not a string", "a path to an OBJ file");
      if (o.resolution)
        throw InputError(Location{source, {}, {}, "cloth.obj"},
                         "a resolution was given but the cloth is an OBJ mesh",
                         "a grid cloth for --resolution");
      std::filesystem::path p(obj_v->as_string().str);
      if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
      s.mesh = io::read_obj(p.string());
    }
    const double tilt = cloth.number_or("tilt_degrees", 0.0, -360, 360);
    const Vec3 axis = cloth.vec3_or("tilt_axis", Vec3::UnitX());
    const Vec3 translate = cloth.vec3_or("translate", Vec3::Zero());
    const Vec3 vel = cloth.vec3_or("velocity", Vec3::Zero());
    cloth.finish("grid, obj, tilt_degrees, tilt_axis, translate, velocity");
    if (tilt != 0) {
      if (axis.norm() == 0)
        cloth.fail("tilt_axis", nullptr, "tilt axis is zero", "a non-zero axis");
      const Vec3 c = s.mesh.V.rowwise().mean();
      const Mat3 rot = rotation(axis, tilt);
      s.mesh.V = (rot * (s.mesh.V.colwise() - c)).colwise() + c;
    }
    s.mesh.V.colwise() += translate;
    if (!vel.isZero()) s.initial_velocity = vel.replicate(1, s.mesh.vertex_count());
  }

  // Material.
  {
    std::string preset = "cotton";
    const TValue* mv = top.find("material");
    if (mv && mv->is_string()) {
      preset = mv->as_string().str;
      mv = nullptr;
    }
    std::optional<Reader> mr;
    if (mv) {
      mr.emplace(*mv, "material", source);
      preset = mr->string_or("preset", preset);
    }
    if (o.material) preset = *o.material;
    try {
      s.material = material_preset(preset);
    } catch (const InputError& e) {
      throw InputError(Location{source, {}, {}, mv ? "material.preset" : "material"}, e.problem(),
                       e.expected());
    }
    if (mr) {
      auto& m = s.material;
      m.density = mr->number_or("density", m.density, 1e-6, 1e4);
      m.stretch_stiffness = mr->number_or("stretch_stiffness", m.stretch_stiffness, 0, 1e9);
      m.shear_stiffness = mr->number_or("shear_stiffness", m.shear_stiffness, 0, 1e9);
      m.bend_stiffness = mr->number_or("bend_stiffness", m.bend_stiffness, 0, 1e3);
      m.stretch_damping = mr->number_or("stretch_damping", m.stretch_damping, 0, 10);
      m.shear_damping = mr->number_or("shear_damping", m.shear_damping, 0, 10);
      m.bend_damping = mr->number_or("bend_damping", m.bend_damping, 0, 10);
      m.strain_limit = mr->number_or("strain_limit", m.strain_limit, 0, 10);
      m.max_strain = mr->number_or("max_strain", m.max_strain, 1e-6, 10);
      mr->finish(
          "preset, density, stretch_stiffness, shear_stiffness, bend_stiffness, "
          "stretch_damping, shear_damping, bend_damping, strain_limit, max_strain");
    }
  }

  // Pins.
  if (const TValue* pv = top.find("pin")) {
    if (!pv->is_array()) top.fail("pin", pv, "pin is not an array of tables", "[[pin]] tables");
    std::size_t idx = 0;
    for (const auto& item : pv->as_array()) {
      const std::string pre = fmt::format("pin[{}]", idx++);
      Reader pr(item, pre, source);
      PinSet ps;
      std::set<int> verts;
      const std::string side = pr.string_or("side", "");
      const bool corners = pr.boolean_or("corners", false);
      if (!side.empty()) {
        if (side != "left" && side != "right" && side != "top" && side != "bottom")
          pr.fail("side", pr.find("side"), fmt::format("unknown side '{}'", side),
                  "left, right, top or bottom");
        if (!gi.is_grid)
          pr.fail("side", pr.find("side"), "side needs a grid cloth",
                  "vertices or near for an OBJ");
        for (int v : select_side(gi, side, corners)) verts.insert(v);
      }
      if (const TValue* vv = pr.find("vertices")) {
        if (!vv->is_array()) pr.fail("vertices", vv, "vertices is not an array", "[i, j, ...]");
        for (const auto& e : vv->as_array()) {
          if (!e.is_integer() || e.as_integer() < 0 || e.as_integer() >= s.mesh.vertex_count())
            pr.fail("vertices", &e, "bad vertex index",
                    fmt::format("integers in 0..{}", s.mesh.vertex_count() - 1));
          verts.insert(static_cast<int>(e.as_integer()));
        }
      }
      if (pr.has("near")) {
        const Vec3 c = pr.vec3_or("near", Vec3::Zero());
        const double rad = pr.number_or("radius", 0.0, 0, 1e6);
        for (Index i = 0; i < s.mesh.vertex_count(); ++i)
          if ((s.mesh.V.col(i) - c).norm() <= rad) verts.insert(static_cast<int>(i));
        if (verts.empty())
          pr.fail("near", nullptr, "no vertex within radius of the point",
                  "a point within radius of the cloth");
      }
      if (const TValue* path = pr.find("path")) {
        Reader rr(*path, pre + ".path", source);
        ps.path = parse_path(rr);
      }
      pr.finish("side, corners, vertices, near, radius, path");
      if (verts.empty())
        pr.fail("side", nullptr, "the pin selects no vertex", "side, vertices or near");
      ps.vertices.assign(verts.begin(), verts.end());
      s.pins.push_back(std::move(ps));
    }
  }

  // Colliders.
  if (const TValue* cv = top.find("collider")) {
    if (!cv->is_array())
      top.fail("collider", cv, "collider is not an array of tables", "[[collider]] tables");
    std::size_t idx = 0;
    for (const auto& item : cv->as_array()) {
      const std::string pre = fmt::format("collider[{}]", idx++);
      Reader cr(item, pre, source);
      Collider c;
      const std::string type = cr.string_or("type", "");
      if (type == "ground") {
        c.type = ColliderType::Ground;
        c.height = cr.number_or("height", 0.0);
      } else if (type == "sphere") {
        c.type = ColliderType::Sphere;
        c.center = cr.vec3_or("center", Vec3::Zero());
        c.radius = cr.number_or("radius", 0.5, 1e-6, 1e6);
      } else if (type == "capsule") {
        c.type = ColliderType::Capsule;
        c.center = cr.vec3_or("a", Vec3::Zero());
        c.end = cr.vec3_or("b", Vec3::Zero());
        c.radius = cr.number_or("radius", 0.1, 1e-6, 1e6);
      } else {
        cr.fail("type", cr.find("type"),
                type.empty() ? "missing type" : fmt::format("unknown type '{}'", type),
                "\"ground\", \"sphere\" or \"capsule\"");
      }
      c.friction = cr.number_or("friction", 0.5, 0, 100);
      cr.finish(type == "ground"   ? "type, height, friction"
                : type == "sphere" ? "type, center, radius, friction"
                                   : "type, a, b, radius, friction");
      s.colliders.push_back(c);
    }
  }

  // Wind.
  s.wind.seed = s.seed;
  if (const TValue* wv = top.find("wind")) {
    Reader wr(*wv, "wind", source);
    auto& w = s.wind;
    w.velocity = wr.vec3_or("velocity", w.velocity);
    w.air_density = wr.number_or("air_density", w.air_density, 0, 100);
    w.drag_normal = wr.number_or("drag_normal", w.drag_normal, 0, 100);
    w.drag_tangential = wr.number_or("drag_tangential", w.drag_tangential, 0, 100);
    w.gust_amplitude = wr.number_or("gust_amplitude", w.gust_amplitude, 0, 10);
    w.gust_frequency = wr.number_or("gust_frequency", w.gust_frequency, 0, 100);
    w.turbulence = wr.number_or("turbulence", w.turbulence, 0, 10);
    w.seed = static_cast<std::uint64_t>(
        wr.integer_or("seed", static_cast<std::int64_t>(s.seed), 0, INT64_MAX));
    wr.finish(
        "velocity, air_density, drag_normal, drag_tangential, gust_amplitude, gust_frequency, "
        "turbulence, seed");
  }
  if (o.seed) s.wind.seed = *o.seed;

  // Solver.
  if (const TValue* sv = top.find("solver")) {
    Reader sr(*sv, "solver", source);
    auto& so = s.solver;
    so.cg_tolerance = sr.number_or("cg_tolerance", so.cg_tolerance, 1e-12, 1);
    so.cg_max_iterations =
        static_cast<int>(sr.integer_or("cg_max_iterations", so.cg_max_iterations, 1, 100000));
    so.max_halvings = static_cast<int>(sr.integer_or("max_halvings", so.max_halvings, 0, 20));
    so.thickness = sr.number_or("thickness", so.thickness, 0, 1);
    so.max_speed = sr.number_or("max_speed", so.max_speed, 1e-6, 1e6);
    const char* pc_default = so.preconditioner == PreconditionerType::Auto        ? "auto"
                             : so.preconditioner == PreconditionerType::Multigrid ? "multigrid"
                             : so.preconditioner == PreconditionerType::Cholesky  ? "cholesky"
                             : so.preconditioner == PreconditionerType::IncompleteCholesky ? "ichol"
                             : so.preconditioner == PreconditionerType::SymmetricGaussSeidel
                                 ? "sgs"
                                 : "jacobi";
    const std::string pc = sr.string_or("preconditioner", pc_default);
    if (pc == "auto") {
      so.preconditioner = PreconditionerType::Auto;
    } else if (pc == "multigrid") {
      so.preconditioner = PreconditionerType::Multigrid;
    } else if (pc == "cholesky") {
      so.preconditioner = PreconditionerType::Cholesky;
    } else if (pc == "ichol") {
      so.preconditioner = PreconditionerType::IncompleteCholesky;
    } else if (pc == "jacobi") {
      so.preconditioner = PreconditionerType::BlockJacobi;
    } else if (pc == "sgs") {
      so.preconditioner = PreconditionerType::SymmetricGaussSeidel;
    } else {
      sr.fail("preconditioner", sr.find("preconditioner"),
              fmt::format("unknown preconditioner '{}'", pc),
              "\"auto\", \"multigrid\", \"cholesky\", \"jacobi\", \"sgs\" or \"ichol\"");
    }
    so.refactor_interval =
        static_cast<int>(sr.integer_or("refactor_interval", so.refactor_interval, 0, 100000));
    so.refactor_iterations =
        static_cast<int>(sr.integer_or("refactor_iterations", so.refactor_iterations, 0, 100000));
    so.strain_limit_sweeps =
        static_cast<int>(sr.integer_or("strain_limit_sweeps", so.strain_limit_sweeps, 0, 1000));
    so.strain_limit_levels =
        static_cast<int>(sr.integer_or("strain_limit_levels", so.strain_limit_levels, 0, 30));
    so.strain_limit_relaxation =
        sr.number_or("strain_limit_relaxation", so.strain_limit_relaxation, 1, 1.99);
    so.limiter_held_weight = sr.number_or("limiter_held_weight", so.limiter_held_weight, 0, 1);
    so.limiter_pin_ramp =
        static_cast<int>(sr.integer_or("limiter_pin_ramp", so.limiter_pin_ramp, 0, 1000));
    so.static_friction_speed =
        sr.number_or("static_friction_speed", so.static_friction_speed, 1e-9, 1);
    so.landing_levels = static_cast<int>(sr.integer_or("landing_levels", so.landing_levels, 0, 6));
    so.landing_over_band = sr.number_or("landing_over_band", so.landing_over_band, 0, 1);
    so.late_contacts = sr.boolean_or("late_contacts", so.late_contacts);
    so.carry_substeps = sr.boolean_or("carry_substeps", so.carry_substeps);
    so.landing_min_edge = sr.number_or("landing_min_edge", so.landing_min_edge, 0, 1e3);
    so.self_collision = sr.boolean_or("self_collision", so.self_collision);
    so.self_thickness = sr.number_or("self_thickness", so.self_thickness, 1e-5, 1);
    so.self_friction = sr.number_or("self_friction", so.self_friction, 0, 10);
    so.self_sweeps = static_cast<int>(sr.integer_or("self_sweeps", so.self_sweeps, 1, 1000));
    so.self_strain_check = sr.boolean_or("self_strain_check", so.self_strain_check);
    so.self_crossing_check = sr.boolean_or("self_crossing_check", so.self_crossing_check);
    so.self_repulsion = sr.boolean_or("self_repulsion", so.self_repulsion);
    so.self_strain_rounds =
        static_cast<int>(sr.integer_or("self_strain_rounds", so.self_strain_rounds, 0, 100));
    so.self_edge_edge = sr.boolean_or("self_edge_edge", so.self_edge_edge);
    so.self_solve_friction = sr.boolean_or("self_solve_friction", so.self_solve_friction);
    sr.finish(
        "cg_tolerance, cg_max_iterations, max_halvings, thickness, max_speed, "
        "preconditioner, refactor_interval, refactor_iterations, strain_limit_sweeps, "
        "strain_limit_levels, strain_limit_relaxation, limiter_held_weight, limiter_pin_ramp, "
        "landing_levels, "
        "landing_over_band, landing_min_edge, late_contacts, carry_substeps, "
        "static_friction_speed, self_collision, "
        "self_thickness, self_friction, self_sweeps, self_strain_check, self_crossing_check, "
        "self_repulsion, self_strain_rounds, self_edge_edge, self_solve_friction");
  }

  top.finish(
      "name, fps, frames, steps_per_frame, seed, gravity, cloth, material, pin, collider, wind, "
      "solver");
  validate(s);
  return s;
}

Scene load_scene(const std::string& path, const SceneOverrides& overrides) {
  const std::string text = io::read_text_file(path, "scene file");
  const auto parent = std::filesystem::path(path).parent_path();
  return parse_scene(text, path, parent.empty() ? "." : parent.string(), overrides);
}

}  // namespace clothmix::sim
