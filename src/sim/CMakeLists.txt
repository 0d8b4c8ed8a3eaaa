clothmix_add_module(sim
  SOURCES energies.cpp mpcg.cpp system.cpp simulator.cpp scene.cpp sidecar.cpp
    self_collision.cpp
  DEPS clothmix_mesh clothmix_io
  PRIVATE_LIBS toml11::toml11 nlohmann_json::nlohmann_json fmt::fmt)
