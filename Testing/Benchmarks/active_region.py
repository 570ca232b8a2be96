# SPDX-License-Identifier: BSD-3-Clause
"""The active box: light moves at most one point per iteration, so the OpenCL backend updates
only the box the sources can have reached. Counts the point updates and times the filter for a
seed in a corner and a seed in the centre of a SIZE^3 volume (constant D, fixed iteration count,
no convergence test), against the dense count (iterations x points).

    pvpython Testing/Benchmarks/active_region.py [--plugin PATH] [--size 256] [--iterations 100]

Prints a Markdown table (RESULTS.md, "Active box") headed by the CPU and the OpenCL device.
The point updates are exact counts (field data LightDiffusionPointUpdates); the wall time is
the filter's own (LightDiffusionWallTime) of the second of two runs per seed (the first, one
iteration shorter, compiles the kernels that seed's boxes need).
"""
import argparse
import os
import sys

from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import doc_blocks  # noqa: E402

PLUGIN = os.path.join(ROOT, "build", "lib", "paraview-5.11", "plugins", "LightDiffusion",
                      "LightDiffusion.so")


def field(data, name):
    a = data.GetFieldData().GetAbstractArray(name)
    return a.GetValue(0) if a else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plugin", default=PLUGIN)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--iterations", type=int, default=100)
    args = ap.parse_args()
    LoadPlugin(args.plugin, remote=False, ns=globals())
    n, its = args.size, args.iterations
    volume = Wavelet(WholeExtent=[0, n - 1, 0, n - 1, 0, n - 1])
    light = LightDiffusion(Input=volume)
    light.Scalars = ["POINTS", "RTData"]
    light.DiffusionMode = "Constant"
    light.Solver = "Time Stepping"  # the active box is a time-stepping measure
    light.NumberOfIterations = its
    light.ConvergenceTolerance = 0.0
    light.ComputeIrradiance = 0
    light.SeedType.NumberOfPoints = 1
    light.SeedType.Radius = 0.0
    dense = float(its) * n ** 3
    rows = []
    centre = float(n // 2)
    device = "?"
    for name, seed in (("corner (1, 1, 1)", [1.0, 1.0, 1.0]),
                       ("centre (%g, %g, %g)" % (centre, centre, centre), [centre] * 3)):
        # Twice: the first run (one iteration fewer, so that the second must execute again)
        # compiles the kernels this seed's boxes need; the second is the one reported.
        light.SeedType.Center = seed
        for count in (its - 1, its):
            light.NumberOfIterations = count
            light.UpdatePipeline()
            data = servermanager.Fetch(light)
        device = field(data, "LightDiffusionDevice")
        updates = field(data, "LightDiffusionPointUpdates")
        rows.append((name, updates, updates / dense, field(data, "LightDiffusionWallTime")))
    print("Measured on: %s. %d³ points, constant D, %d iterations; dense = %d × %d³ = %.3g "
          "point updates." % (doc_blocks.machine_line(device), n, its, its, n, dense))
    print()
    print("| seed | point updates | share of dense | filter wall time |")
    print("|---|---:|---:|---:|")
    for name, updates, share, seconds in rows:
        print("| %s | %.3g | %.1f %% | %.2f s |" % (name, updates, 100 * share, seconds))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
    os._exit(0)
