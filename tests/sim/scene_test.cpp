// Scene files: the shipped scenes load with overrides; bad scenes name the file, the key and what
// was expected.
#include "clothmix/sim/scene.hpp"

#include <gtest/gtest.h>

#include <string>

#include "clothmix/core/error.hpp"

namespace clothmix::sim {
namespace {

const std::string kScenes = std::string(CLOTHMIX_SOURCE_DIR) + "/scenes/";

const char* kMinimal = R"(
fps = 24
frames = 10
[cloth]
grid = { width = 1.0, resolution = 4 }
)";

InputError parse_error(const std::string& text) {
  try {
    parse_scene(text, "bad.toml");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return InputError(Location{}, "none");
}

TEST(Scene, ShippedScenesLoadWithOverrides) {
  for (const char* name : {"drop", "drape", "flag", "drape_self"}) {
    SceneOverrides o;
    o.frames = 5;
    o.resolution = 8;
    const Scene s = load_scene(kScenes + name + ".toml", o);
    EXPECT_EQ(s.frames, 5) << name;
    EXPECT_EQ(s.mesh.vertex_count(), 64) << name;
    EXPECT_TRUE(s.mesh.has_uv()) << name;
    EXPECT_EQ(s.name, name);
  }
  const Scene flag = load_scene(kScenes + "flag.toml", SceneOverrides{.resolution = 8});
  ASSERT_EQ(flag.pins.size(), 1u);
  EXPECT_EQ(flag.pins[0].vertices.size(), 8u);  // the left edge
  EXPECT_GT(flag.wind.velocity.norm(), 1.0);
  const Scene drape = load_scene(kScenes + "drape.toml");
  EXPECT_EQ(drape.colliders.size(), 2u);
}

TEST(Scene, MinimalSceneUsesDocumentedDefaults) {
  const Scene s = parse_scene(kMinimal, "min.toml");
  EXPECT_EQ(s.mesh.vertex_count(), 16);
  EXPECT_EQ(s.material.name, "cotton");
  EXPECT_EQ(s.steps_per_frame, 1);
  EXPECT_DOUBLE_EQ(s.gravity.y(), -9.81);
  EXPECT_TRUE(s.pins.empty());
}

TEST(Scene, MaterialPresetsExistAndDiffer) {
  for (const auto& n : material_preset_names()) {
    const Material m = material_preset(n);
    EXPECT_EQ(m.name, n);
    EXPECT_GT(m.density, 0);
    EXPECT_GT(m.stretch_stiffness, m.shear_stiffness);
  }
  EXPECT_GT(material_preset("paper").bend_stiffness, 10 * material_preset("cotton").bend_stiffness);
  EXPECT_LT(material_preset("silk").density, material_preset("denim").density);
  EXPECT_THROW(material_preset("velvet"), InputError);
}

TEST(Scene, UnknownKeyIsRejectedNamingFileAndKey) {
  const auto e = parse_error(std::string(kMinimal) + "[wind]\nspeed = 3\n");
  EXPECT_EQ(e.where().file, "bad.toml");
  EXPECT_EQ(e.where().key, "wind.speed");
  EXPECT_NE(std::string(e.what()).find("velocity"), std::string::npos) << e.what();
  const auto top = parse_error("framez = 3\n" + std::string(kMinimal));
  EXPECT_EQ(top.where().key, "framez");
  EXPECT_TRUE(top.where().line.has_value());
}

TEST(Scene, MistypedValueNamesKeyAndExpectation) {
  const auto e = parse_error(R"(
frames = "many"
[cloth]
grid = { resolution = 4 }
)");
  EXPECT_EQ(e.where().key, "frames");
  EXPECT_EQ(e.expected(), "an integer");
  EXPECT_EQ(e.where().line, 2);
  const auto v = parse_error("gravity = [0, -9.81]\n" + std::string(kMinimal));
  EXPECT_EQ(v.where().key, "gravity");
}

TEST(Scene, OutOfRangeAndMissingValuesAreRejected) {
  EXPECT_EQ(parse_error("fps = -1\n[cloth]\ngrid = {}\n").where().key, "fps");
  EXPECT_EQ(parse_error("frames = 3\n").where().key, "cloth");
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[material]\npreset = \"velvet\"\n").where().key,
            "material.preset");
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[[collider]]\ntype = \"cube\"\n").where().key,
            "collider[0].type");
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[[pin]]\nvertices = [99]\n").where().key,
            "pin[0].vertices");
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[[pin]]\nside = \"up\"\n").where().key,
            "pin[0].side");
}

