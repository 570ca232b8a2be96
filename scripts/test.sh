#!/usr/bin/env bash
# README command 2: builds (if needed) and runs the whole test suite with ctest, under a
# virtual X server so that the rendering tests have a display. Extra arguments go to ctest
# (e.g. -L opencl, -R Python).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${LIGHTDIFFUSION_BUILD_DIR:-$root/build}
bash "$root/scripts/build.sh"
# --repeat until-pass:2: a test that fails is run once more. About one clean-clone run in three,
# one pvpython rendering test aborted at start with "bad X server connection" while Xvfb was
# up and idle (a different test each time; every rerun passed). A real failure fails twice
# and still fails the run; ctest prints both attempts.
xvfb-run -a -s "-screen 0 1024x768x24" \
  ctest --test-dir "$build" --output-on-failure --repeat until-pass:2 "$@"
