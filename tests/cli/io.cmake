# End-to-end tests of `clothmix info` and `clothmix convert` (io module).
set(clothmix_io_data ${PROJECT_SOURCE_DIR}/tests/data/io)
set(clothmix_io_check ${CMAKE_CURRENT_LIST_DIR}/io/check.cmake)

foreach(mode round_trip glb truncated bad_face nan sequence_mismatch no_mesh mesh_mismatch
             missing_input unknown_format)
  add_test(NAME cli_io_${mode}
           COMMAND ${CMAKE_COMMAND} -DCLOTHMIX=$<TARGET_FILE:clothmix_cli>
                   -DDATA=${clothmix_io_data} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/io_work/${mode}
                   -DMODE=${mode} -P ${clothmix_io_check})
endforeach()

add_test(NAME cli_io_info_text COMMAND clothmix_cli info ${clothmix_io_data}/wave.pc2)
set_tests_properties(cli_io_info_text PROPERTIES PASS_REGULAR_EXPRESSION
  "vertices: +9\nfaces: +8 triangles\nframes: +4 \\(start frame 0, 24 fps.*strain vs frame 0: max [0-9.e-]+")
add_test(NAME cli_io_info_json COMMAND clothmix_cli info ${clothmix_io_data}/wave.pc2 --json --fps 30)
set_tests_properties(cli_io_info_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\"vertices\": 9,.*\"faces\": 8,.*\"frames\": 4,.*\"fps\": 30,.*\"strain_vs_frame0\": {\"max\"")
add_test(NAME cli_io_info_single_obj COMMAND clothmix_cli info ${clothmix_io_data}/wave.obj)
set_tests_properties(cli_io_info_single_obj PROPERTIES PASS_REGULAR_EXPRESSION
  "vertices: +9\nfaces: +8 triangles\nframes: +1 .*bbox max: +1 0 1")
add_test(NAME cli_io_info_rejects_truncated_pc2
         COMMAND clothmix_cli info ${clothmix_io_data}/truncated.pc2)
set_tests_properties(cli_io_info_rejects_truncated_pc2 PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_io_info_help COMMAND clothmix_cli info --help)
set_tests_properties(cli_io_info_help PROPERTIES PASS_REGULAR_EXPRESSION "--mesh.*--json")
add_test(NAME cli_io_convert_help COMMAND clothmix_cli convert --help)
set_tests_properties(cli_io_convert_help PROPERTIES PASS_REGULAR_EXPRESSION
  "--mesh.*--fps.*--up.*--in-up")