TEST(Scene, SyntaxErrorReportsTheLine) {
  const auto e = parse_error("fps = 24\nframes = = 3\n");
  EXPECT_EQ(e.where().file, "bad.toml");
  EXPECT_EQ(e.where().line, 2);
}

TEST(Scene, MissingFileIsAnIoError) {
  EXPECT_THROW(load_scene(kScenes + "does-not-exist.toml"), IoError);
}

TEST(Scene, PinsSelectGridSidesAndCorners) {
  const Scene s = parse_scene(std::string(kMinimal) +
                                  "[[pin]]\nside = \"top\"\ncorners = true\n"
                                  "[[pin]]\nside = \"right\"\n"
                                  "[pin.path]\nkeys = [[0, 0, 0, 0], [1, 0, 1, 0]]\n",
                              "pins.toml");
  ASSERT_EQ(s.pins.size(), 2u);
  EXPECT_EQ(s.pins[0].vertices, (std::vector<int>{0, 3}));
  EXPECT_EQ(s.pins[1].vertices, (std::vector<int>{3, 7, 11, 15}));
  EXPECT_TRUE(s.pins[0].path.is_static());
  EXPECT_FALSE(s.pins[1].path.is_static());
  EXPECT_NEAR(s.pins[1].path.offset(0.5).y(), 0.5, 1e-15);
  EXPECT_NEAR(s.pins[1].path.offset(2.0).y(), 1.0, 1e-15);
}

TEST(Scene, SelfCollisionKeys) {
  const Scene s = parse_scene(std::string(kMinimal) +
                                  "[solver]\nself_collision = true\nself_thickness = 0.004\n"
                                  "self_friction = 0.2\nself_sweeps = 5\n",
                              "self.toml");
  EXPECT_TRUE(s.solver.self_collision);
  EXPECT_EQ(s.solver.self_thickness, 0.004);
  EXPECT_EQ(s.solver.self_friction, 0.2);
  EXPECT_EQ(s.solver.self_sweeps, 5);
  EXPECT_TRUE(s.solver.self_strain_check);  // the defaults
  EXPECT_TRUE(s.solver.self_crossing_check);
  EXPECT_TRUE(s.solver.self_repulsion);
  EXPECT_EQ(s.solver.self_strain_rounds, 2);
  EXPECT_TRUE(s.solver.self_edge_edge);
  EXPECT_FALSE(s.solver.self_solve_friction);
  const Scene other = parse_scene(std::string(kMinimal) +
                                      "[solver]\nself_collision = true\n"
                                      "self_strain_check = false\n"
                                      "self_crossing_check = false\n"
                                      "self_repulsion = false\n"
                                      "self_strain_rounds = 0\n"
                                      "self_edge_edge = false\n"
                                      "self_solve_friction = true\n",
                                  "self.toml");
  EXPECT_FALSE(other.solver.self_strain_check);
  EXPECT_FALSE(other.solver.self_crossing_check);
  EXPECT_FALSE(other.solver.self_repulsion);
  EXPECT_EQ(other.solver.self_strain_rounds, 0);
  EXPECT_FALSE(other.solver.self_edge_edge);
  EXPECT_TRUE(other.solver.self_solve_friction);
  EXPECT_FALSE(parse_scene(kMinimal, "min.toml").solver.self_collision);
  const InputError e =
      parse_error(std::string(kMinimal) + "[solver]\nself_collision = true\nself_thickness = 0\n");
  EXPECT_EQ(e.where().key, "solver.self_thickness");
  EXPECT_TRUE(load_scene(kScenes + "drape_self.toml").solver.self_collision);
}

