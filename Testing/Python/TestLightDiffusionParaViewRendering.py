"""Regression images of a ParaView user's pipeline, with stock representations only.

    pvpython TestLightDiffusionParaViewRendering.py PLUGIN BASELINE_DIR OUTPUT_DIR

1. ParaViewVolumeSliceGlyph: the real CT (Data/lung-airway.vti), Light Diffusion at the top of
   the trachea (steady state), the Volume representation coloured by Fluence, a Slice of the
   CT behind it, and Glyph arrows of Irradiance on a slice through the trachea.
2. ParaViewPropagation: three moments of the propagation in the airway phantom (FTCS after
   100, 400 and 1600 iterations), side by side: a Slice coloured by log10 Fluence (Calculator)
   over a fixed range.
Each picture is saved with SaveScreenshot and compared with BASELINE_DIR/<name>.png pixel by
pixel (see compare()). With LD_GENERATE_BASELINES set, the
pictures are written to BASELINE_DIR instead (look at them before committing).
"""
import os
import sys

import numpy as np

from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkIOImage import vtkPNGReader, vtkPNGWriter
from vtkmodules.vtkFiltersCore import vtkImageAppend
from vtkmodules.util.numpy_support import vtk_to_numpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "Examples"))
import main_job  # noqa: E402

MAX_FRACTION = 0.001
failures = []


def load(png):
    reader = vtkPNGReader()
    reader.SetFileName(png)
    reader.Update()
    image = reader.GetOutput()
    dims = image.GetDimensions()
    pixels = vtk_to_numpy(image.GetPointData().GetScalars()).astype(int)
    return dims, pixels[:, :3]


def compare(png, name, baseline_dir):
    """A pixel differs when a channel is off by more than 12 of 255; more than 0.1 % differing
    pixels fail. (vtkTesting's own comparison ignores smooth shifts of up to ~100 per pixel.)"""
    baseline = os.path.abspath(os.path.join(baseline_dir, name + ".png"))
    if os.environ.get("LD_GENERATE_BASELINES"):
        os.replace(png, baseline)
        print("wrote baseline %s: look at it before committing" % baseline)
        return
    if not os.path.exists(baseline):
        print("FAIL: no baseline %s (rendered: %s)" % (baseline, png))
        failures.append(name)
        return
    (da, a), (db, b) = load(png), load(baseline)
    if da != db:
        print("FAIL: %s is %s, its baseline %s" % (name, da, db))
        failures.append(name)
        return
    diff = np.abs(a - b).max(axis=1)
    fraction = float((diff > 12).mean())
    ok = fraction <= MAX_FRACTION
    print(("ok  : " if ok else "FAIL: ") + "%s vs %s: %.4f %% of the pixels differ (largest %d)"
          % (name, baseline, 100 * fraction, int(diff.max())))
    if not ok:
        failures.append(name)


def view(size):
    return main_job.black_view(size, (0.1, 0.1, 0.12))


def ct_light(volume):
    light = LightDiffusion(Input=volume)
    light.Scalars = ["POINTS", "CT"]
    light.SeedType.NumberOfPoints = 1
    light.SeedType.Radius = 0.0
    light.SourceRadius = 3.0
    light.GradientContrast = 25.0
    light.AbsorptionMode = "Transfer Function"
    light.AbsorptionTransferFunction = [-1100, 1e-4, -600, 1e-4, -300, 0.3, 3000, 0.3]
    return light


