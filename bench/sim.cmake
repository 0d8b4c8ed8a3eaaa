# Cloth simulator benchmark: a printing program (per-frame time, steps and CG iterations per
# frame, strain) over scenes and resolutions; bench/sim_blender.py runs Blender's cloth on the
# same scenes side by side (see docs/simulation.md).
if(TARGET clothmix_sim)
  add_executable(clothmix_sim_bench ${CMAKE_CURRENT_LIST_DIR}/sim_bench.cpp)
  target_link_libraries(clothmix_sim_bench PRIVATE clothmix_sim fmt::fmt)
  target_compile_definitions(clothmix_sim_bench PRIVATE CLOTHMIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  clothmix_target_defaults(clothmix_sim_bench)
endif()
# Set-up and apply cost of the preconditioners on a cloth system (Google Benchmark):
#   build/<dir>/bench/clothmix_sim_mpcg_bench --benchmark_counters_tabular=true
if(TARGET clothmix_sim)
  add_executable(clothmix_sim_mpcg_bench ${CMAKE_CURRENT_LIST_DIR}/sim_mpcg_bench.cpp)
  target_link_libraries(clothmix_sim_mpcg_bench PRIVATE clothmix_sim benchmark::benchmark)
  target_include_directories(clothmix_sim_mpcg_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(clothmix_sim_mpcg_bench
    PRIVATE CLOTHMIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  clothmix_target_defaults(clothmix_sim_mpcg_bench)
endif()
