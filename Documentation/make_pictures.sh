#!/usr/bin/env bash
# Regenerates the README's pictures from the built project (run from anywhere):
#   Documentation/main-job.png            the main job (the CT recipe)
#   Documentation/tuning-overflow.png     too little constraint: weak edge stopping, no tissue absorption
#   Documentation/tuning-overconstrained.png  too much: strong absorption in the airway itself
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
run() { bash "$root/scripts/xvfb.sh" pvpython "$root/Examples/main_job.py" "$@"; }
run --output "$root/Documentation/main-job.png"
run --kappa 400 --ka-tissue 1e-4 --title "overflow: kappa 400, no tissue absorption" \
  --output "$root/Documentation/tuning-overflow.png"
run --ka-air 0.05 --title "over-constrained: Ka(air) = 0.05 /mm" \
  --output "$root/Documentation/tuning-overconstrained.png"
