"""The README's main job: light injected at the top of the airway phantom's trachea.

    pvpython Examples/main_job.py [--plugin PATH] [--data FILE] [--output PNG]

Loads the Light Diffusion plugin, runs the filter on Data/airway-phantom.vti with one seed at
the top of the trachea, and writes a picture: the CT on a coronal slice in grey, with the
fluence (log scale) over it, so that one sees the light filling the trachea and both bronchi
and not the tissue or the vessel beside them.
"""
import argparse
import os
import sys

from paraview.simple import *  # noqa: F401,F403

LOW = 1e-2  # lowest fluence shown, relative to the maximum
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def default_plugin():
    return os.path.join(ROOT, "build", "lib", "paraview-5.11", "plugins", "LightDiffusion",
                        "LightDiffusion.so")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", default=default_plugin())
    parser.add_argument("--data", default=os.path.join(ROOT, "Data", "airway-phantom.vti"))
    parser.add_argument("--output", default=os.path.join(ROOT, "out", "main-job.png"))
    parser.add_argument("--seed", type=float, nargs=3, default=[25.2, 25.2, 90.0],
                        help="seed position (world units; default: top of the trachea)")
    args = parser.parse_args()
    if not os.path.exists(args.plugin):
        sys.exit("plugin not found: %s (build the project first)" % args.plugin)
    LoadPlugin(args.plugin, remote=False, ns=globals())

    volume = XMLImageDataReader(FileName=[args.data])
    light = LightDiffusion(Input=volume)
    light.Scalars = ["POINTS", "CT"]
    light.SeedType.Center = args.seed
    light.SeedType.NumberOfPoints = 1
    light.SeedType.Radius = 0.0
    light.SourceRadius = 3.0
    light.GradientContrast = 25.0
    light.AbsorptionMode = "Constant"
    light.AbsorptionCoefficient = 3e-4
    light.NumberOfIterations = 20000
    light.ConvergenceTolerance = 1e-6
    light.UpdatePipeline()
    info = light.GetDataInformation().DataInformation
    fluence_range = light.PointData["Fluence"].GetRange()
    print("Light Diffusion: fluence range %.3g .. %.3g" % fluence_range)

    # Log-scaled fluence over grey CT on the coronal plane through the trachea axis.
    view = CreateView("RenderView")
    view.ViewSize = [600, 700]
    view.OrientationAxesVisibility = 0
    view.Background = [0.08, 0.08, 0.1]
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass

    ct_slice = Slice(Input=light)
    ct_slice.SliceType = "Plane"
    ct_slice.SliceType.Origin = [args.seed[0], args.seed[1], 50.0]
    ct_slice.SliceType.Normal = [0.0, 1.0, 0.0]
    ct_display = Show(ct_slice, view)
    ColorBy(ct_display, ("POINTS", "CT"))
    ct_lut = GetColorTransferFunction("CT")
    ct_lut.ApplyPreset("Grayscale", True)
    ct_lut.RescaleTransferFunction(-1000.0, 300.0)
    ct_display.SetScalarBarVisibility(view, False)

    glow = Threshold(Input=ct_slice)
    glow.Scalars = ["POINTS", "Fluence"]
    top = fluence_range[1]
    try:
        glow.LowerThreshold = top * LOW
        glow.UpperThreshold = top * 10
    except AttributeError:
        glow.ThresholdRange = [top * LOW, top * 10]
    glow_display = Show(glow, view)
    ColorBy(glow_display, ("POINTS", "Fluence"))
    lut = GetColorTransferFunction("Fluence")
    lut.ApplyPreset("Turbo", True)
    lut.UseLogScale = 1
    lut.RescaleTransferFunction(top * LOW, top)
    glow_display.Opacity = 0.85
    glow_display.SetScalarBarVisibility(view, True)
    bar = GetScalarBar(lut, view)
    bar.Title = "Fluence"
    bar.ComponentTitle = "(log)"

    outline = Show(Outline(Input=volume), view)
    outline.DiffuseColor = [0.7, 0.7, 0.7]

    view.CameraPosition = [args.seed[0], -160.0, 50.0]
    view.CameraFocalPoint = [args.seed[0], args.seed[1], 50.0]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraParallelProjection = 1
    view.CameraParallelScale = 55.0
    Render(view)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    SaveScreenshot(args.output, view, ImageResolution=[600, 700])
    print("wrote", args.output)


if __name__ == "__main__":
    main()
