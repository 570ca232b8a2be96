"""The speed/accuracy study: every knob that changes the cost, on three reference cases.

    bash scripts/xvfb.sh pvpython Testing/Benchmarks/speed_accuracy.py [--update-docs]
        [--plugin PATH] [--output-dir DIR] [--from-csv CSV]

Cases: (a) a point source in a homogeneous medium (65^3, D = 1, Ka = 0.02), error = rms
relative error against the analytic phi = S exp(-r sqrt(Ka/D)) / (4 pi D r) for 3 <= r <= 12 voxels;
(b) the airway phantom and (c) the real CT with the CT recipe, error = relative L2 against the
same case's converged fp64 steady state (CG to a residual of 1e-10) on the same grid.
Knobs, one at a time from the Balanced preset (steady state, CG to 1e-4, fp32, full
resolution): precision, solver (FTCS iterations; CG tolerance; the preconditioner, multigrid
by default, against Jacobi), FTCS time-step fraction, and
resolution factor; plus the three presets. Time is the filter's own wall time (field data).
Writes DIR/speed-accuracy.csv, DIR/machine.txt (the CPU and the OpenCL device),
DIR/SPEED-ACCURACY.md (the whole document) and DIR/speed-accuracy.png (error against time,
log-log, one series per knob). --update-docs also writes the document to
Testing/SPEED-ACCURACY.md, the plot to Documentation/speed-accuracy.png and the README's
presets table (block readme-accuracy). --from-csv renders all of that from an earlier run's
CSV (and the machine.txt beside it) without measuring.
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
sys.path.insert(0, HERE)
import doc_blocks  # noqa: E402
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
    device = data.GetFieldData().GetAbstractArray("LightDiffusionDevice")
    run.device = device.GetValue(0) if device else "?"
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
    for tol in (1e-2, 1e-4):
        yield "preconditioner", "Jacobi, CG %g" % tol, dict(balanced, Preconditioner="Jacobi",
                                                            ConvergenceTolerance=tol)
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
    from vtkmodules.vtkChartsCore import vtkChart, vtkChartXY, vtkAxis, vtkPlotPoints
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
        line.SetMarkerStyle(vtkPlotPoints.CIRCLE)  # a knob with one setting is a point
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
    """The rows no other row dominates (at least as fast and as accurate, better in one), judged
    on the values as the table prints them (seconds to 0.01, errors to 3 digits), so that a
    reader can check every mark against the table."""
    def key(r):
        return round(r["seconds"], 2), float("%.3g" % r["error"])
    front = set()
    for r in rows:
        t, e = key(r)
        if not any(o is not r and key(o)[0] <= t and key(o)[1] <= e and key(o) != (t, e) for o in rows):
            front.add(id(r))
    return front


COMMAND = "bash scripts/xvfb.sh pvpython Testing/Benchmarks/speed_accuracy.py --update-docs"
PRESET_TEXT = {
    "Preview": "`Solver = Steady State`, `ConvergenceTolerance = 1e-2`",
    "Balanced": "`Solver = Steady State`, `ConvergenceTolerance = 1e-4`",
    "Accurate": "`Solver = Steady State`, `ConvergenceTolerance = 1e-8`, `Precision = Double`",
}


def percent_or_sci(e):
    return "%.2g %%" % (100 * e) if e >= 1e-3 else "%.2g" % e


def find(rows, case_prefix, setting):
    return next((r for r in rows if r["case"].startswith(case_prefix) and r["setting"] == setting), None)


def presets_table(rows, cases):
    lines = ["| preset | settings | " + " | ".join("%s: time, error" % c for c in cases) + " |",
             "|---|---|" + "---|" * len(cases)]
    for name in PRESETS:
        cells = []
        for c in cases:
            r = find(rows, c, name)
            cells.append("-" if r is None else "%.2g s, %s" % (r["seconds"], percent_or_sci(r["error"])))
        lines.append("| %s | %s | %s |" % (name, PRESET_TEXT[name], " | ".join(cells)))
    return "\n".join(lines)


def full_table(rows):
    lines = ["| case | knob | setting | wall time (s) | error | Pareto |", "|---|---|---|---:|---:|---|"]
    for case in dict.fromkeys(r["case"] for r in rows):
        subset = [r for r in rows if r["case"] == case]
        front = pareto(subset)
        for r in subset:
            lines.append("| %s | %s | %s | %.2f | %.3g | %s |" % (
                r["case"], r["knob"], r["setting"], r["seconds"], r["error"], "yes" if id(r) in front else ""))
    return "\n".join(lines)


def findings(rows):
    """What the knobs buy, read off this run's rows (sentences whose rows are missing are left out)."""
    out = []
    ct = "real CT"
    cg = [find(rows, ct, s) for s in ("CG 0.001", "CG 1e-05", "CG 1e-06")]
    if all(cg):
        out.append("- The conjugate-gradient tolerance is the cheap knob: on the real CT, from 1e-3 to "
                   "1e-6 each decade costs %.2g s on average (%.2g s to %.2g s)."
                   % ((cg[2]["seconds"] - cg[0]["seconds"]) / 3, cg[0]["seconds"], cg[2]["seconds"]))
    ftcs = find(rows, ct, "FTCS 8000 its")
    if ftcs:
        out.append("- FTCS (`Time Stepping`) is for watching the light move: 8000 iterations take %.2g s "
                   "on the real CT and are still %s from its steady state. Its step fraction only "
                   "rescales τ per iteration: use the largest (0.9, the default)." % (
                       ftcs["seconds"], percent_or_sci(ftcs["error"])))
    ratios = []
    for case in dict.fromkeys(r["case"] for r in rows):
        a, b = find(rows, case, "Balanced"), find(rows, case, "fp64, CG 1e-4")
        if a and b and a["seconds"] > 0:
            ratios.append(b["seconds"] / a["seconds"])
    if ratios:
        out.append("- Double precision costs %.2g–%.2g× the time of single at the same tolerance "
                   "(row \"fp64, CG 1e-4\" against Balanced); it pays only for tolerances below "
                   "what single precision's rounding reaches (the Accurate preset)." % (min(ratios), max(ratios)))
    res = [find(rows, c, "CG 1e-4, factor %d" % f) for c in ("point source", "airway phantom", ct)
           for f in (2, 4)]
    if all(res):
        out.append("- `ResolutionFactor` 2 or 4 is fast (%.2g–%.2g s on the real CT) but coarsens thin walls "
                   "and the CT's 5 mm slices: %s and %s error on the real CT, %s and %s on the phantom, "
                   "%s and %s on the smooth point source. It suits smooth, nearly homogeneous media; "
                   "no preset uses it." % (
                       res[5]["seconds"], res[4]["seconds"], percent_or_sci(res[4]["error"]),
                       percent_or_sci(res[5]["error"]), percent_or_sci(res[2]["error"]),
                       percent_or_sci(res[3]["error"]), percent_or_sci(res[0]["error"]),
                       percent_or_sci(res[1]["error"])))
    return "\n".join(out)


