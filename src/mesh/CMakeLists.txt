clothmix_add_module(mesh
  SOURCES tri_mesh.cpp topology.cpp grid.cpp measures.cpp motion.cpp
  DEPS clothmix_core)
