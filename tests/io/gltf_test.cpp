#include "clothmix/io/gltf.hpp"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cstring>
#include <sstream>

#include "clothmix/core/error.hpp"
#include "io_test_util.hpp"

namespace clothmix::io {
namespace {

using test::ScratchDir;

tinygltf::Model load(const std::string& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path)) << err;
  EXPECT_TRUE(err.empty()) << err;
  return model;
}

std::vector<float> floats(const tinygltf::Model& model, int accessor) {
  const auto& a = model.accessors[accessor];
  const auto& v = model.bufferViews[a.bufferView];
  const int comps = a.type == TINYGLTF_TYPE_VEC3 ? 3 : a.type == TINYGLTF_TYPE_VEC2 ? 2 : 1;
  std::vector<float> out(a.count * comps);
  std::memcpy(out.data(), model.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset,
              out.size() * 4);
  return out;
}

TEST(Gltf, writes_one_morph_target_per_frame_after_the_first) {
  ScratchDir dir;
  const auto m = test::random_motion(5, 3, 4);
  write_glb(dir.file("a.glb"), m);
  const auto model = load(dir.file("a.glb"));
  ASSERT_EQ(model.meshes.size(), 1u);
  const auto& prim = model.meshes[0].primitives[0];
  EXPECT_EQ(model.accessors[prim.attributes.at("POSITION")].count, 12u);
  EXPECT_EQ(model.accessors[prim.indices].count, static_cast<std::size_t>(m.mesh.F.size()));
  EXPECT_EQ(prim.targets.size(), 4u);
  EXPECT_EQ(prim.attributes.count("TEXCOORD_0"), 1u);
  ASSERT_EQ(model.animations.size(), 1u);
  const auto& sampler = model.animations[0].samplers[0];
  EXPECT_EQ(sampler.interpolation, "LINEAR");
  const auto times = floats(model, sampler.input);
  ASSERT_EQ(times.size(), 5u);
  EXPECT_FLOAT_EQ(times[4], static_cast<float>(4.0 / 30.0));
  EXPECT_EQ(floats(model, sampler.output).size(), 5u * 4u);
}

TEST(Gltf, base_plus_target_reproduces_each_frame) {
  ScratchDir dir;
  const auto m = test::random_motion(4);
  write_glb(dir.file("a.glb"), m);
  const auto model = load(dir.file("a.glb"));
  const auto& prim = model.meshes[0].primitives[0];
  const auto base = floats(model, prim.attributes.at("POSITION"));
  for (std::size_t j = 1; j < 4; ++j) {
    const auto d = floats(model, prim.targets[j - 1].at("POSITION"));
    for (std::size_t i = 0; i < base.size(); ++i)
      EXPECT_NEAR(base[i] + d[i], m.X(static_cast<Index>(i), static_cast<Index>(j)), 1e-6);
  }
  const auto weights = floats(model, model.animations[0].samplers[0].output);
  EXPECT_EQ(weights[2 * 3 + 1], 1.0f);  // keyframe 2 is one-hot on target 1
  EXPECT_EQ(weights[2 * 3 + 0], 0.0f);
}

TEST(Gltf, single_frame_has_no_animation) {
  ScratchDir dir;
  write_glb(dir.file("a.glb"), test::random_motion(1));
  const auto model = load(dir.file("a.glb"));
  EXPECT_TRUE(model.animations.empty());
  EXPECT_TRUE(model.meshes[0].primitives[0].targets.empty());
}

TEST(Gltf, rejects_invalid_motion_and_leaves_nothing) {
  ScratchDir dir;
  auto m = test::random_motion(2);
  m.X(0, 1) = std::nan("");
  EXPECT_THROW(write_glb(dir.file("a.glb"), m), InputError);
  EXPECT_TRUE(dir.files().empty());
}

}  // namespace
}  // namespace clothmix::io
