#!/usr/bin/env bash
# Runs a command under a fresh virtual X server (xvfb-run -a), for headless rendering:
#   bash scripts/xvfb.sh pvpython Examples/main_job.py
#
# -noreset matters. By default Xvfb resets itself whenever its last client disconnects, and a
# connection opened while it resets is dropped: XOpenDisplay returns NULL and VTK aborts with
# "bad X server connection". pvpython closes one connection (its OpenGL capability probe) and
# opens the next straight after, so a rendering test hit this in a few runs of a hundred, and
# the suite failed about one run in three. Testing/Python/TestXServerConnections.py checks it.
set -euo pipefail
exec xvfb-run -a -s "-screen 0 1024x768x24 -noreset" "$@"
