# cmake -P driver: clothmix writes .glb files; check_glb.mjs validates them with gltf-validator and
# loads them with three.js's GLTFLoader under Node.
#   -DCLOTHMIX=<exe> -DNODE=<node> -DDATA=<tests/data/io> -DSCRIPTS=<tests/interop> -DWORK=<dir>
cmake_minimum_required(VERSION 3.25)
if(NOT NODE OR NOT EXISTS "${SCRIPTS}/node_modules/three" OR
   NOT EXISTS "${SCRIPTS}/node_modules/gltf-validator")
  message(FATAL_ERROR "node or tests/interop/node_modules is missing: run `npm ci` in "
                      "tests/interop (needs Node.js and npm) before this test")
endif()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

function(run)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE code
                  OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "failed (exit ${code}): ${ARGN}")
  endif()
endfunction()

# The 4-frame fixture, with uv from an OBJ sequence written by clothmix, and a single frame.
run("${CLOTHMIX}" -q convert "${DATA}/wave.pc2" wave.glb --mesh "${DATA}/wave.obj")
run("${NODE}" "${SCRIPTS}/check_glb.mjs" "${WORK}/wave.glb" 9 4)
run("${CLOTHMIX}" -q convert "${DATA}/wave.obj" still.glb)
run("${NODE}" "${SCRIPTS}/check_glb.mjs" "${WORK}/still.glb" 9 1)
