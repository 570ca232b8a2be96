"""The first Apply with every property left alone, in pvpython and as the GUI's Apply shows it.

    pvpython TestLightDiffusionDefaults.py PLUGIN

Checks, on a Wavelet whose centre is not the origin, with the filter created before the
source has updated (as a script does):
  - one seed, at the centre of the data (the fluence peaks at the centre point);
  - the steady state converged (field data: converged, true residual <= the default 1e-4) and
    is the steady state: within 1e-3 (relative L2) of the C++ reference backend solved in
    double to 1e-10 with the same kappa (taken from the field data);
  - Fluence finite and >= 0; Brightness = 1 + log10(phi / max phi) / 4, clamped to [0, 1]
    (recomputed here), and the active scalars; off, no Brightness and Fluence is active;
  - the GUI's Apply (pqApplyBehavior::showData calls ShowInPreferredView for every output
    port, with the active view): port 0 goes into the given render view, port 1 (History)
    into no view, and no other view is created; the representation is Volume, coloured by
    Brightness; simple.Show does the same;
  - unit invariance: the same image with its scalars times 1000, and divided by 255, gives
    the same Fluence (relative L2 <= 1e-5) with the defaults, while an explicit
    GradientContrast = 25 (the old default) does not (>= 1e-2): the test can tell;
  - with seed labels, Brightness is that of the summed Fluence, and the active scalars.
"""
import math
import sys

import numpy as np
from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData

failures = []


