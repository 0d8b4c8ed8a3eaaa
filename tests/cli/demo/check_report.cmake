# Runs `clothmix demo --quick -o OUT` and checks the outputs against report.json:
#   cmake -DCLOTHMIX=path/to/clothmix -DOUT=dir -P check_report.cmake
# Fails (non-zero exit) on the first property that does not hold.
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${CLOTHMIX} demo --quick -o ${OUT}
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "clothmix demo --quick exited with ${rc}:\n${err}")
endif()
foreach(f report.md report.json)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "missing ${OUT}/${f}")
  endif()
endforeach()
file(READ ${OUT}/report.json json)
file(READ ${OUT}/report.md md)

# Every file the report lists exists and is linked from report.md.
macro(check_files array_key index)
  string(JSON n_files LENGTH "${json}" ${array_key} ${index} files)
  if(n_files EQUAL 0)
    message(FATAL_ERROR "${array_key}[${index}] lists no files")
  endif()
  math(EXPR last "${n_files} - 1")
  foreach(k RANGE ${last})
    string(JSON f GET "${json}" ${array_key} ${index} files ${k})
    if(NOT EXISTS ${OUT}/${f})
      message(FATAL_ERROR "${array_key}[${index}] lists ${f}, which does not exist")
    endif()
    string(FIND "${md}" "(${f})" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "report.md does not link ${f}")
    endif()
  endforeach()
endmacro()

string(JSON n_inputs LENGTH "${json}" inputs)
math(EXPR last "${n_inputs} - 1")
foreach(i RANGE ${last})
  check_files(inputs ${i})
endforeach()
string(JSON n_plots LENGTH "${json}" plots)
if(n_plots LESS 3)
  message(FATAL_ERROR "expected at least 3 plots, report.json lists ${n_plots}")
endif()
math(EXPR last "${n_plots} - 1")
foreach(i RANGE ${last})
  string(JSON f GET "${json}" plots ${i} file)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "plot ${f} does not exist")
  endif()
  file(READ ${OUT}/${f} svg LIMIT 200)
  if(NOT svg MATCHES "^<svg ")
    message(FATAL_ERROR "plot ${f} is not SVG")
  endif()
endforeach()

# Results by id.
string(JSON n_results LENGTH "${json}" results)
math(EXPR last "${n_results} - 1")
foreach(i RANGE ${last})
  string(JSON id GET "${json}" results ${i} id)
  set(result_${id} ${i})
  check_files(results ${i})
endforeach()
foreach(id fig5 fig6_constrained fig6_unconstrained swap swap_per_frame select_frame_p70
           select_frame_p95 select_interval_p70 select_interval_p95 identity drape_mix drape_swap)
  if(NOT DEFINED result_${id})
    message(FATAL_ERROR "report.json has no result '${id}'")
  endif()
endforeach()

function(result_number var id)
  string(JSON v GET "${json}" results ${result_${id}} ${ARGN})
  set(${var} ${v} PARENT_SCOPE)
endfunction()
# RMS difference of result `id` to the input called `motion`, mm.
function(difference var id motion)
  string(JSON n LENGTH "${json}" results ${result_${id}} differences)
  math(EXPR last "${n} - 1")
  foreach(k RANGE ${last})
    string(JSON name GET "${json}" results ${result_${id}} differences ${k} motion)
    if(name STREQUAL motion)
      string(JSON v GET "${json}" results ${result_${id}} differences ${k} rms_mm)
      set(${var} ${v} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "result ${id} has no difference to '${motion}'")
endfunction()

# Figure 6 (the paper's point): without α + pβ = 1 the mix over-stretches, so its largest stretch
# (l / l0 − 1; compression is buckling, not over-stretch) exceeds the constrained mix's.
result_number(c fig6_constrained measures max_stretch)
result_number(u fig6_unconstrained measures max_stretch)
if(NOT c GREATER_EQUAL 0 OR NOT u GREATER_EQUAL 0)
  message(FATAL_ERROR "fig6: stretches missing or negative: ${c}, ${u}")
endif()
if(NOT c LESS u)
  message(FATAL_ERROR "fig6: the constrained mix stretches by ${c}, not less than the "
                      "unconstrained one (${u})")
endif()

# Identity (α = 1, β = 0) reproduces the flag; fig. 5 really changed it.
difference(id_flag identity flag)
if(NOT id_flag LESS 0.01)
  message(FATAL_ERROR "identity differs from the flag by ${id_flag} mm RMS (expected < 0.01)")
endif()
difference(fig5_flag fig5 flag)
if(NOT fig5_flag GREATER 1)
  message(FATAL_ERROR "fig5 differs from the flag by only ${fig5_flag} mm RMS (expected > 1)")
endif()

# A higher threshold selects more components, per frame and per interval.
foreach(kind frame interval)
  result_number(lo select_${kind}_p70 selections 0 mean)
  result_number(hi select_${kind}_p95 selections 0 mean)
  if(NOT lo LESS hi)
    message(FATAL_ERROR "per-${kind}: p = 0.7 selects ${lo} components on average, not fewer than "
                        "p = 0.95 (${hi})")
  endif()
