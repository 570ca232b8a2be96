#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs ldBenchmark (OpenCL step, copy bandwidth) and peers.py (numpy FTCS, VTK's anisotropic
# diffusion) and merges them into build/benchmarks/results.csv, bandwidth.csv and the Markdown
# tables (stdout and build/benchmarks/results.md). Builds nothing: it needs build/bin/ldBenchmark
# and pvpython.
#
#   Testing/Benchmarks/run_benchmarks.sh [--sizes 64,128,256] [512 | --with-512] [--repeats R]
#                                        [--device S] [--build DIR] [--update-docs]
#
# 512^3 is optional (about 1.6 GB for the numpy peer, a few minutes); it is added by "512" or
# --with-512. --update-docs also rewrites the generated tables of Testing/Benchmarks/RESULTS.md
# and the README's performance table (merge_results.py). Runs, per size:
#   D field, phi0 = 1   the comparison run (its "OpenCL fused, single" time is "ours")
#   constant D, phi0 = 1  the same without the D buffer and the harmonic means
#   D field, phi0 = 0   ldBenchmark's default start (the lit region grows; not at 512)
# plus a check that numpy's FTCS reproduces the OpenCL fluence on 64^3 after 100 iterations.
# The tables state the CPU and the OpenCL device; if other processes take a noticeable share
# of the CPUs during a stage, the script warns on stderr (the timings are then not worth
# publishing).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${LD_BUILD_DIR:-$root/build}"
sizes="64,128,256"
repeats=7
device=""
update_docs=""
while [ $# -gt 0 ]; do
  case "$1" in
    --sizes) sizes="$2"; shift 2 ;;
    --with-512|512) sizes="$sizes,512"; shift ;;
    --repeats) repeats="$2"; shift 2 ;;
    --device) device="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --update-docs) update_docs=1; shift ;;
    -h|--help) sed -n '3,22p' "$0" | sed 's/^# \?//'; exit 0 ;;
    *) echo "unknown argument: $1" >&2; exit 2 ;;
  esac
done

bench="$build/bin/ldBenchmark"
if [ ! -x "$bench" ]; then
  echo "$bench is missing: build it first (cmake --build $build --target ldBenchmark)" >&2
  exit 1
fi
pvpython="${PVPYTHON:-$(command -v pvpython || true)}"
if [ -z "$pvpython" ]; then
  echo "pvpython not found (set PVPYTHON)" >&2
  exit 1
fi
python="$(command -v python3 || echo "$pvpython")"
out="$build/benchmarks"
mkdir -p "$out"
rm -f "$out"/ld-*.csv "$out"/bw-*.csv "$out"/autotune-*.csv "$out"/step-kernels.txt "$out"/peers.csv "$out"/peers.log "$out"/meta.txt \
  "$out"/.times "$out"/results.csv "$out"/bandwidth.csv "$out"/results.md "$out"/dump.log \
  "$out"/fluence-64-100.raw

# The automatic kernel's choices go to a cache of this run's own, not the user's.
export LD_STEP_KERNEL_CACHE="$out/step-kernels.txt"
devargs=()
if [ -n "$device" ]; then
  devargs=(--device "$device")
fi
# Enough iterations per repeat that one repeat is well above the timer, launch and scheduling
# noise (a 64^3 repeat of 50 fused iterations lasted 9 ms and spread over 1.6x), and a multiple
# of 6 so that the fused kernel's passes are all full (3 steps, or 2 + 2 at the end).
iterations_for() {
  case "$1" in
    64) echo 150 ;;
    128) echo 24 ;;
    256) echo 12 ;;
    *) echo 6 ;;
  esac
}
# CPU time (s) of the whole machine and of this script's children, to tell how much of the
# CPU other processes took during a stage (the load average mixes ours with theirs). Reported
# on stderr only: it says whether to trust this run, not something to publish.
hz="$(getconf CLK_TCK)"
busy_s() { awk -v hz="$hz" '/^cpu / {print ($2 + $3 + $4 + $7 + $8 + $9) / hz}' /proc/stat; }
# The builtin `times` must run in this shell (a subshell starts with no children's time).
ours_s() { tail -1 "$out/.times" | awk '{ s = 0; for (i = 1; i <= 2; ++i) { split($i, a, "m"); s += a[1] * 60 + a[2] } print s }'; }
stage_begin() {
  times > "$out/.times"
  stage_t0="$(date +%s.%N)"; stage_busy0="$(busy_s)"; stage_ours0="$(ours_s)"
}
stage_end() { # label
  local t1 busy1 ours1 other
  times > "$out/.times"
  t1="$(date +%s.%N)"; busy1="$(busy_s)"; ours1="$(ours_s)"
  other="$(awk -v t0="$stage_t0" -v t1="$t1" -v b0="$stage_busy0" -v b1="$busy1" -v o0="$stage_ours0" -v o1="$ours1" -v n="$(nproc)" 'BEGIN { w = (t1 - t0) * n; x = (b1 - b0) - (o1 - o0); if (x < 0) x = 0; printf "%.0f", 100 * x / w }')"
  if [ "$other" -ge 10 ]; then
    echo "WARNING: other processes took $other % of the CPUs during \"$1\": its timings are disturbed" >&2
    disturbed=1
  fi
}
disturbed=""
meta() { printf '%s\t%s\n' "$1" "$2" >> "$out/meta.txt"; }

simd=""
for f in avx512f:AVX-512 avx2:AVX2 avx:AVX; do
  if grep -qw "${f%%:*}" /proc/cpuinfo; then simd=", ${f#*:}"; break; fi
