"""The README's main job: light injected at the top of the trachea of a real chest CT.

    pvpython Examples/main_job.py [--plugin PATH] [--data FILE] [--seed X Y Z] [--output PNG]

Loads the Light Diffusion plugin, runs the filter on Data/lung-airway.vti (a crop of a real
chest CT, see Data/README.md) with one seed at the top of the trachea, solves for the steady
state, and writes a picture: a volume rendering of the fluence (log scale, the top three
decades) in front of a coronal CT slice through the carina. The light fills the trachea and
enters both main bronchi; the tissue and the lungs around them stay dark.

The medium is the CT recipe of the README: D from the gradient (edge stopping, kappa = 25
HU/mm) and Ka from a transfer function of the HU value (air 1e-4 /mm, soft tissue and bone
0.3 /mm), so that light that crosses a wall is absorbed within a millimetre or two.
"""
import argparse
import os
import sys

from paraview.simple import *  # noqa: F401,F403

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DECADES = 3.0  # fluence shown: the top DECADES decades below the maximum


def default_plugin():
    return os.path.join(ROOT, "build", "lib", "paraview-5.11", "plugins", "LightDiffusion",
                        "LightDiffusion.so")


def load_plugin(path):
    """Loads the plugin into this module's namespace, where light_diffusion() finds it."""
    if not os.path.exists(path):
        sys.exit("plugin not found: %s (build the project first)" % path)
    LoadPlugin(path, remote=False, ns=globals())


def light_diffusion(volume, seed, kappa=25.0, ka_air=1e-4, ka_tissue=0.3):
    """The filter with the CT recipe, seeded at `seed` (world coordinates)."""
    light = LightDiffusion(Input=volume)
    light.Scalars = ["POINTS", "CT"]
    light.SeedType.Center = seed
    light.SeedType.NumberOfPoints = 1
    light.SeedType.Radius = 0.0
    light.SourceRadius = 3.0
    light.DiffusionMode = "Gradient (edge stopping)"
    light.GradientContrast = kappa
    light.AbsorptionMode = "Transfer Function"
    light.AbsorptionTransferFunction = [-1100, ka_air, -600, ka_air, -300, ka_tissue, 3000, ka_tissue]
    light.Solver = "Steady State"
    # fp32's rounding floor of the true residual on this CT is about 6e-5 (a tighter tolerance
    # ends at the floor with a warning that suggests double precision).
    light.ConvergenceTolerance = 1e-4
    return light


def black_view(size, background=(0.0, 0.0, 0.0)):
    """A render view with a fixed background (black unless given) and no orientation axes."""
    view = CreateView("RenderView")
    view.ViewSize = size
    view.OrientationAxesVisibility = 0
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    view.Background = list(background)
    return view


def show_ct_slice(volume, view, y):
    """A coronal slice of the CT at world y, in grey (-1000 .. 400 HU)."""
    ct_slice = Slice(Input=volume)
    ct_slice.SliceType = "Plane"
    ct_slice.SliceType.Origin = [0.0, y, 0.0]
    ct_slice.SliceType.Normal = [0.0, 1.0, 0.0]
    ct_display = Show(ct_slice, view)
    ColorBy(ct_display, ("POINTS", "CT"))
    ct_lut = GetColorTransferFunction("CT")
    ct_lut.ApplyPreset("Grayscale", True)
    ct_lut.RescaleTransferFunction(-1000.0, 400.0)
    ct_display.SetScalarBarVisibility(view, False)
    return ct_slice


def show_volume(source, view, array, preset, value_range, opacity=None, fixed=False):
    """Shows `source` in `view` as a Volume coloured by its point array `array`: the colour preset
    `preset` over value_range (lo, hi); `opacity`, if given, the opacity function's points (x,
    alpha, 0.5, 0.0 each) over the same range; `fixed`: the colour map never rescales itself."""
    display = Show(source, view)
    display.SetRepresentationType("Volume")
    ColorBy(display, ("POINTS", array))
    lut = GetColorTransferFunction(array)
    if fixed:
        lut.AutomaticRescaleRangeMode = "Never"
    lut.ApplyPreset(preset, True)
    lut.RescaleTransferFunction(*value_range)
    if opacity is not None:
        pwf = GetOpacityTransferFunction(array)
        pwf.Points = opacity
        pwf.RescaleTransferFunction(*value_range)
    return display, lut


