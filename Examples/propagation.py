"""Writes the propagation of light from the top of the trachea as an image sequence.

    pvpython Examples/propagation.py [--plugin PATH] [--frames 8] [--every 1000] [--output-dir DIR]

Runs Light Diffusion on the bundled CT with time steps (IterationsPerTimeStep), plays them as
ParaView's animation would (each frame continues from the previous one), and writes
DIR/frame-NNN.png, a side-by-side strip DIR/propagation-strip.png, and, if ImageMagick's
`convert` is installed, an animated DIR/propagation.gif. The colour scale is fixed over all
frames (log10 of the fluence, absolute), so one sees the light grow and advance.
"""
import argparse
import os
import shutil
import subprocess
import sys

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkFiltersCore import vtkImageAppend
from vtkmodules.vtkIOImage import vtkPNGReader, vtkPNGWriter

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import main_job  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", default=main_job.default_plugin())
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--every", type=int, default=1000, help="iterations per frame")
    parser.add_argument("--output-dir", default=os.path.join(ROOT, "out", "propagation"))
    args = parser.parse_args()
    main_job.load_plugin(args.plugin)
    os.makedirs(args.output_dir, exist_ok=True)

    volume = XMLImageDataReader(FileName=[os.path.join(ROOT, "Data", "lung-airway.vti")])
    light = main_job.light_diffusion(volume, [-9.9, -174.9, -65.0])
    light.Solver = "Time Stepping"
    light.ComputeIrradiance = 0
    light.IterationsPerTimeStep = args.every
    light.NumberOfIterations = args.every * args.frames
    decades = Calculator(Input=light, ResultArrayName="Log10Fluence",
                         Function="log10(Fluence + 1e-30)")

    view = main_job.black_view([300, 400])
    main_job.show_ct_slice(volume, view, -126.0)
    main_job.show_volume(decades, view, "Log10Fluence", "Inferno (matplotlib)", (-4.0, -0.5),
                         [-4.0, 0.0, 0.5, 0.0, -3.5, 0.15, 0.5, 0.0, -0.5, 0.9, 0.5, 0.0], fixed=True)
    main_job.anterior_camera(view, volume)

    light.UpdatePipelineInformation()
    times = list(light.TimestepValues)
    print("time steps (iterations):", list(times))
    append = vtkImageAppend()
    append.SetAppendAxis(0)
    frames = []
    for index, t in enumerate(times[1:], start=1):
        view.ViewTime = t
        Render(view)
        fd = servermanager.Fetch(light).GetFieldData()
        print("frame %d: iteration %d, tau %.1f mm, this request %.2f s" % (
            index, t, fd.GetArray("LightDiffusionTau").GetValue(0),
            fd.GetArray("LightDiffusionWallTime").GetValue(0)))
        png = os.path.join(args.output_dir, "frame-%03d.png" % index)
        SaveScreenshot(png, view, ImageResolution=[300, 400])
        frames.append(png)
        if index % 2 == 0 or index == 1:
            reader = vtkPNGReader()
            reader.SetFileName(png)
            reader.Update()
            append.AddInputData(reader.GetOutput())
    strip = os.path.join(args.output_dir, "propagation-strip.png")
    writer = vtkPNGWriter()
    writer.SetInputConnection(append.GetOutputPort())
    writer.SetFileName(strip)
    writer.Write()
    print("wrote", strip)
    # ImageMagick's convert (another program of that name may come first on PATH).
    convert = next((c for c in ("/usr/bin/convert", shutil.which("convert")) if c and os.path.exists(c)
                    and "ImageMagick" in subprocess.run([c, "-version"], capture_output=True,
                                                        text=True).stdout), None)
    if convert:
        gif = os.path.join(args.output_dir, "propagation.gif")
        subprocess.run([convert, "-delay", "40", "-loop", "0"] + frames + [gif], check=True)
        print("wrote", gif)
    else:
        print("no ImageMagick: frames only (apt-get install imagemagick for a GIF)")


if __name__ == "__main__":
    main()
