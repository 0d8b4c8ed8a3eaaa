clothmix_add_test(io_tests
  SOURCES atomic_write_test.cpp axes_test.cpp npy_test.cpp vertex_cache_test.cpp obj_test.cpp
          obj_sequence_test.cpp gltf_test.cpp motion_io_test.cpp toml_table_test.cpp
  LIBS clothmix_io TinyGLTF::TinyGLTF)
