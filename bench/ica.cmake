# clothmix FastICA vs scikit-learn's on generated cloth-like data (docs/ica.md). A printing
# program, not a test: run build/<dir>/bench/ica_bench (needs /usr/bin/python3 with python3-sklearn).
add_executable(ica_bench ${CMAKE_CURRENT_SOURCE_DIR}/ica_bench.cpp)
target_link_libraries(ica_bench PRIVATE clothmix_ica clothmix_io)
target_compile_definitions(ica_bench PRIVATE CLOTHMIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
clothmix_target_defaults(ica_bench)
