clothmix_add_module(io
  SOURCES atomic_write.cpp axes.cpp binary.cpp npy.cpp vertex_cache.cpp obj.cpp obj_sequence.cpp
          gltf.cpp motion_io.cpp text_file.cpp
  DEPS clothmix_mesh
  PRIVATE_LIBS tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
               fmt::fmt)
