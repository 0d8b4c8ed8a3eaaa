# The app module: what front ends (CLI, server, Python) share above the maths — recipes (TOML,
# resolving motions from caches, scenes and generators), the demo pipeline, reports and plots.
file(GLOB clothmix_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT clothmix_app_sources)
  return()
endif()
clothmix_add_module(app
  SOURCES ${clothmix_app_sources}
  DEPS clothmix_synth clothmix_sim clothmix_io clothmix_ica clothmix_mesh clothmix_core
  PRIVATE_LIBS toml11::toml11 nlohmann_json::nlohmann_json fmt::fmt)
