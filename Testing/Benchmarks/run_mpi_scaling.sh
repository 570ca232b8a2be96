#!/usr/bin/env bash
# Strong scaling of the distributed filter: 1 rank with both cores against 2 ranks with one
# core each (PoCL threads pinned by POCL_MAX_PTHREAD_COUNT), same volume, same iterations.
# --bind-to none: with 2 or fewer ranks Open MPI binds each rank to one core, and PoCL's
# threads would then share it (1 rank with 2 threads measured as slow as 1 thread).
# Builds nothing: needs the plugin in build/. Writes build/benchmarks/mpi-scaling-SIZE.csv (one row
# per run; RESULTS.md, "Distributed runs", shows them) and names the CPU and OpenCL device.
#   Testing/Benchmarks/run_mpi_scaling.sh [SIZE] [REPEATS]     # RESULTS.md: 128 5, then 256 3
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${LIGHTDIFFUSION_BUILD_DIR:-$root/build}
plugin="$build/lib/paraview-5.11/plugins/LightDiffusion/LightDiffusion.so"
[ -f "$plugin" ] || { echo "no plugin at $plugin: build the project first" >&2; exit 1; }
size=${1:-128}
repeats=${2:-5}
out="$build/benchmarks"
mkdir -p "$out"
csv="$out/mpi-scaling-$size.csv"
script="$root/Testing/Benchmarks/mpi_scaling.py"
echo "ranks,size,ghost_layers,ms_per_iter_median,ms_min,ms_max,bytes_sent_per_iter_all_ranks,exchanges_per_iter,point_updates_per_iter,exchange_ms_per_iter,pocl_threads_per_rank" > "$csv"
run() {  # ranks threads ghosts
  POCL_MAX_PTHREAD_COUNT=$2 mpirun --allow-run-as-root --oversubscribe --bind-to none -x POCL_MAX_PTHREAD_COUNT \
    -np "$1" pvbatch --symmetric "$script" "$plugin" "$size" "$3" "$repeats" 2>>"$out/mpi-scaling-$size.log" |
    grep -E '^[0-9]+,' | sed "s/\$/,$2/" | tee -a "$csv"
}
run 1 2 1
run 1 1 1
run 2 1 1,2,4
echo "wrote $csv (CPU: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) logical CPUs; OpenCL device: $(clinfo -l 2>/dev/null | sed -n 's/^ *`-- Device #0: *//p' | head -1))"