def volume_slice_glyph(out_dir, baseline_dir):
    volume = XMLImageDataReader(FileName=[os.path.join(ROOT, "Data", "lung-airway.vti")])
    light = ct_light(volume)
    light.SeedType.Center = [-9.9, -174.9, -65.0]
    light.Solver = "Steady State"
    light.ConvergenceTolerance = 1e-6
    # The baseline was made when the output had no Brightness array: its first Volume was then
    # coloured by CT, which rescales the CT colour map (the slice's) to the CT's data range.
    light.ComputeBrightness = 0
    v = view([300, 300])

    main_job.show_ct_slice(volume, v, -126.0)

    main_job.show_volume(light, v, "Fluence", "Rainbow Uniform", (0.0, 0.1),
                         [0.0, 0.0, 0.5, 0.0, 0.0005, 0.0, 0.5, 0.0, 0.002, 0.3, 0.5, 0.0, 0.1, 0.8, 0.5, 0.0],
                         fixed=True)

    lit = Threshold(Input=light)
    lit.Scalars = ["POINTS", "Fluence"]
    lit.LowerThreshold = 0.002
    lit.UpperThreshold = 1e9
    arrows = Glyph(Input=lit, GlyphType="Arrow")
    arrows.OrientationArray = ["POINTS", "Irradiance"]
    arrows.ScaleArray = ["POINTS", "No scale array"]
    arrows.ScaleFactor = 6.0
    arrows.GlyphMode = "Every Nth Point"
    arrows.Stride = 53
    arrows_display = Show(arrows, v)
    ColorBy(arrows_display, None)
    arrows_display.AmbientColor = [1.0, 1.0, 1.0]
    arrows_display.DiffuseColor = [1.0, 1.0, 1.0]

    bounds = volume.GetDataInformation().GetBounds()
    c = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]), 0.5 * (bounds[4] + bounds[5])]
    v.CameraFocalPoint = c
    v.CameraPosition = [c[0], c[1] - 500.0, c[2]]
    v.CameraViewUp = [0.0, 0.0, 1.0]
    v.CameraParallelProjection = 1
    v.CameraParallelScale = 0.55 * (bounds[5] - bounds[4])
    Render(v)
    png = os.path.join(out_dir, "ParaViewVolumeSliceGlyph.png")
    SaveScreenshot(png, v, ImageResolution=[300, 300])
    compare(png, "ParaViewVolumeSliceGlyph", baseline_dir)


def propagation(out_dir, baseline_dir):
    volume = XMLImageDataReader(FileName=[os.path.join(ROOT, "Data", "airway-phantom.vti")])
    light = ct_light(volume)
    light.SeedType.Center = [25.2, 25.2, 90.0]
    light.Solver = "Time Stepping"  # frames of FTCS (the panel's default is the steady state)
    light.ConvergenceTolerance = 0.0
    light.ComputeIrradiance = 0
    decades = Calculator(Input=light, ResultArrayName="Log10Fluence", Function="log10(Fluence + 1e-30)")
    cut = Slice(Input=decades)
    cut.SliceType.Origin = [25.2, 25.2, 50.0]
    cut.SliceType.Normal = [0.0, 1.0, 0.0]
    v = view([300, 300])
    display = Show(cut, v)
    ColorBy(display, ("POINTS", "Log10Fluence"))
    lut = GetColorTransferFunction("Log10Fluence")
    lut.AutomaticRescaleRangeMode = "Never"
    lut.ApplyPreset("Inferno (matplotlib)", True)
    lut.RescaleTransferFunction(-4.0, -0.5)
    v.CameraFocalPoint = [25.2, 25.2, 49.4]
    v.CameraPosition = [25.2, -200.0, 49.4]
    v.CameraViewUp = [0.0, 0.0, 1.0]
    v.CameraParallelProjection = 1
    v.CameraParallelScale = 52.0
    append = vtkImageAppend()
    append.SetAppendAxis(0)
    readers = []
    for iterations in (100, 400, 1600):
        light.NumberOfIterations = iterations
        cut.UpdatePipeline()
        Render(v)
        print("propagation: %d iterations, fluence up to %.3g" % (
            iterations, light.PointData["Fluence"].GetRange()[1]))
        png = os.path.join(out_dir, "propagation-%d.png" % iterations)
        SaveScreenshot(png, v, ImageResolution=[300, 300])
        r = vtkPNGReader()
        r.SetFileName(png)
        r.Update()
        readers.append(r)
        append.AddInputConnection(r.GetOutputPort())
    writer = vtkPNGWriter()
    writer.SetInputConnection(append.GetOutputPort())
    png = os.path.join(out_dir, "ParaViewPropagation.png")
    writer.SetFileName(png)
    writer.Write()
    compare(png, "ParaViewPropagation", baseline_dir)


def main(plugin, baseline_dir, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    LoadPlugin(plugin, remote=False, ns=globals())
    volume_slice_glyph(out_dir, baseline_dir)
    propagation(out_dir, baseline_dir)


if __name__ == "__main__":
    main(*sys.argv[1:4])
    print("%d failed" % len(failures))
    sys.stdout.flush()
    os._exit(1 if failures else 0)