def document(rows, machine):
    cases = list(dict.fromkeys(r["case"] for r in rows))
    return "\n".join([
        "# Speed and accuracy",
        "",
        "How much accuracy each setting that changes the cost buys, on three reference cases. This file is "
        "written by `%s` (about 2 minutes; it also writes `Documentation/speed-accuracy.png` and the "
        "README's presets table, and the CSV to `build/speed-accuracy/`): do not edit it by hand." % COMMAND,
        "",
        "Measured on: %s." % machine,
        "",
        "## Method",
        "",
        "- **Cases**: a point source in a homogeneous medium (65³, D = 1, Ka = 0.02), error = rms relative "
        "error against the analytic solution S exp(−r √(Ka/D))/(4π D r) for 3 ≤ r ≤ 12 voxels (this includes "
        "the discretisation error of the grid, so it levels off at convergence); the airway phantom "
        "(`Data/airway-phantom.vti`) and the real CT (`Data/lung-airway.vti`) with the CT recipe of the README, "
        "error = relative L2 against the same case's converged fp64 steady state (CG to a residual of 1e-10) on "
        "the same grid (the solver's error only).",
        "- **Knobs**, one at a time from the Balanced preset: precision, the CG tolerance, the preconditioner "
        "(`Preconditioner = Jacobi` against the default multigrid), FTCS iterations, the FTCS step fraction, "
        "`ResolutionFactor`; and the three presets.",
        "- **Time**: the filter's own wall time (field data `LightDiffusionWallTime`: medium mapping, solve, "
        "output), after a warm-up run of each case that compiles the kernels.",
        "- **Pareto**: the settings of a case that no other setting of that case dominates (at least as fast "
        "and as accurate, better in one), judged on the values as printed.",
        "- Half storage is not a row: it serves time stepping only (the steady-state solver refuses it); its "
        "cost is in `Testing/Benchmarks/RESULTS.md` and its accuracy in `Testing/VERIFICATION.md`.",
        "",
        "![error against time on the real CT](../Documentation/speed-accuracy.png)",
        "",
        "## Presets",
        "",
        presets_table(rows, cases),
        "",
        "## What the knobs buy",
        "",
        findings(rows),
        "",
        "## Full table",
        "",
        full_table(rows),
        ""])


