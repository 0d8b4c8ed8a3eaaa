# cmake -P driver of the Blender interop tests (label `interop`).
#   -DCLOTHMIX=<exe> -DDATA=<tests/data/io> -DWORK=<dir> -DSCRIPTS=<tests/interop> -DMODE=read|write
# Prints "SKIP: blender not found" (ctest SKIP_REGULAR_EXPRESSION) when Blender is absent.
cmake_minimum_required(VERSION 3.25)
find_program(BLENDER blender)
if(NOT BLENDER)
  message("SKIP: blender not found (install Debian's blender to run this test)")
  return()
endif()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

function(run)
  execute_process(COMMAND ${ARGN} WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE code
                  OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}")
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "failed (exit ${code}): ${ARGN}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

set(blender_cmd "${BLENDER}" -b --factory-startup --python-exit-code 1 --python)

if(MODE STREQUAL "read")
  # clothmix writes Blender-coordinate (Z-up) caches; Blender's Mesh Cache modifier plays them.
  run("${CLOTHMIX}" -q convert "${DATA}/wave.pc2" z.pc2 --up z --mesh "${DATA}/wave.obj")
  run("${CLOTHMIX}" -q convert "${DATA}/wave.pc2" z.mdd --up z --mesh "${DATA}/wave.obj")
  run("${CLOTHMIX}" -q convert "${DATA}/wave.pc2" ref.npy --no-topology --mesh "${DATA}/wave.obj")
  run(${blender_cmd} "${SCRIPTS}/blender_read_caches.py" -- z.obj z.pc2 z.mdd ref.npy)
elseif(MODE STREQUAL "write")
  # Blender writes an OBJ sequence (its exporter) and a PC2 of its evaluated mesh; clothmix reads
  # both, and the two agree to the OBJ's 6 decimals.
  run(${blender_cmd} "${SCRIPTS}/blender_write.py" -- bl)
  file(READ "${WORK}/bl/info.txt" info)
  string(STRIP "${info}" info)
  string(REPLACE " " ";" info "${info}")
  list(GET info 0 frames)
  list(GET info 1 verts)
  run("${CLOTHMIX}" info bl/seq1.obj --json)
  if(NOT out MATCHES "\"vertices\": ${verts},.*\"frames\": ${frames},.*\"start_frame\": 1,")
    message(FATAL_ERROR "clothmix info on Blender's OBJ sequence: expected ${verts} vertices and "
                        "${frames} frames from frame 1")
  endif()
  run("${CLOTHMIX}" info bl/wave.pc2 --mesh bl/seq1.obj --json)
  if(NOT out MATCHES "\"vertices\": ${verts},.*\"frames\": ${frames},")
    message(FATAL_ERROR "clothmix info on Blender's PC2: expected ${verts} vertices, ${frames} frames")
  endif()
  run("${CLOTHMIX}" -q convert bl/seq1.obj from_obj.npy --no-topology)
  run("${CLOTHMIX}" -q convert bl/wave.pc2 from_pc2.npy --in-up z --no-topology)
  run(${blender_cmd} "${SCRIPTS}/compare_npy.py" -- from_obj.npy from_pc2.npy 1e-5)
else()
  message(FATAL_ERROR "unknown MODE ${MODE}")
endif()
