"""What a new user waits for: the first Apply of Light Diffusion with every property left alone.

    bash scripts/xvfb.sh pvpython Testing/Benchmarks/first_apply.py [--repeats N] [--old]
        [--cases ct,wavelet,mri] [--plugin PATH]

Cases: the bundled chest CT (Data/lung-airway.vti, 176 x 161 x 35, HU), a Wavelet source of
128^3 = 2.1 M points, and an MRI-like head made here (256 x 256 x 25, 0.94 x 0.94 x 5 mm,
unsigned char 0-255: scalp, skull, brain, ventricles, noise; the same volume on every run).
Each repeat creates a fresh reader and filter (as a new pipeline would) and times
UpdatePipeline (reading the file included); the filter's own wall time, iterations,
convergence flag, residual and the kappa used come from its field data. The table gives the median over the
repeats. --old also runs the previous defaults, pinned (Time Stepping with the automatic
iteration count, ConvergenceTolerance 1e-5, GradientContrast 25, 100 random seed points in a
ball of a tenth of the bounds at the data centre), once per case: they are slow.
"""
import argparse
import os
import statistics
import sys
import time

import numpy as np
from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonDataModel import vtkImageData

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PLUGIN = os.path.join(ROOT, "build", "lib", "paraview-5.11", "plugins", "LightDiffusion",
                      "LightDiffusion.so")
OLD_DEFAULTS = dict(Solver="Time Stepping", NumberOfIterations=0, ConvergenceTolerance=1e-5,
                    GradientContrast=25.0)


def mri_like(path):
    """An MRI-like head in 0-255 units, written once to `path` (binary .vti)."""
    nx, ny, nz = 256, 256, 25
    h = (0.94, 0.94, 5.0)
    z, y, x = np.meshgrid(*(np.arange(n) * s for n, s in zip((nz, ny, nx), h[::-1])),
                          indexing="ij")
    c = (nx * h[0] / 2, ny * h[1] / 2, nz * h[2] / 2)
    r = np.sqrt(((x - c[0]) / 95) ** 2 + ((y - c[1]) / 115) ** 2 + ((z - c[2]) / 70) ** 2)
    s = np.zeros(r.shape)
    s[r < 1.0] = 180.0        # scalp
    s[r < 0.94] = 40.0        # skull
    s[r < 0.88] = 110.0       # brain
    ventricles = np.sqrt(((x - c[0]) / 12) ** 2 + ((y - c[1]) / 35) ** 2 +
                         ((z - c[2]) / 30) ** 2) < 1.0
    s[ventricles] = 25.0
    rng = np.random.default_rng(19)
    s = np.clip(s + rng.normal(0.0, 6.0, s.shape) * (r < 1.0), 0, 255).astype(np.uint8)
    image = vtkImageData()
    image.SetDimensions(nx, ny, nz)
    image.SetSpacing(*h)
    array = numpy_to_vtk(s.ravel(), deep=1)
    array.SetName("MRI")
    image.GetPointData().SetScalars(array)
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter
    writer = vtkXMLImageDataWriter()
    writer.SetInputData(image)
    writer.SetDataModeToBinary()
    writer.SetFileName(path)
    writer.Write()


def source(case, scratch):
    if case == "ct":
        return XMLImageDataReader(FileName=[os.path.join(ROOT, "Data", "lung-airway.vti")])
    if case == "wavelet":
        return Wavelet(WholeExtent=[0, 127, 0, 127, 0, 127])
    path = os.path.join(scratch, "mri-like.vti")
    if not os.path.exists(path):
        mri_like(path)
    return XMLImageDataReader(FileName=[path])


def first_apply(case, scratch, old):
    volume = source(case, scratch)
    light = LightDiffusion(Input=volume)
    if old:
        for key, value in OLD_DEFAULTS.items():
            setattr(light, key, value)
        volume.UpdatePipeline()
        b = volume.GetDataInformation().GetBounds()
        light.SeedType.Center = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
        light.SeedType.NumberOfPoints = 100
        light.SeedType.Radius = 0.1 * max(b[1] - b[0], b[3] - b[2], b[5] - b[4])
    start = time.perf_counter()
    light.UpdatePipeline()
    seconds = time.perf_counter() - start
    fd = servermanager.Fetch(light).GetFieldData()

    def value(name):
        a = fd.GetAbstractArray(name)
        return a.GetVariantValue(0).ToDouble() if a is not None else float("nan")
    row = dict(seconds=seconds, wall=value("LightDiffusionWallTime"),
               iterations=value("LightDiffusionIterations"),
               converged=value("LightDiffusionConverged"),
               residual=value("LightDiffusionRelativeChange"),
               kappa=value("LightDiffusionGradientContrast"),
               points=volume.GetDataInformation().GetNumberOfPoints())
    Delete(light)
    Delete(volume)
    return row


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--old", action="store_true")
    parser.add_argument("--cases", default="ct,wavelet,mri")
    parser.add_argument("--plugin", default=PLUGIN)
    parser.add_argument("--scratch", default=os.path.join(ROOT, "build", "benchmarks"))
    args = parser.parse_args()
    os.makedirs(args.scratch, exist_ok=True)
    LoadPlugin(args.plugin, remote=False, ns=globals())
    print("| case | points | defaults | first Apply s (median of %d) | filter wall s | "
          "iterations | converged | residual | kappa |" % args.repeats)
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    for case in args.cases.split(","):
        for old in ([True, False] if args.old else [False]):
            rows = [first_apply(case, args.scratch, old) for _ in range(1 if old else args.repeats)]
            med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
            print("| %s | %d | %s | %.2f | %.2f | %d | %d | %.2g | %.3g |" % (
                case, med["points"], "previous (pinned)" if old else "current",
                med["seconds"], med["wall"], med["iterations"], med["converged"],
                med["residual"], med["kappa"]))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)