endforeach()

# "p in 70–95 % barely matters" (METHOD.md §4.4): with α fixed (β = (1 − α)/p), the results at
# p = 0.7 and 0.95 are closer to each other than half of what the edit changes (each one's RMS
# distance to the flag), per frame and per interval.
string(JSON n_thresholds LENGTH "${json}" thresholds)
if(n_thresholds LESS 2)
  message(FATAL_ERROR "report.json lists ${n_thresholds} threshold comparisons (expected 2)")
endif()
set(ratios "")
math(EXPR last "${n_thresholds} - 1")
foreach(k RANGE ${last})
  string(JSON sel GET "${json}" thresholds ${k} selection)
  string(JSON ratio GET "${json}" thresholds ${k} ratio)
  string(JSON between GET "${json}" thresholds ${k} between_mm)
  if(NOT ratio GREATER 0 OR NOT ratio LESS 0.5)
    message(FATAL_ERROR "${sel}: p = 0.7 and 0.95 differ by ${between} mm, a ratio of ${ratio} "
                        "to the edit's effect (expected 0 < ratio < 0.5: results barely differ)")
  endif()
  list(APPEND ratios "${sel} ${ratio}")
endforeach()

# A measure of the input motion called `name`.
function(input_number var name)
  string(JSON n LENGTH "${json}" inputs)
  math(EXPR last "${n} - 1")
  foreach(k RANGE ${last})
    string(JSON in_name GET "${json}" inputs ${k} name)
    if(in_name STREQUAL name)
      string(JSON v GET "${json}" inputs ${k} ${ARGN})
      set(${var} ${v} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "report.json has no input '${name}'")
endfunction()

# The swap of all components (truncated decomposition, residual = "follow") is the breeze to
# rounding, so it is cloth: its stretch is the breeze's own (~1.5 %; the per-frame swap and the
# swap with the flag's residual kept reached 55-105 %). 15 % leaves room for simulator changes.
difference(swap_breeze swap breeze)
if(NOT swap_breeze LESS 1)
  message(FATAL_ERROR "swap differs from the breeze by ${swap_breeze} mm RMS (expected < 1 mm: a "
                      "full swap with the residual following the weights is the source)")
endif()
result_number(swap_stretch swap measures max_stretch)
if(NOT swap_stretch LESS 0.15)
  message(FATAL_ERROR "swap stretches by ${swap_stretch} (expected < 0.15)")
endif()

# The drapes are simulated and mixed: 0.7 cotton + 0.3 silk over all components is a convex
# combination of the two simulations, so no edge stretches more than in either of them (triangle
# inequality; the inputs stretch by ~2-2.5 %, the bound of 5 % leaves room for simulator changes)
# and it stays above the ground (1 mm margin); it differs from both inputs.
input_number(cotton_frames cotton frames)
input_number(silk_frames silk frames)
if(NOT cotton_frames GREATER 1 OR NOT silk_frames GREATER 1)
  message(FATAL_ERROR "the drapes have ${cotton_frames} and ${silk_frames} frames")
endif()
result_number(mix_stretch drape_mix measures max_stretch)
result_number(mix_height drape_mix measures min_height_m)
if(NOT mix_stretch LESS 0.05)
  message(FATAL_ERROR "drape_mix stretches by ${mix_stretch} (expected < 0.05: a convex mix of "
                      "two simulations)")
endif()
if(NOT mix_height GREATER -0.001)
  message(FATAL_ERROR "drape_mix goes ${mix_height} m below the ground (expected > -0.001)")
endif()
foreach(motion cotton silk)
  difference(mix_${motion} drape_mix ${motion})
  if(NOT mix_${motion} GREATER 1)
    message(FATAL_ERROR "drape_mix is only ${mix_${motion}} mm from ${motion} (expected > 1 mm)")
  endif()
endforeach()
# The per-frame drape swap is reported as it is (it is no cloth); it must have changed the drape.
difference(dswap_cotton drape_swap cotton)
if(NOT dswap_cotton GREATER 1)
  message(FATAL_ERROR "drape_swap is only ${dswap_cotton} mm from the cotton drape")
endif()

# The simulated flag stays above the ground.
string(JSON h GET "${json}" inputs 0 measures min_height_m)
if(NOT h GREATER 0)
  message(FATAL_ERROR "first input's lowest point ${h} m is not above the ground")
endif()
message(STATUS "demo --quick: ${n_results} results, ${n_plots} plots; fig6 stretch ${c} < ${u}; "
               "identity ${id_flag} mm; p 0.7 vs 0.95 ratio: ${ratios}; swap ${swap_breeze} mm "
               "from the breeze, stretch ${swap_stretch}; drape_mix stretch ${mix_stretch}, lowest "
               "${mix_height} m")
