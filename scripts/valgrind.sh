#!/usr/bin/env bash
# Runs one C++ test of the normal build (build/, or $LIGHTDIFFUSION_BUILD_DIR) under valgrind's
# memcheck: any invalid read/write, use of uninitialised memory, bad free or definite leak
# fails the run. Third-party noise (PoCL/LLVM/OpenCL ICD loader) is suppressed by
# Testing/Sanitizers/valgrind.supp, which names only those libraries, never the project.
#
# PoCL runs under valgrind, but valgrind hides AVX-512, so PoCL sees a "pthread-haswell"
# device and compiles its own kernel-cache entries (~/.cache/pocl) the first time: about 2 min
# for TestLightDiffusionFilter with a cold cache, 25 s with a warm one (2-core machine).
#
# Usage: scripts/valgrind.sh [TestName]       (default: TestLightDiffusionFilter)
# Environment:
#   LIGHTDIFFUSION_BUILD_DIR            the normal build (default: <repo>/build; built if needed)
#   LIGHTDIFFUSION_VALGRIND_NO_OPENCL=1 hide every OpenCL platform (OCL_ICD_VENDORS=empty dir),
#                                       so that only the C++ reference backend path runs
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${LIGHTDIFFUSION_BUILD_DIR:-$root/build}
test_name=${1:-TestLightDiffusionFilter}
driver="$build/bin/LightDiffusionCxxTests"
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
if [ ! -x "$driver" ]; then
  LIGHTDIFFUSION_BUILD_DIR="$build" bash "$root/scripts/build.sh"
fi

if [ "${LIGHTDIFFUSION_VALGRIND_NO_OPENCL:-0}" = 1 ]; then
  empty="$build/no-opencl-vendors"
  mkdir -p "$empty"
  export OCL_ICD_VENDORS="$empty"
  echo "-- OpenCL hidden (OCL_ICD_VENDORS=$empty): C++ reference backend only"
fi

log="$build/valgrind-$test_name.log"        # valgrind's report
out="$build/valgrind-$test_name.output.log" # the test's own output
start=$SECONDS
set +e
valgrind --tool=memcheck --leak-check=full --show-leak-kinds=definite \
  --errors-for-leak-kinds=definite --error-exitcode=1 --num-callers=40 \
  --suppressions="$root/Testing/Sanitizers/valgrind.supp" --gen-suppressions=all \
  --log-file="$log" "$driver" "$test_name" >"$out" 2>&1
rc=$?
set -e
took=$((SECONDS - start))
errors=$(sed -n 's/^==[0-9]*== ERROR SUMMARY: \([0-9]*\) errors.*/\1/p' "$log" | tail -n 1)
if [ -z "$errors" ]; then
  echo "FAIL: valgrind did not finish (rc $rc, ${took}s); see $log"
  tail -n 30 "$log"
  exit 1
fi
grep -E '^==[0-9]*== (ERROR SUMMARY|   definitely lost|   indirectly lost|   possibly lost)' "$log" |
  sed 's/^==[0-9]*== /  /'
if [ "$errors" != 0 ]; then
  echo "FAIL: valgrind found $errors memory errors or definite leaks in $test_name (${took}s):"
  # Each unsuppressed error, with its stack (the suppression valgrind proposes follows it).
  sed -n '/^==[0-9]*== \(Invalid\|Conditional\|Use of\|Syscall\|Mismatched\|.*definitely lost\)/,/^==[0-9]*== $/p' \
    "$log" | head -n 120
  echo "full log: $log"
  exit 1
fi
if [ $rc -ne 0 ]; then
  echo "FAIL: $test_name failed under valgrind (rc $rc, no memory errors, ${took}s); see $out"
  grep -E '^FAIL' "$out" || tail -n 20 "$out"
  exit 1
fi
echo "valgrind: $test_name clean (0 errors, no definite leaks, ${took}s)"
