clothmix_add_module(core
  SOURCES error.cpp memory.cpp progress.cpp rng.cpp
  PUBLIC_LIBS Eigen3::Eigen)
