# Tests of the synth module (METHOD.md §4, §5). The edit/selection/reconstruction tests use
# hand-made models; decompose_test runs the real FastICA on small motions.
clothmix_add_test(synth_tests
  SOURCES selection_test.cpp edit_test.cpp reconstruct_test.cpp mixer_test.cpp generate_test.cpp
          measures_test.cpp decompose_test.cpp residual_test.cpp
  LIBS clothmix_synth)
