# End-to-end tests of `clothmix demo` (docs/demo.md): the quick demo's outputs and the numbers in
# its report.json (demo/check_report.cmake), and failures that leave no output (demo/check_failures.cmake).
add_test(NAME cli_demo_quick_report
         COMMAND ${CMAKE_COMMAND} -DCLOTHMIX=$<TARGET_FILE:clothmix_cli>
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo_quick
                 -P ${CMAKE_CURRENT_LIST_DIR}/demo/check_report.cmake)
add_test(NAME cli_demo_failures_leave_no_output
         COMMAND ${CMAKE_COMMAND} -DCLOTHMIX=$<TARGET_FILE:clothmix_cli>
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo_errors -DSCENES=${PROJECT_SOURCE_DIR}/scenes
                 -P ${CMAKE_CURRENT_LIST_DIR}/demo/check_failures.cmake)
set_tests_properties(cli_demo_quick_report cli_demo_failures_leave_no_output PROPERTIES TIMEOUT 300)
