# End-to-end tests of `clothmix ica`. Included by tests/cli/CMakeLists.txt (adds the tests) and
# run with `cmake -P` by those tests (script mode: runs the command, checks exit code, message,
# outputs and report.json).
if(CMAKE_SCRIPT_MODE_FILE)
  cmake_policy(VERSION 3.25)
  # -DEXE= -DARGS=(;-list) -DWORKDIR= -DEXPECT_CODE= [-DEXPECT_ERR=substring] [-DEXPECT_OUT=dir]
  # [-DEXPECT_NO_OUT=dir] [-DEXPECT_COMPONENTS=n] [-DEXPECT_REFINED=sweeps]
  string(REPLACE "|" ";" args "${ARGS}")
  execute_process(COMMAND ${EXE} ${args} WORKING_DIRECTORY ${WORKDIR}
                  RESULT_VARIABLE code ERROR_VARIABLE err OUTPUT_VARIABLE out)
  if(NOT code STREQUAL EXPECT_CODE)
    message(FATAL_ERROR "exit code ${code}, expected ${EXPECT_CODE}\nstderr: ${err}")
  endif()
  if(DEFINED EXPECT_ERR AND NOT err MATCHES "${EXPECT_ERR}")
    message(FATAL_ERROR "stderr does not mention '${EXPECT_ERR}':\n${err}")
  endif()
  if(DEFINED EXPECT_NO_OUT)
    file(GLOB left ${WORKDIR}/${EXPECT_NO_OUT}/*)
    if(left)
      message(FATAL_ERROR "output left behind on failure: ${left}")
    endif()
  endif()
  if(DEFINED EXPECT_OUT)
    foreach(f mixing.npy unmixing.npy sources.npy mean.npy report.json)
      if(NOT EXISTS ${WORKDIR}/${EXPECT_OUT}/${f})
        message(FATAL_ERROR "missing ${EXPECT_OUT}/${f}")
      endif()
    endforeach()
    file(READ ${WORKDIR}/${EXPECT_OUT}/report.json json)
    string(JSON k GET "${json}" components)
    string(JSON conv GET "${json}" converged)
    string(JSON nneg LENGTH "${json}" negentropy)
    string(JSON route GET "${json}" whitening_route)
    string(JSON ev GET "${json}" explained_variance)
    string(JSON tw GET "${json}" seconds whiten)
    string(JSON nchange LENGTH "${json}" component_change)
    string(JSON nunconv LENGTH "${json}" unconverged_components)
    string(JSON nunstable LENGTH "${json}" unstable_components)
    string(JSON nwarn LENGTH "${json}" warnings)
    string(JSON rsweeps GET "${json}" refine sweeps)
    string(JSON rgain GET "${json}" refine negentropy_gain)
    if(DEFINED EXPECT_REFINED AND NOT rsweeps EQUAL EXPECT_REFINED)
      message(FATAL_ERROR "report.json: refine sweeps ${rsweeps} (gain ${rgain}), "
                          "expected ${EXPECT_REFINED}")
    endif()
    # Converged (checked below), so nothing keeps rotating; unstable/warnings must exist.
    if(NOT nchange EQUAL k OR NOT nunconv EQUAL 0)
      message(FATAL_ERROR "report.json: component_change ${nchange} entries, "
                          "unconverged ${nunconv}, unstable ${nunstable}, warnings ${nwarn}")
    endif()
    if(DEFINED EXPECT_COMPONENTS AND NOT k EQUAL EXPECT_COMPONENTS)
      message(FATAL_ERROR "report.json: components ${k}, expected ${EXPECT_COMPONENTS}")
    endif()
    if(NOT nneg EQUAL k OR NOT conv STREQUAL "ON" AND NOT conv STREQUAL "true")
      message(FATAL_ERROR "report.json: negentropy has ${nneg} entries, converged=${conv}")
    endif()
    if(ev LESS 0.99 OR route STREQUAL "")
      message(FATAL_ERROR "report.json: explained_variance ${ev}, route '${route}'")
    endif()
    # mixing.npy is a 2-D float64 array of 24 × k: check the header.
    file(STRINGS ${WORKDIR}/${EXPECT_OUT}/mixing.npy head LIMIT_INPUT 128 REGEX "shape")
    if(NOT head MATCHES "'shape': \\(24, ${k}\\)" OR NOT head MATCHES "<f8")
      message(FATAL_ERROR "mixing.npy header: ${head}")
    endif()
  endif()
  return()
endif()

set(_ica_dir ${CMAKE_CURRENT_BINARY_DIR}/ica)
file(MAKE_DIRECTORY ${_ica_dir})
add_test(NAME cli_ica_fixture COMMAND ica_cli_fixture ${_ica_dir})
set_tests_properties(cli_ica_fixture PROPERTIES FIXTURES_SETUP ica_inputs)

function(clothmix_ica_cli_test name)
  cmake_parse_arguments(T "" "CODE;ERR;OUT;NO_OUT;COMPONENTS;REFINED" "ARGS" ${ARGN})
  string(REPLACE ";" "|" args "${T_ARGS}")
  set(defs -DEXE=$<TARGET_FILE:clothmix_cli> "-DARGS=${args}" -DWORKDIR=${_ica_dir}
           -DEXPECT_CODE=${T_CODE})
  foreach(opt ERR OUT NO_OUT COMPONENTS REFINED)
    if(DEFINED T_${opt})
      list(APPEND defs "-DEXPECT_${opt}=${T_${opt}}")
    endif()
  endforeach()
  add_test(NAME cli_ica_${name} COMMAND ${CMAKE_COMMAND} ${defs} -P ${CMAKE_CURRENT_LIST_FILE})
  set_tests_properties(cli_ica_${name} PROPERTIES FIXTURES_REQUIRED ica_inputs)
endfunction()

clothmix_ica_cli_test(writes_model_and_report
  ARGS -q ica mixture.npy -k 5 --restarts 2 --seed 3 -o out_k CODE 0 OUT out_k COMPONENTS 5
  REFINED 1)
clothmix_ica_cli_test(no_refine_skips_the_pairwise_refinement
  ARGS -q ica mixture.npy -k 5 --no-refine -o out_nr CODE 0 OUT out_nr COMPONENTS 5 REFINED 0)
clothmix_ica_cli_test(chooses_components_by_variance
  ARGS -q ica mixture.npy --variance 0.9999 --algorithm deflation --fun exp -o out_v
  CODE 0 OUT out_v COMPONENTS 5)
clothmix_ica_cli_test(warns_which_components_keep_rotating
  ARGS ica mixture.npy -k 5 --restarts 1 --max-iter 2 -o out_nc
  CODE 0 ERR "did not converge.*components keep rotating")
clothmix_ica_cli_test(rejects_nan_naming_file
  ARGS ica nan.npy -k 3 -o out_nan CODE 3 ERR "nan.npy.*finite" NO_OUT out_nan)
clothmix_ica_cli_test(rejects_one_row_matrix
  ARGS ica one_row.npy -k 1 -o out_row CODE 3 ERR "one_row.npy.*row" NO_OUT out_row)
clothmix_ica_cli_test(rejects_more_components_than_rank
  ARGS ica rank3.npy -k 6 -o out_rank CODE 2 ERR "rank 3" NO_OUT out_rank)
clothmix_ica_cli_test(rejects_count_and_variance_together
  ARGS ica mixture.npy -k 3 --variance 0.9 -o out_both CODE 2 NO_OUT out_both)
clothmix_ica_cli_test(rejects_unknown_nonlinearity
  ARGS ica mixture.npy -k 3 --fun tanh -o out_fun CODE 2 NO_OUT out_fun)
clothmix_ica_cli_test(reports_missing_input_as_io_error
  ARGS ica missing.npy -k 3 -o out_missing CODE 4 NO_OUT out_missing)
