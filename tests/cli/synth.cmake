# End-to-end tests of `clothmix decompose`, `blend` and `generate` (docs/recipes.md): every
# shipped example recipe runs as it is, and bad recipes fail naming the key with no output left.
set(_synth_check ${CMAKE_CURRENT_LIST_DIR}/synth/run_check.cmake)
set(_synth_work ${CMAKE_CURRENT_BINARY_DIR}/synth)
set(_synth_data ${CMAKE_CURRENT_LIST_DIR}/synth)

function(clothmix_synth_cli_test name)
  cmake_parse_arguments(T "" "EXPECT_CODE;EXPECT_STDERR" "ARGS;EXPECT_FILES;EXPECT_ABSENT" ${ARGN})
  string(REPLACE ";" "|" args "${T_ARGS}")
  set(defs -DCLOTHMIX=$<TARGET_FILE:clothmix_cli> -DWORK=${_synth_work}/${name} "-DARGS=${args}")
  if(DEFINED T_EXPECT_CODE)
    list(APPEND defs -DEXPECT_CODE=${T_EXPECT_CODE})
  endif()
  if(DEFINED T_EXPECT_STDERR)
    list(APPEND defs "-DEXPECT_STDERR=${T_EXPECT_STDERR}")
  endif()
  if(T_EXPECT_FILES)
    string(REPLACE ";" "|" f "${T_EXPECT_FILES}")
    list(APPEND defs "-DEXPECT_FILES=${f}")
  endif()
  if(T_EXPECT_ABSENT)
    string(REPLACE ";" "|" f "${T_EXPECT_ABSENT}")
    list(APPEND defs "-DEXPECT_ABSENT=${f}")
  endif()
  add_test(NAME cli_${name} COMMAND ${CMAKE_COMMAND} ${defs} -P ${_synth_check})
  set_tests_properties(cli_${name} PROPERTIES TIMEOUT 300)
endfunction()

# Every example recipe runs as shipped (each simulates a small flag, so they are labelled slow).
file(GLOB _synth_examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*.toml)
foreach(example ${_synth_examples})
  get_filename_component(stem ${example} NAME_WE)
  clothmix_synth_cli_test(blend_example_${stem}
    ARGS -q blend ${example} -o ${stem}.pc2 --debug-dir debug
    EXPECT_FILES ${stem}.pc2 debug/edited_sources.npy debug/selection.npy debug/plans.json)
  set_tests_properties(cli_blend_example_${stem} PROPERTIES LABELS slow)
endforeach()

# generate: a flag grid and each kind.
foreach(kind wave sway twist)
  clothmix_synth_cli_test(generate_${kind}
    ARGS -q generate --grid 9x5 --kind ${kind} --amplitude 0.2 --frames 24 -o ${kind}.pc2
    EXPECT_FILES ${kind}.pc2 ${kind}.obj)
endforeach()
clothmix_synth_cli_test(generate_rejects_bad_kind
  ARGS generate --grid 9x5 --kind spin -o bad.pc2
  EXPECT_CODE 2 EXPECT_STDERR "spin" EXPECT_ABSENT bad.pc2)

# blend on generated caches (fast): a recipe in tests/cli/synth with caches beside it.
clothmix_synth_cli_test(blend_cache_recipe
  ARGS -q blend ${_synth_data}/cache_recipe.toml --input-dir ${_synth_data}/data -o mixed.glb
  EXPECT_FILES mixed.glb)
clothmix_synth_cli_test(blend_unknown_key_fails
  ARGS blend ${_synth_data}/bad_unknown_key.toml --input-dir ${_synth_data}/data -o out.pc2
  EXPECT_CODE 3 EXPECT_STDERR "bad_unknown_key.toml.*edits\\[0\\]\\.alhpa" EXPECT_ABSENT out.pc2 out.obj)
clothmix_synth_cli_test(blend_out_of_range_frame_fails
  ARGS blend ${_synth_data}/bad_frames.toml --input-dir ${_synth_data}/data -o out.pc2 --debug-dir dbg
  EXPECT_CODE 3 EXPECT_STDERR "bad_frames.toml.*edits\\[0\\]\\.target_frames"
  EXPECT_ABSENT out.pc2 out.obj dbg)
clothmix_synth_cli_test(blend_mismatched_meshes_fails
  ARGS blend ${_synth_data}/bad_meshes.toml --input-dir ${_synth_data}/data -o out.pc2
  EXPECT_CODE 3 EXPECT_STDERR "bad_meshes.toml.*motions\\[1\\]" EXPECT_ABSENT out.pc2 out.obj)

# decompose two caches of one mesh into a model directory.
clothmix_synth_cli_test(decompose_model_dir
  ARGS -q decompose ${_synth_data}/data/sway.pc2 ${_synth_data}/data/wave.pc2 -k 4 -o model
  EXPECT_FILES model/sources.npy model/mixing.npy model/unmixing.npy model/mean.npy model/model.json)
clothmix_synth_cli_test(decompose_mismatched_fails
  ARGS decompose ${_synth_data}/data/sway.pc2 ${_synth_data}/data/small.pc2 -o model
  EXPECT_CODE 3 EXPECT_STDERR "small" EXPECT_ABSENT model)
# More components than one per F frames (48 frames, F = 20: at most 2) is kept, with a warning.
clothmix_synth_cli_test(decompose_warns_above_component_cap
  ARGS -q decompose ${_synth_data}/data/sway.pc2 ${_synth_data}/data/wave.pc2 -k 4
       --frames-per-component 20 -o model
  EXPECT_STDERR "warning: 4 components requested for 48 frames.*at most 2"
  EXPECT_FILES model/sources.npy model/model.json)
