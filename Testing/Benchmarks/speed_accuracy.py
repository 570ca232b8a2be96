"""The speed/accuracy study: every knob that changes the cost, on three reference cases.

    pvpython Testing/Benchmarks/speed_accuracy.py [--plugin PATH] [--output-dir DIR]

Cases: (a) a point source in a homogeneous medium (65^3, D = 1, Ka = 0.02), error = rms
relative error against the analytic phi = S exp(-r sqrt(Ka/D)) / (4 pi D r) for 3 <= r <= 12 voxels;
(b) the airway phantom and (c) the real CT with the CT recipe, error = relative L2 against the
same case's converged fp64 steady state (CG to a residual of 1e-10) on the same grid.
Knobs, one at a time from the Balanced preset (steady state, CG to 1e-4, fp32, full
resolution): precision, solver (FTCS iterations; CG tolerance), FTCS time-step fraction, and
resolution factor; plus the three presets. Time is the filter's own wall time (field data),
on this machine. Writes DIR/speed-accuracy.csv, DIR/SPEED-ACCURACY.md and
DIR/speed-accuracy.png (error against time, log-log, one series per knob).
"""
import argparse
import math
import os
import sys

import numpy as np
from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
from vtkmodules.util.numpy_support import vtk_to_numpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PLUGIN = os.path.join(ROOT, "build", "lib", "paraview-5.11", "plugins", "LightDiffusion",
                      "LightDiffusion.so")
CT_RECIPE = dict(GradientContrast=25.0, AbsorptionMode="Transfer Function",
                 AbsorptionTransferFunction=[-1100, 1e-4, -600, 1e-4, -300, 0.3, 3000, 0.3],
                 SourceRadius=3.0)
# Chosen from this study's first run: coarse resolution is fast but blurs thin walls and thick
# CT slices (77 % error on the real CT at factor 2), so no preset uses it; a loose CG tolerance
# is the cheap knob that keeps the structure.
PRESETS = {
    "Preview": dict(Solver="Steady State", ConvergenceTolerance=1e-2),
    "Balanced": dict(Solver="Steady State", ConvergenceTolerance=1e-4),
    "Accurate": dict(Solver="Steady State", ConvergenceTolerance=1e-8, Precision="Double"),
}


def run(source, seed, settings, scalars=True):
    light = LightDiffusion(Input=source)
    if scalars:
        light.Scalars = ["POINTS", "CT"]
    light.SeedType.Center = seed
    light.SeedType.NumberOfPoints = 1
    light.SeedType.Radius = 0.0
    light.ComputeIrradiance = 0
    for key, value in settings.items():
        setattr(light, key, value)
    light.UpdatePipeline()
    data = servermanager.Fetch(light)
    phi = vtk_to_numpy(data.GetPointData().GetArray("Fluence")).astype(np.float64)
    seconds = data.GetFieldData().GetArray("LightDiffusionWallTime").GetValue(0)
    Delete(light)
    return phi, seconds


def cases():
    homogeneous = Wavelet(WholeExtent=[0, 64, 0, 64, 0, 64])
    k, j, i = np.meshgrid(np.arange(65), np.arange(65), np.arange(65), indexing="ij")
    r = np.sqrt((i - 32.0) ** 2 + (j - 32.0) ** 2 + (k - 32.0) ** 2).ravel()
    exact = np.exp(-r * math.sqrt(0.02)) / (4 * math.pi * np.maximum(r, 1e-9))
    mask = (r >= 3) & (r <= 12)  # far from the vacuum faces (21+ voxels, 3 diffusion lengths)

    def analytic_error(phi):
        return float(np.sqrt(np.mean(((phi[mask] - exact[mask]) / exact[mask]) ** 2)))

    base_h = dict(DiffusionMode="Constant", DiffusionCoefficient=1.0, AbsorptionMode="Constant",
                  AbsorptionCoefficient=0.02)
    yield ("point source 65^3 (analytic)", homogeneous, [32.0, 32.0, 32.0], base_h, False,
           analytic_error)
    for name, path, seed in (
            ("airway phantom 64x64x80", "airway-phantom.vti", [25.2, 25.2, 90.0]),
            ("real CT 176x161x35", "lung-airway.vti", [-9.9, -174.9, -65.0])):
        volume = XMLImageDataReader(FileName=[os.path.join(ROOT, "Data", path)])
        reference, _ = run(volume, seed, dict(CT_RECIPE, Solver="Steady State",
                                              ConvergenceTolerance=1e-10, Precision="Double",
                                              NumberOfIterations=100000))

        def l2(phi, reference=reference):
            return float(np.linalg.norm(phi - reference) / np.linalg.norm(reference))
        yield name, volume, seed, CT_RECIPE, True, l2


def knobs(balanced):
    yield "preset", "Preview", PRESETS["Preview"]
    yield "preset", "Balanced", PRESETS["Balanced"]
    yield "preset", "Accurate", PRESETS["Accurate"]
    yield "precision", "fp64, CG 1e-4", dict(balanced, Precision="Double")
    for tol in (1e-3, 1e-5, 1e-6):
        yield "CG tolerance", "CG %g" % tol, dict(balanced, ConvergenceTolerance=tol)
    for its in (500, 2000, 8000):
        yield "FTCS iterations", "FTCS %d its" % its, dict(Solver="Time Stepping", NumberOfIterations=its,
                                                           ConvergenceTolerance=0.0)
    for fraction in (0.25, 0.5, 1.0):
        yield "FTCS step fraction", "FTCS 2000 its, dt %.2g x limit" % fraction, dict(
            Solver="Time Stepping", NumberOfIterations=2000, ConvergenceTolerance=0.0,
            TimeStepFraction=fraction)
    for factor in (2, 4):
        yield "resolution", "CG 1e-4, factor %d" % factor, dict(balanced, ResolutionFactor=factor)


