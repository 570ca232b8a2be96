"""The example state file opens with the plugin loaded, its seeds are the plugin's own Point
Cloud (the panel's default seed source, not ParaView's stock one) at the top of the trachea, and
its Light Diffusion runs.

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
    seeds = light.SeedType.SMProxy
    centre = list(light.SeedType.Center)
    ok = rng[1] > 0 and light.Solver == "Steady State" and \
        (seeds.GetXMLGroup(), seeds.GetXMLName()) == ("light_diffusion_seeds", "PointSource") and \
        max(abs(a - b) for a, b in zip(centre, [-9.9, -174.9, -65.0])) < 1e-9
    print("state: Light Diffusion present, solver %s, fluence up to %g, seeds %s/%s at %s"
          % (light.Solver, rng[1], seeds.GetXMLGroup(), seeds.GetXMLName(), centre))
print("ok" if ok else "FAIL: the state did not give a working Light Diffusion")
sys.stdout.flush()
os._exit(0 if ok else 1)
