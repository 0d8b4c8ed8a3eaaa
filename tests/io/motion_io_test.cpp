#include "clothmix/io/motion_io.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clothmix/core/error.hpp"
#include "clothmix/io/npy.hpp"
#include "clothmix/io/vertex_cache.hpp"
#include "io_test_util.hpp"

namespace clothmix::io {
namespace {

using test::ScratchDir;
using test::thrown_message;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(MotionIo, every_cache_format_round_trips_exactly) {
  ScratchDir dir;
  const auto m = test::random_motion(5);
  for (const char* ext : {".pc2", ".mdd", ".npy"}) {
    const auto path = dir.file(std::string("wave") + ext);
    write_motion(path, m);
    const auto back = read_motion(path, {.fps = 30.0});
    EXPECT_EQ(back.X, m.X) << ext;
    EXPECT_EQ(back.mesh.F, m.mesh.F) << ext;
    EXPECT_EQ(back.mesh.uv, m.mesh.uv) << ext;
    EXPECT_EQ(back.vertex_count(), 9) << ext;
  }
  EXPECT_EQ(read_motion(dir.file("wave.mdd")).fps, 30.0);
  EXPECT_EQ(read_motion(dir.file("wave.mdd")).start_frame, 1.0);
  EXPECT_EQ(read_motion(dir.file("wave.pc2")).start_frame, 1.0);
}

TEST(MotionIo, chain_pc2_mdd_npy_obj_pc2_keeps_every_float) {
  ScratchDir dir;
  auto m = test::random_motion(3);
  m.start_frame = 0;
  write_motion(dir.file("a.pc2"), m);
  write_motion(dir.file("b.mdd"), read_motion(dir.file("a.pc2")));
  write_motion(dir.file("c.npy"), read_motion(dir.file("b.mdd")));
  write_motion(dir.file("d.obj"), read_motion(dir.file("c.npy")));
  write_motion(dir.file("e.pc2"), read_motion(dir.file("d.obj")));
  EXPECT_EQ(test::read_file(dir.file("a.pc2")), test::read_file(dir.file("e.pc2")));
}

TEST(MotionIo, axes_on_write_and_read_cancel) {
  ScratchDir dir;
  const auto m = test::random_motion(2);
  const AxisOptions z{.up = UpAxis::Z};
  write_motion(dir.file("z.pc2"), m, {.axes = z});
  const auto raw = read_pc2(dir.file("z.pc2"));
  EXPECT_EQ(raw.at(1, 4, 2), static_cast<float>(m.X(3 * 4 + 1, 1)));   // file z = clothmix y
  EXPECT_EQ(raw.at(1, 4, 1), static_cast<float>(-m.X(3 * 4 + 2, 1)));  // file y = −clothmix z
  EXPECT_EQ(read_motion(dir.file("z.pc2"), {.axes = z}).X, m.X);
}

TEST(MotionIo, cache_takes_topology_from_mesh_option) {
  ScratchDir dir;
  const auto m = test::random_motion(2);
  write_motion(dir.file("a.pc2"), m, {.write_topology_obj = false});
  write_obj(dir.file("topo.obj"), m.mesh);
  EXPECT_THAT(dir.files(), ElementsAre("a.pc2", "topo.obj"));
  const auto back = read_motion(dir.file("a.pc2"), {.mesh_path = dir.file("topo.obj")});
  EXPECT_EQ(back.mesh.F, m.mesh.F);
}

TEST(MotionIo, cache_without_topology_names_what_to_pass) {
  ScratchDir dir;
  write_motion(dir.file("a.pc2"), test::random_motion(2), {.write_topology_obj = false});
  const auto msg = thrown_message<InputError>([&] { read_motion(dir.file("a.pc2")); });
  EXPECT_THAT(msg, HasSubstr("a.pc2"));
  EXPECT_THAT(msg, HasSubstr("--mesh OBJ"));
  const auto points = read_motion(dir.file("a.pc2"), {.require_mesh = false});
  EXPECT_EQ(points.mesh.F.cols(), 0);
  EXPECT_EQ(points.vertex_count(), 9);
}

TEST(MotionIo, motion_rejects_mesh_with_other_vertex_count) {
  ScratchDir dir;
  write_motion(dir.file("a.pc2"), test::random_motion(2), {.write_topology_obj = false});
  write_obj(dir.file("small.obj"), test::random_motion(1, 2, 2).mesh);
  const auto msg = thrown_message<InputError>(
      [&] { read_motion(dir.file("a.pc2"), {.mesh_path = dir.file("small.obj")}); });
  EXPECT_THAT(msg, HasSubstr("cache has 9 vertices but mesh"));
  EXPECT_THAT(msg, HasSubstr("has 4"));
}

TEST(MotionIo, single_obj_is_a_one_frame_motion) {
  ScratchDir dir;
  write_obj(dir.file("m.obj"), test::random_motion(1).mesh);
  const auto m = read_motion(dir.file("m.obj"));
  EXPECT_EQ(m.frame_count(), 1);
  EXPECT_EQ(m.vertex_count(), 9);
}

TEST(MotionIo, unknown_extension_is_usage_error) {
  ScratchDir dir;
  EXPECT_THROW(read_motion(dir.file("a.fbx")), UsageError);
  EXPECT_THROW(write_motion(dir.file("a.fbx"), test::random_motion(1)), UsageError);
  EXPECT_TRUE(dir.files().empty());
}

TEST(MotionIo, invalid_motion_writes_nothing) {
  ScratchDir dir;
  auto m = test::random_motion(3);
  m.X(5, 2) = INFINITY;
  for (const char* name : {"a.pc2", "a.mdd", "a.npy", "a.obj", "a.glb"}) {
    const auto msg = thrown_message<InputError>([&] { write_motion(dir.file(name), m); });
    EXPECT_THAT(msg, HasSubstr("frame 2")) << name;
  }
  EXPECT_TRUE(dir.files().empty());
}

TEST(MotionIo, pc2_sample_rate_scales_fps) {
  ScratchDir dir;
  const auto m = test::random_motion(2);
  auto c = to_vertex_cache(m.X, 24, 0);
  c.sample_rate = 2.0f;
  write_pc2(dir.file("a.pc2"), c);
  write_obj(dir.file("a.obj"), m.mesh);
  EXPECT_EQ(read_motion(dir.file("a.pc2")).fps, 12.0);
}

}  // namespace
}  // namespace clothmix::io
