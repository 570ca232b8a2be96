#!/usr/bin/env bash
# README command 1: installs the Debian packages, builds, and runs the main job on the
# bundled crop of a real chest CT (Data/lung-airway.vti), writing out/main-job.png.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bash "$root/scripts/install-deps.sh"
bash "$root/scripts/build.sh"
bash "$root/scripts/xvfb.sh" pvpython "$root/Examples/main_job.py" \
  --output "$root/out/main-job.png"
