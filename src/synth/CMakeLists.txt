# synth: mixing motions by editing independent components (METHOD.md §4). Pure maths, no file I/O.
clothmix_add_module(synth
  SOURCES decompose.cpp decompose_motions.cpp selection.cpp edit.cpp reconstruct.cpp mixer.cpp
          generate.cpp measures.cpp
  DEPS clothmix_ica clothmix_mesh
  PRIVATE_LIBS fmt::fmt)