def anterior_camera(view, volume):
    """Parallel view from the front (LPS: -y is anterior), head up, framing the volume."""
    bounds = volume.GetDataInformation().GetBounds()
    centre = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]),
              0.5 * (bounds[4] + bounds[5])]
    view.CameraFocalPoint = centre
    view.CameraPosition = [centre[0], centre[1] - 500.0, centre[2]]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraParallelProjection = 1
    view.CameraParallelScale = 0.55 * (bounds[5] - bounds[4])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", default=default_plugin())
    parser.add_argument("--data", default=os.path.join(ROOT, "Data", "lung-airway.vti"))
    parser.add_argument("--output", default=os.path.join(ROOT, "out", "main-job.png"))
    parser.add_argument("--seed", type=float, nargs=3, default=[-9.9, -174.9, -65.0],
                        help="seed position in world coordinates (default: top of the trachea)")
    parser.add_argument("--kappa", type=float, default=25.0, help="gradient contrast (HU/mm)")
    parser.add_argument("--ka-air", type=float, default=1e-4, help="absorption of air (1/mm)")
    parser.add_argument("--ka-tissue", type=float, default=0.3, help="absorption of tissue (1/mm)")
    parser.add_argument("--title", default="", help="text written on the picture")
    parser.add_argument("--slice-y", type=float, default=-151.2,
                        help="coronal CT slice position (default: through the carina)")
    args = parser.parse_args()
    load_plugin(args.plugin)

    volume = XMLImageDataReader(FileName=[args.data])
    light = light_diffusion(volume, args.seed, args.kappa, args.ka_air, args.ka_tissue)
    light.UpdatePipeline()
    top = light.PointData["Fluence"].GetRange()[1]
    fd = servermanager.Fetch(light).GetFieldData()
    print("Light Diffusion: %d CG iterations, relative residual %.2g, %.1f s on %s; max fluence %.3g"
          % (fd.GetArray("LightDiffusionIterations").GetValue(0),
             fd.GetArray("LightDiffusionRelativeChange").GetValue(0),
             fd.GetArray("LightDiffusionWallTime").GetValue(0),
             fd.GetAbstractArray("LightDiffusionDevice").GetValue(0), top))

    # Decades below the maximum: 0 at the peak, -DECADES at the edge of what is shown.
    decades = Calculator(Input=light, ResultArrayName="FluenceDecades",
                         Function="log10(Fluence/%r + 1e-30)" % top)

    view = black_view([700, 800])
    show_ct_slice(volume, view, args.slice_y + 25.0)

    glow, lut = show_volume(decades, view, "FluenceDecades", "Inferno (matplotlib)", (-DECADES, 0.0),
                            [-DECADES, 0.0, 0.5, 0.0, -DECADES + 0.5, 0.15, 0.5, 0.0, 0.0, 0.9, 0.5, 0.0])
    glow.SetScalarBarVisibility(view, True)
    bar = GetScalarBar(lut, view)
    bar.Title = "log10 fluence / max"
    bar.ComponentTitle = ""

    if args.title:
        text = Text(Text=args.title)
        text_display = Show(text, view)
        text_display.FontSize = 20
        text_display.WindowLocation = "Upper Center"
    outline = Show(Outline(Input=volume), view)
    outline.DiffuseColor = [0.6, 0.6, 0.6]

    anterior_camera(view, volume)
    Render(view)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    SaveScreenshot(args.output, view, ImageResolution=[700, 800])
    print("wrote", args.output)


if __name__ == "__main__":
    main()