TEST(Scene, LimiterHeldWeightKey) {
  EXPECT_EQ(parse_scene(kMinimal, "min.toml").solver.limiter_held_weight, 0.2);
  EXPECT_EQ(parse_scene(std::string(kMinimal) + "[solver]\nlimiter_held_weight = 0\n", "min.toml")
                .solver.limiter_held_weight,
            0.0);
  const InputError e = parse_error(std::string(kMinimal) + "[solver]\nlimiter_held_weight = 1.5\n");
  EXPECT_EQ(e.where().key, "solver.limiter_held_weight");
}

TEST(Scene, LimiterPinRampKey) {
  EXPECT_EQ(parse_scene(kMinimal, "min.toml").solver.limiter_pin_ramp, 4);
  EXPECT_EQ(parse_scene(std::string(kMinimal) + "[solver]\nlimiter_pin_ramp = 0\n", "min.toml")
                .solver.limiter_pin_ramp,
            0);
  const InputError e = parse_error(std::string(kMinimal) + "[solver]\nlimiter_pin_ramp = -1\n");
  EXPECT_EQ(e.where().key, "solver.limiter_pin_ramp");
}

TEST(Scene, StrainLimitRelaxationKey) {
  EXPECT_EQ(parse_scene(kMinimal, "min.toml").solver.strain_limit_relaxation, 1.9);
  EXPECT_EQ(
      parse_scene(std::string(kMinimal) + "[solver]\nstrain_limit_relaxation = 1\n", "min.toml")
          .solver.strain_limit_relaxation,
      1.0);
  for (const char* bad : {"0.5", "2.0"})
    EXPECT_EQ(
        parse_error(std::string(kMinimal) + "[solver]\nstrain_limit_relaxation = " + bad + "\n")
            .where()
            .key,
        "solver.strain_limit_relaxation");
}

TEST(Scene, LandingSubStepKeys) {
  const Scene plain = parse_scene(kMinimal, "min.toml");
  EXPECT_EQ(plain.solver.landing_levels, 0);
  EXPECT_EQ(plain.solver.landing_over_band, 0.02);
  const Scene set = parse_scene(
      std::string(kMinimal) + "[solver]\nlanding_levels = 3\nlanding_over_band = 0.05\n",
      "min.toml");
  EXPECT_EQ(set.solver.landing_levels, 3);
  EXPECT_EQ(set.solver.landing_over_band, 0.05);
  EXPECT_EQ(plain.solver.landing_min_edge, 0.0);
  EXPECT_EQ(parse_scene(std::string(kMinimal) + "[solver]\nlanding_min_edge = 0.03\n", "min.toml")
                .solver.landing_min_edge,
            0.03);
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[solver]\nlanding_min_edge = -1\n").where().key,
            "solver.landing_min_edge");
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[solver]\nlanding_levels = 7\n").where().key,
            "solver.landing_levels");
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[solver]\nlanding_over_band = -0.1\n").where().key,
            "solver.landing_over_band");
  EXPECT_EQ(load_scene(kScenes + "drop.toml").solver.landing_levels, 2);
  EXPECT_EQ(load_scene(kScenes + "drop.toml").solver.landing_min_edge, 0.028);
  EXPECT_EQ(load_scene(kScenes + "drape.toml").solver.landing_levels, 0);
}

TEST(Scene, LateContactsKey) {
  EXPECT_TRUE(parse_scene(kMinimal, "min.toml").solver.late_contacts);
  EXPECT_FALSE(parse_scene(std::string(kMinimal) + "[solver]\nlate_contacts = false\n", "min.toml")
                   .solver.late_contacts);
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[solver]\nlate_contacts = 1\n").where().key,
            "solver.late_contacts");
}

