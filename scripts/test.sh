#!/usr/bin/env bash
# README command 2: builds (if needed) and runs the whole test suite with ctest, under a
# virtual X server so that the rendering tests have a display. Extra arguments go to ctest
# (e.g. -L opencl, -R Python).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${LIGHTDIFFUSION_BUILD_DIR:-$root/build}
bash "$root/scripts/build.sh"
# Under one virtual X server for all tests, started with -noreset (see scripts/xvfb.sh).
bash "$root/scripts/xvfb.sh" ctest --test-dir "$build" --output-on-failure "$@"
