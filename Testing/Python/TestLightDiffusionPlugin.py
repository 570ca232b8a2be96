"""The plugin loads in pvpython and the filter runs through paraview.simple.

    pvpython TestLightDiffusionPlugin.py PLUGIN

Checks, on a proxy pipeline a ParaView user would build (Wavelet -> Light Diffusion with a
Point Cloud seed, and the custom-source variant with a seed from another source):
  - Fluence and Irradiance are on the output, finite, non-negative, and not constant;
  - the fluence peaks at the seed and decreases away from it (a source, not noise);
  - the irradiance points away from the seed (E = -D grad phi);
  - the field data names the backend and the device;
  - a seed outside the image fails the request with an error instead of producing output.
"""
import math
import sys

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403

failures = []


def check(ok, what):
    print(("ok  : " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)


def main(plugin):
    LoadPlugin(plugin, remote=False, ns=globals())
    check("LightDiffusion" in globals() and "LightDiffusionWithCustomSource" in globals(),
          "both proxies are registered with paraview.simple")

    wavelet = Wavelet(WholeExtent=[-20, 20, -20, 20, -15, 15])
    light = LightDiffusion(Input=wavelet)
    light.Scalars = ["POINTS", "RTData"]
    light.SeedType.Center = [2.0, -3.0, 1.0]
    light.SeedType.NumberOfPoints = 1
    light.SeedType.Radius = 0.0
    light.GradientContrast = 5.0
    light.Solver = "Time Stepping"  # 150 FTCS steps (the panel's default is the steady state)
    light.NumberOfIterations = 150
    light.UpdatePipeline()
    data = servermanager.Fetch(light)
    pd = data.GetPointData()
    fluence = pd.GetArray("Fluence")
    irradiance = pd.GetArray("Irradiance")
    check(fluence is not None and irradiance is not None, "Fluence and Irradiance exist")
    if fluence is None or irradiance is None:
        return
    check(pd.GetArray("RTData") is not None, "the input array is passed through")
    lo, hi = fluence.GetRange()
    check(lo >= 0.0 and hi > 0.0 and math.isfinite(hi) and hi > 10 * max(lo, 1e-30),
          "fluence is finite, non-negative and not constant (%g .. %g)" % (lo, hi))
    seed_id = data.FindPoint(2.0, -3.0, 1.0)
    check(fluence.GetValue(seed_id) == hi, "the fluence peaks at the seed")
    far = data.FindPoint(2.0, -3.0 + 8.0, 1.0)
    near = data.FindPoint(2.0, -3.0 + 2.0, 1.0)
    check(fluence.GetValue(seed_id) > fluence.GetValue(near) > fluence.GetValue(far) > 0.0,
          "the fluence decreases away from the seed")
    ey_above = irradiance.GetComponent(near, 1)
    ey_below = irradiance.GetComponent(data.FindPoint(2.0, -5.0, 1.0), 1)
    check(ey_above > 0.0 > ey_below,
          "irradiance points away from the seed (Ey %g above, %g below)" % (ey_above, ey_below))
    fd = data.GetFieldData()
    backend = fd.GetAbstractArray("LightDiffusionBackend")
    device = fd.GetAbstractArray("LightDiffusionDevice")
    iterations = fd.GetArray("LightDiffusionIterations")
    check(backend is not None and device is not None and iterations is not None,
          "field data records the run (%s on %s, %s iterations)" % (
              backend.GetValue(0) if backend else None, device.GetValue(0) if device else None,
              iterations.GetValue(0) if iterations else None))

    # A rendering-side change (a display property, a render) does not re-run the solver: the
    # wall time in the field data stays that of the one execution.
    view = CreateView("RenderView")
    display = Show(light, view)
    Render(view)
    first = servermanager.Fetch(light).GetFieldData().GetArray("LightDiffusionWallTime").GetValue(0)
    display.Opacity = 0.5
    ColorBy(display, ("POINTS", "RTData"))
    Render(view)
    again = servermanager.Fetch(light).GetFieldData().GetArray("LightDiffusionWallTime").GetValue(0)
    check(first == again, "changing display properties does not re-run the solver")

    # Seeds from any pipeline source: the custom-source variant.
    seed = PointSource(Center=[-5.0, 4.0, 0.0], NumberOfPoints=1, Radius=0.0)
    custom = LightDiffusionWithCustomSource(Input=wavelet, SeedSource=seed)
    custom.Scalars = ["POINTS", "RTData"]
    custom.DiffusionMode = "Constant"
    custom.Solver = "Time Stepping"
    custom.NumberOfIterations = 100
    custom.UpdatePipeline()
    cdata = servermanager.Fetch(custom)
    cf = cdata.GetPointData().GetArray("Fluence")
    check(cf is not None and cf.GetValue(cdata.FindPoint(-5.0, 4.0, 0.0)) == cf.GetRange()[1],
          "custom-source seeds are used (the peak is at the custom seed)")

    # A seed outside the image is an error, reported, with no output array.
    light.SeedType.Center = [500.0, 0.0, 0.0]
    light.UpdatePipeline()
    bad = servermanager.Fetch(light)
    check(bad.GetPointData().GetArray("Fluence") is None,
          "a seed outside the image yields no Fluence (the request failed)")

    # The transfer function reaches the filter whole: an odd count is refused, not truncated
    # (number_of_elements_per_command="2" used to drop the last value without a word).
    light.SeedType.Center = [2.0, -3.0, 1.0]
    light.DiffusionMode = 2
    light.DiffusionTransferFunction = [40.0, 1.0, 300.0, 0.5]
    light.UpdatePipeline()
    paired = servermanager.Fetch(light)
    check(paired.GetPointData().GetArray("Fluence") is not None,
          "a transfer function of two pairs runs")
    light.DiffusionTransferFunction = [40.0, 1.0, 300.0]
    light.UpdatePipeline()
    odd = servermanager.Fetch(light)
    check(odd.GetPointData().GetArray("Fluence") is None and odd.GetNumberOfPoints() == 0,
          "a transfer function with an odd number of values is refused (empty output)")


if __name__ == "__main__":
    main(sys.argv[1])
    print("%d failed" % len(failures))
    sys.stdout.flush()
    # os._exit avoids the GLX teardown issue noted for pvpython under xvfb.
    import os
    os._exit(1 if failures else 0)
