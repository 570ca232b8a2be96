#!/usr/bin/env bash
# Takes Documentation/paraview-gui.png: a real ParaView window under Xvfb with the Light
# Diffusion filter's property panel. Needs the build, and x11-apps + imagemagick (installed
# here if missing).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
command -v xwd >/dev/null && command -v convert >/dev/null && convert -version >/dev/null 2>&1 ||
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q x11-apps imagemagick
display=:77
Xvfb $display -screen 0 1400x1000x24 -noreset >/dev/null 2>&1 &
xvfb=$!
trap 'kill $pv $xvfb 2>/dev/null || true' EXIT
sleep 2
LD_ROOT=$root DISPLAY=$display paraview --script="$root/Documentation/gui_setup.py" >/tmp/paraview-gui.log 2>&1 &
pv=$!
sleep "${LD_GUI_WAIT:-40}"
DISPLAY=$display xwd -root -silent | convert xwd:- -crop 1152x762+0+0 +repage "$root/Documentation/paraview-gui.png"
echo "wrote $root/Documentation/paraview-gui.png"
