"""The example state file opens with the plugin loaded, and its Light Diffusion runs.

    pvpython TestLightDiffusionState.py PLUGIN STATE REPOSITORY_ROOT
"""
import os
import sys

from paraview.simple import *  # noqa: F401,F403

plugin, state, root = sys.argv[1:4]
os.chdir(root)
LoadPlugin(plugin, remote=False, ns=globals())
LoadState(state)
light = FindSource("Light Diffusion")
ok = light is not None
if ok:
    light.UpdatePipeline()
    rng = light.PointData["Fluence"].GetRange() if "Fluence" in light.PointData.keys() else (0, 0)
    ok = rng[1] > 0 and light.Solver == "Steady State"
    print("state: Light Diffusion present, solver %s, fluence up to %g" % (light.Solver, rng[1]))
print("ok" if ok else "FAIL: the state did not give a working Light Diffusion")
sys.stdout.flush()
os._exit(0 if ok else 1)
