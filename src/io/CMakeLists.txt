clothmix_add_module(io
  SOURCES atomic_write.cpp axes.cpp binary.cpp npy.cpp vertex_cache.cpp obj.cpp obj_sequence.cpp
          gltf.cpp motion_io.cpp text_file.cpp toml_table.cpp
  DEPS clothmix_mesh
  PUBLIC_LIBS toml11::toml11
  PRIVATE_LIBS tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
               fmt::fmt)
