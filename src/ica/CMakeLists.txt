clothmix_add_module(ica
  SOURCES whiten.cpp fastica.cpp metrics.cpp
  DEPS clothmix_core
  PRIVATE_LIBS fmt::fmt)
