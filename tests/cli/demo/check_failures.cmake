# Failure cases of `clothmix demo`: each must exit non-zero with a message and leave no output.
#   cmake -DCLOTHMIX=path/to/clothmix -DOUT=dir -DSCENES=source/scenes -P check_failures.cmake
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})

function(expect_failure name code pattern)
  execute_process(COMMAND ${CLOTHMIX} demo --quick ${ARGN}
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
  if(NOT rc EQUAL ${code})
    message(FATAL_ERROR "${name}: exit code ${rc}, expected ${code}:\n${err}")
  endif()
  if(NOT err MATCHES "${pattern}")
    message(FATAL_ERROR "${name}: message does not match '${pattern}':\n${err}")
  endif()
  # No temporary work directory is left beside the output.
  file(GLOB leftovers LIST_DIRECTORIES true ${OUT}/.*tmp*)
  if(leftovers)
    message(FATAL_ERROR "${name}: left behind ${leftovers}")
  endif()
endfunction()

# A non-empty directory that is not an earlier demo output is refused and left alone.
file(WRITE ${OUT}/foreign/keep.txt "user data\n")
expect_failure(foreign_dir 2 "not empty" -o ${OUT}/foreign)
if(NOT EXISTS ${OUT}/foreign/keep.txt OR EXISTS ${OUT}/foreign/report.json)
  message(FATAL_ERROR "foreign_dir: the directory was changed")
endif()

# A scenes directory that does not exist.
expect_failure(missing_scenes 2 "does-not-exist" -o ${OUT}/missing --scenes ${OUT}/does-not-exist)
if(EXISTS ${OUT}/missing)
  message(FATAL_ERROR "missing_scenes: created ${OUT}/missing")
endif()

# A scene with an unknown key fails while simulating (after work began): exit 3, no output.
file(COPY ${SCENES}/flag.toml ${SCENES}/drape.toml DESTINATION ${OUT}/bad_scenes)
file(APPEND ${OUT}/bad_scenes/flag.toml "\n[wind2]\nspeed = 1\n")
expect_failure(bad_scene 3 "flag.toml.*wind2" -o ${OUT}/bad --scenes ${OUT}/bad_scenes)
if(EXISTS ${OUT}/bad)
  message(FATAL_ERROR "bad_scene: left a partial output ${OUT}/bad")
endif()
message(STATUS "demo failure cases: ok")