TEST(Scene, CarrySubstepsKey) {
  EXPECT_TRUE(parse_scene(kMinimal, "min.toml").solver.carry_substeps);
  EXPECT_FALSE(parse_scene(std::string(kMinimal) + "[solver]\ncarry_substeps = false\n", "min.toml")
                   .solver.carry_substeps);
  EXPECT_EQ(parse_error(std::string(kMinimal) + "[solver]\ncarry_substeps = \"yes\"\n").where().key,
            "solver.carry_substeps");
}

TEST(Scene, StaticFrictionSpeedKey) {
  EXPECT_EQ(parse_scene(kMinimal, "min.toml").solver.static_friction_speed, 1e-3);
  EXPECT_EQ(
      parse_scene(std::string(kMinimal) + "[solver]\nstatic_friction_speed = 2e-4\n", "min.toml")
          .solver.static_friction_speed,
      2e-4);
  const InputError e = parse_error(std::string(kMinimal) + "[solver]\nstatic_friction_speed = 0\n");
  EXPECT_EQ(e.where().key, "solver.static_friction_speed");
}

TEST(Scene, StrainLimitLevelsKey) {
  EXPECT_EQ(parse_scene(kMinimal, "min.toml").solver.strain_limit_levels, 16);
  EXPECT_EQ(parse_scene(std::string(kMinimal) + "[solver]\nstrain_limit_levels = 0\n", "min.toml")
                .solver.strain_limit_levels,
            0);
  const InputError e = parse_error(std::string(kMinimal) + "[solver]\nstrain_limit_levels = 31\n");
  EXPECT_EQ(e.where().key, "solver.strain_limit_levels");
  const InputError f = parse_error(std::string(kMinimal) + "[solver]\nstrain_limit_levels = 2.5\n");
  EXPECT_EQ(f.where().key, "solver.strain_limit_levels");
}

TEST(Scene, ColliderDistances) {
  Collider g;
  Vec3 n;
  EXPECT_DOUBLE_EQ(g.distance(Vec3(1, 0.25, 2), &n), 0.25);
  EXPECT_EQ(n, Vec3::UnitY());
  Collider s{ColliderType::Sphere, 0, Vec3(0, 1, 0), Vec3::Zero(), 0.5, 0.3};
  EXPECT_NEAR(s.distance(Vec3(0, 2, 0), &n), 0.5, 1e-15);
  EXPECT_NEAR((n - Vec3::UnitY()).norm(), 0.0, 1e-15);
  Collider c{ColliderType::Capsule, 0, Vec3(0, 0, 0), Vec3(1, 0, 0), 0.1, 0.3};
  EXPECT_NEAR(c.distance(Vec3(0.5, 0.3, 0), &n), 0.2, 1e-15);
  EXPECT_NEAR(c.distance(Vec3(2, 0, 0), &n), 0.9, 1e-15);
}

TEST(Scene, AutoPreconditionerSwitchesToMultigridOnLargeMeshes) {
  EXPECT_EQ(parse_scene(kMinimal, "min.toml").solver.preconditioner, PreconditionerType::Auto);
  EXPECT_EQ(resolve_preconditioner(PreconditionerType::Auto, 65 * 65),
            PreconditionerType::SymmetricGaussSeidel);
  EXPECT_EQ(resolve_preconditioner(PreconditionerType::Auto, 129 * 129),
            PreconditionerType::Multigrid);
  EXPECT_EQ(resolve_preconditioner(PreconditionerType::Cholesky, 129 * 129),
            PreconditionerType::Cholesky);
  const Scene s =
      parse_scene(std::string(kMinimal) + "[solver]\npreconditioner = \"jacobi\"\n", "min.toml");
  EXPECT_EQ(s.solver.preconditioner, PreconditionerType::BlockJacobi);
  EXPECT_THROW(
      parse_scene(std::string(kMinimal) + "[solver]\npreconditioner = \"magic\"\n", "min.toml"),
      InputError);
}

}  // namespace
}  // namespace clothmix::sim