def plot(rows, png):
    from vtkmodules.vtkChartsCore import vtkChart, vtkChartXY, vtkAxis
    from vtkmodules.vtkCommonCore import vtkFloatArray
    from vtkmodules.vtkCommonDataModel import vtkTable
    from vtkmodules.vtkIOImage import vtkPNGWriter
    from vtkmodules.vtkRenderingContext2D import vtkContextActor, vtkContextScene
    from vtkmodules.vtkRenderingCore import vtkRenderWindow, vtkRenderer, vtkWindowToImageFilter
    import vtkmodules.vtkRenderingContextOpenGL2  # noqa: F401
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
    chart = vtkChartXY()
    chart.SetShowLegend(True)
    chart.GetAxis(vtkAxis.LEFT).SetLogScale(True)
    chart.GetAxis(vtkAxis.BOTTOM).SetLogScale(True)
    chart.GetAxis(vtkAxis.LEFT).SetTitle("error (log)")
    chart.GetAxis(vtkAxis.BOTTOM).SetTitle("filter wall time, s (log)")
    chart.SetTitle("Real CT: error against time, one series per knob")
    colours = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
               (140, 86, 75)]
    ct = [r for r in rows if r["case"].startswith("real CT")]
    for n, knob in enumerate(sorted({r["knob"] for r in ct})):
        points = sorted((r["seconds"], max(r["error"], 1e-9)) for r in ct if r["knob"] == knob)
        table = vtkTable()
        for name in ("t", knob):
            a = vtkFloatArray()
            a.SetName(name)
            table.AddColumn(a)
        table.SetNumberOfRows(len(points))
        for row, (t, e) in enumerate(points):
            table.SetValue(row, 0, t)
            table.SetValue(row, 1, e)
        line = chart.AddPlot(vtkChart.LINE)
        line.SetInputData(table, 0, 1)
        line.SetColor(*colours[n % len(colours)], 255)
        line.SetWidth(2.0)
    scene = vtkContextScene()
    scene.AddItem(chart)
    actor = vtkContextActor()
    actor.SetScene(scene)
    renderer = vtkRenderer()
    renderer.SetBackground(1, 1, 1)
    renderer.AddActor(actor)
    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(800, 560)
    window.AddRenderer(renderer)
    window.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(window)
    writer = vtkPNGWriter()
    writer.SetInputConnection(grab.GetOutputPort())
    writer.SetFileName(png)
    writer.Write()


def pareto(rows):
    front = set()
    for r in rows:
        if not any(o["seconds"] <= r["seconds"] and o["error"] < r["error"] and o is not r for o in rows):
            front.add(id(r))
    return front


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", default=PLUGIN)
    parser.add_argument("--output-dir", default=os.path.join(ROOT, "build", "speed-accuracy"))
    args = parser.parse_args()
    os.makedirs(args.output_dir, exist_ok=True)
    LoadPlugin(args.plugin, remote=False, ns=globals())
    rows = []
    for case, source, seed, base, scalars, error in cases():
        balanced = dict(base, **PRESETS["Balanced"])
        run(source, seed, balanced, scalars)  # warm-up: kernels compiled, files read
        # PoCL compiles a kernel at its first launch: the FTCS steps too (the fused kernel
        # runs only once the light fills the grid, so the warm-up steps long enough for it).
        run(source, seed, dict(base, Solver="Time Stepping", NumberOfIterations=300,
                               ConvergenceTolerance=0.0), scalars)
        for knob, setting, values in knobs(balanced):
            phi, seconds = run(source, seed, dict(base, **values), scalars)
            rows.append(dict(case=case, knob=knob, setting=setting, seconds=seconds, error=error(phi)))
            print("%-30s %-20s %-32s %8.2f s  error %.3g" % (case, knob, setting, seconds,
                                                           rows[-1]["error"]), flush=True)
    with open(os.path.join(args.output_dir, "speed-accuracy.csv"), "w") as f:
        f.write("case,knob,setting,seconds,error\n")
        for r in rows:
            f.write('"%s","%s","%s",%.4f,%.4g\n' % (r["case"], r["knob"], r["setting"], r["seconds"], r["error"]))
    lines = ["| case | knob | setting | wall time (s) | error | Pareto |", "|---|---|---|---:|---:|---|"]
    for case in dict.fromkeys(r["case"] for r in rows):
        subset = [r for r in rows if r["case"] == case]
        front = pareto(subset)
        for r in subset:
            lines.append("| %s | %s | %s | %.2f | %.3g | %s |" % (
                r["case"], r["knob"], r["setting"], r["seconds"], r["error"], "yes" if id(r) in front else ""))
    with open(os.path.join(args.output_dir, "SPEED-ACCURACY.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(rows, os.path.join(args.output_dir, "speed-accuracy.png"))
    print("wrote", args.output_dir)


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)
