#!/usr/bin/env bash
# Builds the C++ tests with AddressSanitizer + UndefinedBehaviorSanitizer into a separate
# build directory (build-asan/, or $LIGHTDIFFUSION_ASAN_BUILD_DIR) and runs every test of the
# C++ test driver under the sanitizers, OpenCL (PoCL) backend included. Exits non-zero on any
# sanitizer report (memory error, undefined behaviour, leak) or test failure.
#
# It is a plain-VTK build of the module (LIGHTDIFFUSION_BUILD_PLUGIN=OFF): the ParaView plugin
# is not needed for the C++ tests. Only the project is instrumented; VTK, the OpenCL ICD loader,
# PoCL and LLVM are not (their heap use is still tracked by ASan's allocator and LeakSanitizer).
#
# Each test runs twice:
#   1. ASan + UBSan, leak checking off, fast unwinding. This pass also fills PoCL's kernel
#      cache (~/.cache/pocl), so that
#   2. ASan + UBSan + LeakSanitizer with full (slow, DWARF) stacks does not recompile kernels.
#      Full stacks are needed because PoCL/LLVM have no frame pointers, and they let
#      Testing/Sanitizers/lsan.supp suppress PoCL's LLVM compiler precisely instead of all of
#      libpocl (which would hide cl* objects the project forgets to release). LLVM compiling
#      under slow unwinding is ~20x slower (Backends: 600 s cold instead of 30 s warm).
#
# Usage: scripts/sanitize.sh [TestName...]      (default: every test of the driver)
# Environment:
#   LIGHTDIFFUSION_ASAN_BUILD_DIR   build directory (default: <repo>/build-asan)
#   LIGHTDIFFUSION_ASAN_NO_OPENCL=1 hide every OpenCL platform (OCL_ICD_VENDORS=empty dir):
#                                   only the C++ reference backend path runs, tests that need
#                                   OpenCL return 125 and count as skipped
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${LIGHTDIFFUSION_ASAN_BUILD_DIR:-$root/build-asan}
supp="$root/Testing/Sanitizers"
vtk_dir=${LIGHTDIFFUSION_VTK_DIR:-/usr/lib/x86_64-linux-gnu/cmake/paraview-5.11/vtk}
san="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"

# --- Configure and build (re-configuring every time keeps the flags as written here) ---------
mkdir -p "$build"
cmake -S "$root" -B "$build" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DLIGHTDIFFUSION_BUILD_PLUGIN=OFF \
  -DVTK_DIR="$vtk_dir" \
  -DBUILD_TESTING=ON \
  "-DCMAKE_C_FLAGS=$san" \
  "-DCMAKE_CXX_FLAGS=$san" \
  "-DCMAKE_EXE_LINKER_FLAGS=$san" \
  "-DCMAKE_SHARED_LINKER_FLAGS=$san" \
  "-DCMAKE_MODULE_LINKER_FLAGS=$san" >"$build/sanitize-configure.log" 2>&1 ||
  { cat "$build/sanitize-configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" --target LightDiffusionCxxTests
driver="$build/bin/LightDiffusionCxxTests"

# --- Sanitizer run-time options ----------------------------------------------------------------
# Distinct exit codes tell a sanitizer stop from a failed check (1) or a skipped test (125).
asan_common="halt_on_error=1:abort_on_error=0:exitcode=86:strict_string_checks=1:\
detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:\
detect_invalid_pointer_pairs=0:symbolize=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:exitcode=87"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=1:exitcode=88"
if command -v llvm-symbolizer >/dev/null 2>&1; then
  export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-$(command -v llvm-symbolizer)}
fi
if [ "${LIGHTDIFFUSION_ASAN_NO_OPENCL:-0}" = 1 ]; then
  empty="$build/no-opencl-vendors"
  mkdir -p "$empty"
  export OCL_ICD_VENDORS="$empty"
  echo "-- OpenCL hidden (OCL_ICD_VENDORS=$empty): C++ reference backend only"
fi

# --- Run the tests -------------------------------------------------------------------------------
if [ $# -gt 0 ]; then
  tests=("$@")
else
  # The driver lists its tests ("  0. TestName") when run without arguments.
  mapfile -t tests < <("$driver" </dev/null 2>/dev/null | sed -n 's/^ *[0-9][0-9]*\. *//p')
  [ ${#tests[@]} -gt 0 ] || { echo "no tests found in $driver" >&2; exit 1; }
fi
logs="$build/sanitizer-logs"
mkdir -p "$logs"
report='ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:|SUMMARY: (AddressSanitizer|UndefinedBehaviorSanitizer|LeakSanitizer)'
# LeakSanitizer's own stop-the-world tracer crashes now and then at exit (a known, intermittent
# sanitizer-runtime fault, google/sanitizers#1353); that is no leak report, so retry the run.
tracer_crash='LeakSanitizer has encountered a fatal error'

# run_pass NAME TEST ASAN_OPTIONS: runs one test; sets $rc, $log and $took.
run_pass() {
  log="$logs/$2.$1.log"
  local attempt start
  for attempt in 1 2 3; do
    start=$SECONDS
    set +e
    ASAN_OPTIONS="$3" "$driver" "$2" >"$log" 2>&1
    rc=$?
    set -e
    took=$((SECONDS - start))
    if grep -q "$tracer_crash" "$log" && ! grep -Eq "$report" "$log"; then
      echo "     ($2, $1 pass: LeakSanitizer tracer crashed, attempt $attempt; retrying)"
      cp "$log" "$log.tracer-crash-$attempt"
      continue
    fi
    return 0
  done
}

failed=()
skipped=()
for t in "${tests[@]}"; do
  status=ok
  total=0
  for pass in memory leaks; do
    if [ $pass = memory ]; then
      run_pass memory "$t" "detect_leaks=0:$asan_common"
    else
      run_pass leaks "$t" "detect_leaks=1:fast_unwind_on_malloc=0:$asan_common"
    fi
    total=$((total + took))
    if grep -Eq "$report" "$log"; then
      echo "FAIL (sanitizer report, $pass pass, rc $rc): $t -- $log"
      sed -n '/^==[0-9]*==ERROR\|runtime error:/,$p' "$log" | head -n 80
      status=fail
      break
    elif grep -q "$tracer_crash" "$log"; then
      echo "FAIL (LeakSanitizer crashed 3 times, $pass pass, rc $rc): $t -- $log"
      status=fail
      break
    elif [ "$rc" -eq 125 ]; then
      status=skip
      break
    elif [ "$rc" -ne 0 ]; then
      echo "FAIL (rc $rc, $pass pass): $t -- $log"
      grep -E '^FAIL' "$log" | head -n 20 || tail -n 20 "$log"
      status=fail
      break
    fi
  done
  case $status in
    ok) echo "ok   (${total}s): $t" ;;
    skip) echo "skip (${total}s): $t: $(grep -m1 -i skip "$log" || true)"; skipped+=("$t") ;;
    fail) failed+=("$t") ;;
  esac
  # Third-party leaks that lsan.supp suppressed, for the record.
  if [ $status != skip ] && grep -q '^Suppressions used:' "$log"; then
    sed -n '/^Suppressions used:/,/^-*$/p' "$log" | sed 's/^/     /'
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "sanitize: ${#failed[@]} of ${#tests[@]} tests failed: ${failed[*]}"
  exit 1
fi
echo "sanitize: $((${#tests[@]} - ${#skipped[@]})) of ${#tests[@]} tests passed under" \
  "AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer" \
  "(${#skipped[@]} skipped${skipped[*]:+: ${skipped[*]}})"
