#!/bin/sh
# Side-by-side per-frame cost of clothmix and Blender's cloth on the same scenes, one thread each:
# wall and CPU milliseconds per frame (CPU time is the fair figure on a shared machine).
#   bench/sim_compare.sh BUILD_DIR [FRAMES] [RESOLUTIONS] [SCENES]
# e.g. bench/sim_compare.sh build/release 48 64 "flag drop drape drape_self"
# SCENES: flag, drop, drape, drape_self (self-collision on in both simulators; see sim_blender.py).
# Prints the load average first: figures from a loaded machine compare only as CPU ratios.
# SIM_BENCH_ARGS: further clothmix_sim_bench options, e.g. "--self-solve-friction 1".
set -eu
build=$1
frames=${2:-120}
resolutions=${3:-"16 32 64"}
scenes=${4:-"flag drop drape drape_self"}
here=$(cd "$(dirname "$0")" && pwd)
# Both on one CPU: with `-t 1` Blender's cloth still starts worker threads that spin while they
# wait (unpinned, its CPU time was 1.6–1.9× its wall time at 64×64 and 128×128 on an idle machine,
# its wall time the same as pinned), so its CPU time is a one-thread figure only when pinned.
pin=""
if command -v taskset >/dev/null 2>&1; then
  cpu=$(taskset -cp $$ | sed 's/.*: *//; s/[-,].*//')
  pin="taskset -c $cpu"
fi
bench="$build/bench/clothmix_sim_bench"
echo "# $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
fmt='%-10s %4s %11s %11s %7s %6s %7s %7s %7s %7s %7s %8s %8s %9s\n'
# shellcheck disable=SC2059
printf "$fmt" scene res clothmix_ms blender_ms ratio steps cg_its cm_p99% bl_p99% cm_max% bl_max% \
  cm_cpu bl_cpu cpu_ratio
for s in $scenes; do
  for r in $resolutions; do
    # shellcheck disable=SC2086
    cm=$(OMP_NUM_THREADS=1 $pin "$bench" --frames "$frames" --res "$r" --scenes "$s" --csv ${SIM_BENCH_ARGS:-} |
      grep "^$s,$r," | tail -1)
    cm_ms=$(echo "$cm" | cut -d, -f4)
    cm_steps=$(echo "$cm" | cut -d, -f5)
    cm_cg=$(echo "$cm" | cut -d, -f6)
    cm_p99=$(echo "$cm" | cut -d, -f8)
    cm_max=$(echo "$cm" | cut -d, -f9)
    cm_cpu=$(echo "$cm" | cut -d, -f11)
    bl=$($pin blender -b -t 1 --factory-startup --python "$here/sim_blender.py" -- "$s" "$r" "$frames" \
           2>/dev/null | grep '^blender ' | tail -1)
    bl_ms=$(echo "$bl" | cut -d' ' -f5)
    bl_p99=$(echo "$bl" | cut -d' ' -f6)
    bl_max=$(echo "$bl" | cut -d' ' -f7)
    bl_cpu=$(echo "$bl" | cut -d' ' -f8)
    ratio=$(awk -v a="$bl_ms" -v b="$cm_ms" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "-" }')
    cpu_ratio=$(awk -v a="$bl_cpu" -v b="$cm_cpu" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "-" }')
    # shellcheck disable=SC2059
    printf "$fmt" "$s" "$r" "$cm_ms" "$bl_ms" "$ratio" "$cm_steps" "$cm_cg" "$cm_p99" "$bl_p99" \
      "$cm_max" "$bl_max" "$cm_cpu" "$bl_cpu" "$cpu_ratio"
  done
done
