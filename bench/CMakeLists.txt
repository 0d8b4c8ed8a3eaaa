# Benchmarks (Google Benchmark or printing bench programs), never run as tests. Each topic adds its
# targets in bench/<topic>.cmake. Figures are read as ratios measured side by side in one run.
file(GLOB clothmix_bench_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${clothmix_bench_parts})
  include(${part})
endforeach()
