# Interop with real clients (label `interop`): Blender (Mesh Cache modifier, OBJ exporter) and
# three.js / the Khronos glTF validator under Node. The Blender tests report SKIP when Blender is
# not installed; the Node test fails with a clear message when `npm ci` was not run here.
set(clothmix_interop_work ${CMAKE_CURRENT_BINARY_DIR}/work)
foreach(mode read write)
  if(mode STREQUAL "read")
    set(name interop_blender_plays_clothmix_pc2_and_mdd)
  else()
    set(name interop_clothmix_reads_blender_obj_sequence_and_pc2)
  endif()
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -DCLOTHMIX=$<TARGET_FILE:clothmix_cli>
                   -DDATA=${PROJECT_SOURCE_DIR}/tests/data/io -DSCRIPTS=${CMAKE_CURRENT_SOURCE_DIR}
                   -DWORK=${clothmix_interop_work}/${mode} -DMODE=${mode}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/blender_interop.cmake)
  set_tests_properties(${name} PROPERTIES LABELS interop TIMEOUT 300
                       SKIP_REGULAR_EXPRESSION "SKIP: blender not found")
endforeach()

find_program(CLOTHMIX_NODE node)
add_test(NAME interop_glb_passes_validator_and_three
         COMMAND ${CMAKE_COMMAND} -DCLOTHMIX=$<TARGET_FILE:clothmix_cli>
                 -DNODE=${CLOTHMIX_NODE} -DDATA=${PROJECT_SOURCE_DIR}/tests/data/io
                 -DSCRIPTS=${CMAKE_CURRENT_SOURCE_DIR} -DWORK=${clothmix_interop_work}/glb
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/glb_interop.cmake)
set_tests_properties(interop_glb_passes_validator_and_three PROPERTIES LABELS interop TIMEOUT 300)