done
meta "CPU" "$(lscpu | sed -n 's/^Model name: *//p' | head -1)$simd, $(nproc) logical CPUs ($(lscpu | sed -n 's/^Core(s) per socket: *//p' | head -1) cores per socket, $(lscpu | sed -n 's/^Thread(s) per core: *//p' | head -1) thread(s) per core)"
meta "memory" "$(free -g | awk '/^Mem:/ {print $2 " GiB"}')"
meta "OpenCL platform" "$(clinfo 2>/dev/null | sed -n 's/^ *Platform Version *//p' | head -1 || echo '?')"
meta "code" "commit $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?')$(git -C "$root" diff --quiet HEAD -- Filters Kernels 2>/dev/null || echo ' + uncommitted changes in Filters/ or Kernels/'), $(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$build/CMakeCache.txt" 2>/dev/null || echo '?') build"
meta "command" "Testing/Benchmarks/run_benchmarks.sh --sizes $sizes --repeats $repeats${device:+ --device $device}"
meta "VTK_SMP_BACKEND_IN_USE" "${VTK_SMP_BACKEND_IN_USE:-STDThread (set by peers.py)}"

run_ld() { # label tag extra-args...
  local label="$1" tag="$2"
  shift 2
  stage_begin
  local n
  for n in ${sizes//,/ }; do
    if [ "$tag" = field-zero ] && [ "$n" -gt 256 ]; then
      continue # the warm-up from zero takes n/2 + 2 iterations
    fi
    echo "== ldBenchmark $n^3, $label" >&2
    "$bench" --sizes "$n" --iterations "$(iterations_for "$n")" --repeats "$repeats" \
      --kernels automatic,fused,faces,vector,split,points "${devargs[@]}" --csv "$out/ld-$tag-$n.csv" \
      --bandwidth-csv "$out/bw-$tag-$n.csv" "$@" >&2
  done
  # One CSV per run: the first header, then every size's rows (none: no file, no merge input).
  local kind f files
  for kind in ld bw; do
    files=("$out/$kind-$tag"-*.csv)
    if [ -e "${files[0]}" ]; then
      { cat "${files[0]}"; for f in "${files[@]:1}"; do tail -n +2 "$f"; done; } > "$out/$kind-$tag.csv"
    fi
  done
  if [ -e "$out/ld-$tag.csv" ]; then
    merge_args+=(--ld "$out/ld-$tag.csv=$label")
  fi
  if [ -e "$out/bw-$tag.csv" ]; then
    merge_args+=(--bandwidth "$out/bw-$tag.csv")
  fi
  if [ -e "$out/ld-$tag.csv" ]; then
    stage_end "$label"
  fi
}
merge_args=()

primary="D field, phi0 = 1"
run_ld "$primary" field-uniform --initial-fluence uniform --precision single,half
run_ld "constant D, phi0 = 1" const-uniform --initial-fluence uniform --constant-d
run_ld "D field, phi0 = 0" field-zero

# The step kernel chosen by measurement against each of its candidates, at 1 and 2 PoCL threads
# (ldBenchmark --autotune; the cache is off there, so each size measures afresh).
stage_begin
autotune_csvs=()
for threads in 1 2; do
  echo "== ldBenchmark --autotune, POCL_MAX_PTHREAD_COUNT=$threads, $sizes" >&2
  POCL_MAX_PTHREAD_COUNT=$threads "$bench" --autotune --sizes "$sizes" --repeats 3 \
    "${devargs[@]}" --csv "$out/autotune-$threads.csv" >&2
  autotune_csvs+=("$out/autotune-$threads.csv")
done
stage_end autotune

echo "== numpy vs OpenCL fluence check, 64^3 x 100 iterations" >&2
"$bench" --sizes 64 --iterations 1 --repeats 1 "${devargs[@]}" \
  --dump-fluence "$out/fluence-64-100.raw" --dump-iterations 100 > "$out/dump.log"
echo "== peers (numpy, VTK) $sizes" >&2
check=ok
stage_begin
"$pvpython" "$here/peers.py" --sizes "$sizes" --repeats "$repeats" --csv "$out/peers.csv" \
  --check-fluence "$out/fluence-64-100.raw" --check-size 64 --check-iterations 100 \
  > "$out/peers.log" 2>&1 || check=failed
stage_end peers
cat "$out/peers.log" >&2
meta "numpy check (64^3, 100 iterations from 0)" "$(grep '^check (numpy)' "$out/peers.log" | sed 's/.*max |diff|/max |diff|/' || echo "$check")"

docargs=()
if [ -n "$update_docs" ]; then
  if [ -n "$disturbed" ] || [ "$check" != ok ]; then
    echo "not updating the docs: the run was disturbed or the numpy check failed" >&2
  else
    docargs=(--update-docs "$root")
  fi
fi
"$python" "$here/merge_results.py" "${merge_args[@]}" \
  --peers "$out/peers.csv" --meta "$out/meta.txt" --primary "$primary" \
  --csv "$out/results.csv" --bandwidth-csv "$out/bandwidth.csv" --markdown "$out/results.md" \
  "${docargs[@]}"
"$python" "$here/autotune_table.py" "${autotune_csvs[@]}" "${docargs[@]}" > "$out/autotune.md"
cat "$out/autotune.md"
echo "wrote $out/results.csv, $out/bandwidth.csv, $out/results.md and $out/autotune.md" >&2
if [ "$check" != ok ]; then
  echo "WARNING: peers.py failed or the numpy check did not match; see $out/peers.log" >&2
  exit 1
fi
