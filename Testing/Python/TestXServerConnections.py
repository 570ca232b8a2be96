"""The test harness's X server must not drop connections between rendering tests.

    python3 Testing/Python/TestXServerConnections.py [OPENS]

Every pvpython rendering test is, in turn, the X server's only client, and it closes one
connection (ParaView's OpenGL capability probe) right before it opens the next. An Xvfb started
without -noreset resets when its last client leaves and drops a connection opened meanwhile:
XOpenDisplay returns NULL and VTK aborts ("bad X server connection"). This does the same
close-then-open OPENS times (default 400) and fails if any open fails. Against a resetting
Xvfb 2.6 % (77 of 3000) to 33 % (132 of 400) of such opens failed in runs here, so 400 opens
all succeed there with a probability below 0.974^400 = 3e-5; under scripts/xvfb.sh (-noreset)
0 of 3000 failed.
"""
import ctypes
import ctypes.util
import os
import sys


def main():
    opens = int(sys.argv[1]) if len(sys.argv) > 1 else 400
    if not os.environ.get("DISPLAY"):
        print("FAIL: DISPLAY is not set; run the tests under scripts/xvfb.sh (scripts/test.sh does)")
        return 1
    name = ctypes.util.find_library("X11") or "libX11.so.6"
    xlib = ctypes.CDLL(name)
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    xlib.XSync.argtypes = [ctypes.c_void_p, ctypes.c_int]
    xlib.XCloseDisplay.argtypes = [ctypes.c_void_p]
    failures = 0
    for _ in range(opens):
        display = xlib.XOpenDisplay(None)
        if not display:
            failures += 1
            continue
        # A round trip: the server has set the client up before it is closed.
        xlib.XSync(display, 0)
        xlib.XCloseDisplay(display)
    print("DISPLAY=%s: %d of %d close-then-open connections failed" % (
        os.environ["DISPLAY"], failures, opens))
    if failures:
        print("FAIL: the X server drops connections (an Xvfb without -noreset?); "
              "rendering tests would abort at random with 'bad X server connection'")
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