def readme_block(rows, machine):
    cases = [c for c in dict.fromkeys(r["case"] for r in rows) if c.startswith("real CT")]
    return "Measured on: %s.\n\n%s" % (machine, presets_table(rows, cases or list(dict.fromkeys(
        r["case"] for r in rows))))


def write_outputs(rows, machine, output_dir, update_docs):
    with open(os.path.join(output_dir, "speed-accuracy.csv"), "w") as f:
        f.write("case,knob,setting,seconds,error\n")
        for r in rows:
            f.write('"%s","%s","%s",%.4f,%.4g\n' % (r["case"], r["knob"], r["setting"], r["seconds"], r["error"]))
    with open(os.path.join(output_dir, "machine.txt"), "w") as f:
        f.write(machine + "\n")
    text = document(rows, machine)
    targets = [os.path.join(output_dir, "SPEED-ACCURACY.md")]
    plots = [os.path.join(output_dir, "speed-accuracy.png")]
    if update_docs:
        targets.append(os.path.join(ROOT, "Testing", "SPEED-ACCURACY.md"))
        plots.append(os.path.join(ROOT, "Documentation", "speed-accuracy.png"))
        doc_blocks.replace_block(os.path.join(ROOT, "README.md"), "readme-accuracy", readme_block(rows, machine))
    for path in targets:
        with open(path, "w") as f:
            f.write(text)
    for png in plots:
        plot(rows, png)
    print(text)
    print("wrote", ", ".join(targets + plots) + (" and the README's presets table" if update_docs else ""))


def read_csv(path):
    import csv
    with open(path, newline="") as f:
        rows = [dict(r, seconds=float(r["seconds"]), error=float(r["error"])) for r in csv.DictReader(f)]
    machine_file = os.path.join(os.path.dirname(os.path.abspath(path)), "machine.txt")
    machine = open(machine_file).read().strip() if os.path.exists(machine_file) else "unknown machine"
    return rows, machine


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", default=PLUGIN)
    parser.add_argument("--output-dir", default=os.path.join(ROOT, "build", "speed-accuracy"))
    parser.add_argument("--update-docs", action="store_true")
    parser.add_argument("--from-csv", default="")
    args = parser.parse_args()
    os.makedirs(args.output_dir, exist_ok=True)
    if args.from_csv:
        rows, machine = read_csv(args.from_csv)
        write_outputs(rows, machine, args.output_dir, args.update_docs)
        return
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
    write_outputs(rows, doc_blocks.machine_line(getattr(run, "device", "?")), args.output_dir,
                  args.update_docs)


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)
