# Re-synthesis speed of the interactive Mixer (docs/recipes.md, "Speed"): Google Benchmark.
#   build/<dir>/bench/synth_bench --benchmark_counters_tabular=true
add_executable(synth_bench ${CMAKE_CURRENT_SOURCE_DIR}/synth_bench.cpp)
target_link_libraries(synth_bench PRIVATE clothmix_synth benchmark::benchmark)
clothmix_target_defaults(synth_bench)
