#include "clothmix/io/gltf.hpp"

#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "clothmix/core/error.hpp"
#include "clothmix/io/atomic_write.hpp"

namespace clothmix::io {

namespace {

// Appends raw bytes to the single buffer, 4-byte aligned, and returns a new buffer view.
int add_view(tinygltf::Model& model, const void* data, std::size_t bytes, int target) {
  auto& buf = model.buffers[0].data;
  while (buf.size() % 4 != 0) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model& model, int view, int component, std::size_t count, int type,
                 std::vector<double> min = {}, std::vector<double> max = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.byteOffset = 0;
  a.componentType = component;
  a.count = count;
  a.type = type;
  a.minValues = std::move(min);
  a.maxValues = std::move(max);
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size() - 1);
}

// A VEC3 float accessor with the min/max glTF requires for POSITION (of the float32 values).
int add_vec3(tinygltf::Model& model, const std::vector<float>& xyz) {
  std::vector<double> lo(3, std::numeric_limits<double>::infinity());
  std::vector<double> hi(3, -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], static_cast<double>(xyz[i]));
    hi[i % 3] = std::max(hi[i % 3], static_cast<double>(xyz[i]));
  }
  const int view = add_view(model, xyz.data(), xyz.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
  return add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT, xyz.size() / 3,
                      TINYGLTF_TYPE_VEC3, lo, hi);
}

tinygltf::Model build(const mesh::Motion& motion) {
  mesh::validate(motion, motion.name);
  const Index n = motion.vertex_count();
  const Index frames = motion.frame_count();
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "clothmix";
  model.buffers.resize(1);

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  std::vector<std::uint32_t> indices(static_cast<std::size_t>(motion.mesh.F.size()));
  for (Index i = 0; i < motion.mesh.F.size(); ++i)
    indices[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(motion.mesh.F.data()[i]);
  if (!indices.empty()) {
    const int view =
        add_view(model, indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    prim.indices = add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, indices.size(),
                                TINYGLTF_TYPE_SCALAR);
  } else {
    prim.mode = TINYGLTF_MODE_POINTS;
  }

  std::vector<float> base(static_cast<std::size_t>(3 * n));
  for (Index i = 0; i < 3 * n; ++i) base[i] = static_cast<float>(motion.X(i, 0));
  prim.attributes["POSITION"] = add_vec3(model, base);
  if (motion.mesh.has_uv()) {
    std::vector<float> uv(static_cast<std::size_t>(2 * n));
    for (Index i = 0; i < n; ++i) {
      uv[2 * i] = static_cast<float>(motion.mesh.uv(0, i));
      uv[2 * i + 1] = static_cast<float>(motion.mesh.uv(1, i));
    }
    const int view = add_view(model, uv.data(), uv.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.attributes["TEXCOORD_0"] = add_accessor(model, view, TINYGLTF_COMPONENT_TYPE_FLOAT,
                                                 static_cast<std::size_t>(n), TINYGLTF_TYPE_VEC2);
  }
  // Morph target j − 1 = displacement of frame j from frame 0, in float32 (so that base +
  // displacement is frame j to float32 rounding).
  std::vector<float> delta(static_cast<std::size_t>(3 * n));
  for (Index j = 1; j < frames; ++j) {
    for (Index i = 0; i < 3 * n; ++i)
      delta[i] = static_cast<float>(static_cast<double>(static_cast<float>(motion.X(i, j))) -
                                    static_cast<double>(base[i]));
    prim.targets.push_back({{"POSITION", add_vec3(model, delta)}});
  }

  tinygltf::Mesh mesh;
  mesh.name = motion.name.empty() ? "clothmix" : motion.name;
  mesh.primitives.push_back(prim);
  if (frames > 1) {
    mesh.weights.assign(static_cast<std::size_t>(frames - 1), 0.0);
    tinygltf::Value::Array names;
    for (Index j = 1; j < frames; ++j) names.emplace_back("frame_" + std::to_string(j));
    tinygltf::Value::Object extras;
    extras["targetNames"] = tinygltf::Value(names);
    mesh.extras = tinygltf::Value(extras);
  }
  model.meshes.push_back(mesh);

  tinygltf::Node node;
  node.name = mesh.name;
  node.mesh = 0;
  tinygltf::Value::Object node_extras;
  node_extras["fps"] = tinygltf::Value(motion.fps);
  node_extras["start_frame"] = tinygltf::Value(motion.start_frame);
  node_extras["frames"] = tinygltf::Value(static_cast<int>(frames));
  node.extras = tinygltf::Value(node_extras);
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  if (frames > 1) {
    std::vector<float> times(static_cast<std::size_t>(frames));
    for (Index j = 0; j < frames; ++j) times[j] = static_cast<float>(j / motion.fps);
    const int tview = add_view(model, times.data(), times.size() * 4, 0);
    const int input = add_accessor(model, tview, TINYGLTF_COMPONENT_TYPE_FLOAT, times.size(),
                                   TINYGLTF_TYPE_SCALAR, {times.front()}, {times.back()});
    const auto targets = static_cast<std::size_t>(frames - 1);
    std::vector<float> weights(static_cast<std::size_t>(frames) * targets, 0.0f);
    for (std::size_t j = 1; j < static_cast<std::size_t>(frames); ++j)
      weights[j * targets + (j - 1)] = 1.0f;
    const int wview = add_view(model, weights.data(), weights.size() * 4, 0);
    const int output = add_accessor(model, wview, TINYGLTF_COMPONENT_TYPE_FLOAT, weights.size(),
                                    TINYGLTF_TYPE_SCALAR);
    tinygltf::Animation anim;
    anim.name = mesh.name;
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    anim.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = 0;
    channel.target_node = 0;
    channel.target_path = "weights";
    anim.channels.push_back(channel);
    model.animations.push_back(anim);
  }
  // Buffer views without a target: bufferView.target 0 is "unset" for tinygltf.
  return model;
}

}  // namespace

void write_glb(std::ostream& out, const mesh::Motion& motion) {
  const tinygltf::Model model = build(motion);
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false, /*writeBinary=*/true)) {
    throw IoError(motion.name, "tinygltf could not write the .glb");
  }
}

void write_glb(const std::string& path, const mesh::Motion& motion) {
  const tinygltf::Model model = build(motion);
  atomic_write(path, [&](std::ostream& out) {
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, out, false, true))
      throw IoError(path, "tinygltf could not write the .glb");
  });
}

}  // namespace clothmix::io