def check(ok, what):
    print(("ok  : " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)


def field(data, name):
    a = data.GetFieldData().GetAbstractArray(name)
    return a.GetVariantValue(0).ToDouble() if a is not None else float("nan")


def point_array(data, name):
    a = data.GetPointData().GetArray(name)
    return vtk_to_numpy(a).astype(np.float64) if a is not None else None


def rel_l2(a, b):
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def defaults_on_wavelet():
    # Centre (10, 5, 4): a seed at the origin would lie in a corner region, not at the centre.
    wavelet = Wavelet(WholeExtent=[-10, 30, -5, 15, -6, 14])
    light = LightDiffusion(Input=wavelet)  # before the wavelet has updated
    light.UpdatePipeline()
    data = servermanager.Fetch(light)
    phi = point_array(data, "Fluence")
    check(phi is not None, "Fluence exists")
    if phi is None:
        return
    check(bool(np.all(np.isfinite(phi)) and phi.min() >= 0.0 and phi.max() > 0.0),
          "Fluence is finite and non-negative (%g .. %g)" % (phi.min(), phi.max()))
    check(field(data, "LightDiffusionSeedsUsed") == 1, "a single seed (%g used)"
          % field(data, "LightDiffusionSeedsUsed"))
    centre = data.FindPoint(10.0, 5.0, 4.0)
    check(int(np.argmax(phi)) == centre, "the fluence peaks at the centre of the data")
    residual = field(data, "LightDiffusionRelativeChange")
    check(field(data, "LightDiffusionConverged") == 1 and 0.0 <= residual <= 1e-4,
          "the steady state converged (residual %.3g)" % residual)
    kappa = field(data, "LightDiffusionGradientContrast")
    check(math.isfinite(kappa) and kappa > 0.0, "the kappa used is recorded (%g)" % kappa)

    reference = LightDiffusion(Input=wavelet)
    reference.Backend = "C++ Reference"
    reference.GradientContrast = kappa
    reference.ConvergenceTolerance = 1e-10
    reference.UpdatePipeline()
    ref = point_array(servermanager.Fetch(reference), "Fluence")
    check(ref is not None and rel_l2(phi, ref) <= 1e-3,
          "the default result is the steady state: %.2g relative L2 from the C++ reference "
          "at 1e-10" % (rel_l2(phi, ref) if ref is not None else float("nan")))
    Delete(reference)

    b = point_array(data, "Brightness")
    scalars = data.GetPointData().GetScalars()
    check(b is not None and scalars is not None and scalars.GetName() == "Brightness",
          "Brightness exists and is the active scalars")
    if b is not None:
        with np.errstate(divide="ignore"):
            expected = np.clip(1.0 + np.log10(phi / phi.max()) / 4.0, 0.0, 1.0)
        expected[phi <= 0.0] = 0.0
        check(float(np.max(np.abs(b - expected))) <= 1e-6 and b.max() == 1.0,
              "Brightness = 1 + log10(phi / max) / 4 in [0, 1] (max |diff| %.2g)"
              % float(np.max(np.abs(b - expected))))

    gui_apply(light)

    light.ComputeBrightness = 0
    light.UpdatePipeline()
    off = servermanager.Fetch(light)
    check(off.GetPointData().GetArray("Brightness") is None and
          off.GetPointData().GetScalars().GetName() == "Fluence",
          "ComputeBrightness off: no Brightness, Fluence is the active scalars")
    Delete(light)
    Delete(wavelet)


def views():
    return servermanager.ProxyManager().GetProxiesInGroup("views")


def gui_apply(light):
    # What pqApplyBehavior::showData does on Apply, with a render view active.
    view = CreateView("RenderView")
    before = len(views())
    controller = servermanager.vtkSMParaViewPipelineControllerWithRendering()
    shown = [controller.ShowInPreferredView(light.SMProxy, port, view.SMProxy)
             for port in range(light.SMProxy.GetNumberOfOutputPorts())]
    check(len(shown) == 2 and shown[0] is not None and
          shown[0].GetGlobalIDAsString() == view.SMProxy.GetGlobalIDAsString(),
          "Apply shows the output (port 0) in the active render view")
    check(len(shown) == 2 and shown[1] is None, "Apply opens no view for History (port 1)")
    check(len(views()) == before, "Apply creates no other view (%d views before, %d after)"
          % (before, len(views())))
    display = GetDisplayProperties(light, view)
    check(display.Representation == "Volume", "the representation is %s (Volume)"
          % display.Representation)
    check(list(display.ColorArrayName) == ["POINTS", "Brightness"],
          "the volume is coloured by %s (Brightness)" % list(display.ColorArrayName))
    Delete(view)
    other = CreateView("RenderView")
    simple_display = Show(light, other)
    check(simple_display.Representation == "Volume" and
          list(simple_display.ColorArrayName) == ["POINTS", "Brightness"],
          "simple.Show: %s coloured by %s" % (simple_display.Representation,
                                               list(simple_display.ColorArrayName)))
    Hide(light, other)
    Delete(other)


def producer(values, dims, spacing, origin):
    image = vtkImageData()
    image.SetDimensions(*dims)
    image.SetSpacing(*spacing)
    image.SetOrigin(*origin)
    array = numpy_to_vtk(values.ravel(), deep=1)
    array.SetName("Scalars")
    image.GetPointData().SetScalars(array)
    source = TrivialProducer()
    source.GetClientSideObject().SetOutput(image)
    return source


def fluence_of(values, dims, spacing, origin, **settings):
    source = producer(values, dims, spacing, origin)
    light = LightDiffusion(Input=source)
    for key, value in settings.items():
        setattr(light, key, value)
    light.UpdatePipeline()
    data = servermanager.Fetch(light)
    phi = point_array(data, "Fluence")
    kappa = field(data, "LightDiffusionGradientContrast")
    Delete(light)
    Delete(source)
    return phi, kappa


def labelled_brightness(values, dims, spacing, origin):
    # Seed labels: Brightness is that of the summed Fluence, as the active scalars.
    from vtkmodules.vtkCommonCore import vtkIntArray, vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    points = vtkPoints()
    labels = vtkIntArray()
    labels.SetName("SeedLabel")
    for label, z in ((1, 15.0), (2, 40.0)):
        points.InsertNextPoint(origin[0] + 0.8 * dims[0] / 2, origin[1] + 0.8 * dims[1] / 2, z)
        labels.InsertNextValue(label)
    poly = vtkPolyData()
    poly.SetPoints(points)
    poly.GetPointData().AddArray(labels)
    seeds = TrivialProducer()
    seeds.GetClientSideObject().SetOutput(poly)
    source = producer(values, dims, spacing, origin)
    light = LightDiffusionWithCustomSource(Input=source, SeedSource=seeds)
    light.SeedLabelArray = "SeedLabel"
    light.UpdatePipeline()
    data = servermanager.Fetch(light)
    phi, b = point_array(data, "Fluence"), point_array(data, "Brightness")
    ok = phi is not None and b is not None and data.GetPointData().GetScalars().GetName() == "Brightness"
    if ok:
        with np.errstate(divide="ignore"):
            expected = np.clip(1.0 + np.log10(phi / phi.max()) / 4.0, 0.0, 1.0)
        expected[phi <= 0.0] = 0.0
        ok = float(np.max(np.abs(b - expected))) <= 1e-6
    check(ok, "seed labels: Brightness of the summed Fluence, the active scalars")
    Delete(light)
    Delete(source)
    Delete(seeds)


def unit_invariance():
    # A bright tube in a darker, noisy medium (CT-like numbers), seeded at the centre (in it).
    dims = (40, 36, 30)
    spacing = (0.8, 0.8, 1.5)
    origin = (12.0, -4.0, 3.0)
    z, y, x = np.meshgrid(*(np.arange(n) for n in dims[::-1]), indexing="ij")
    tube = (x - dims[0] / 2.0) ** 2 + (y - dims[1] / 2.0) ** 2 < 36.0
    rng = np.random.default_rng(7)
    s = np.where(tube, 400.0, 40.0) + rng.normal(0.0, 10.0, tube.shape)
    base, kappa = fluence_of(s, dims, spacing, origin)
    check(base is not None and base.max() > 0.0, "the tube volume runs with the defaults")
    if base is None:
        return
    for factor, label in ((1000.0, "x 1000"), (1.0 / 255.0, "/ 255")):
        phi, k = fluence_of(s * factor, dims, spacing, origin)
        err = rel_l2(phi, base) if phi is not None else float("nan")
        check(err <= 1e-5, "scalars %s: the same Fluence with the defaults (%.2g relative L2; "
              "kappa %g -> %g)" % (label, err, kappa, k))
    labelled_brightness(s, dims, spacing, origin)
    fixed, _ = fluence_of(s, dims, spacing, origin, GradientContrast=25.0)
    scaled, _ = fluence_of(s * 1000.0, dims, spacing, origin, GradientContrast=25.0)
    err = rel_l2(scaled, fixed)
    check(err >= 1e-2, "with an explicit GradientContrast = 25 the units matter (%.2g), so the "
          "check above can fail" % err)


def main(plugin):
    LoadPlugin(plugin, remote=False, ns=globals())
    defaults_on_wavelet()
    unit_invariance()


if __name__ == "__main__":
    main(sys.argv[1])
    print("%d failed" % len(failures))
    sys.stdout.flush()
    import os
    os._exit(1 if failures else 0)
