"""Strong scaling of the distributed FTCS step (run by run_mpi_scaling.sh).

    mpirun -np N pvbatch --symmetric mpi_scaling.py PLUGIN SIZE GHOSTS REPEATS

On a SIZE^3 Wavelet (D from its gradient, so D is a field), seeded at 8 points spread through
the volume so that the whole grid is active after a few iterations, it times runs of 40 and
240 iterations (fixed counts, no convergence test) and reports the difference / 200: the cost
of one iteration without the set-up (medium, exchange of the input arrays, kernel build). The
wall time is the slowest rank's (field data). Rank 0 prints one CSV row per ghost-layer count:
ranks,size,ghost_layers,ms_per_iter_median,ms_min,ms_max,bytes_sent_per_iter_all_ranks,
exchanges_per_iter,point_updates_per_iter,exchange_ms_per_iter (slowest rank, median)
"""
import statistics
import sys

from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkParallelCore import vtkMultiProcessController

controller = vtkMultiProcessController.GetGlobalController()
rank = controller.GetLocalProcessId()
ranks = controller.GetNumberOfProcesses()


def field(image, name, default=0.0):
    a = image.GetFieldData().GetArray(name)
    return a.GetValue(0) if a else default


def main(plugin, size, ghosts, repeats):
    LoadPlugin(plugin, remote=False, ns=globals())
    n = size - 1
    wavelet = Wavelet(WholeExtent=[0, n, 0, n, 0, n])
    seeds = PointSource(Center=[n / 2.0] * 3, NumberOfPoints=8, Radius=n / 2.5)
    light = LightDiffusionWithCustomSource(Input=wavelet, SeedSource=seeds)
    light.Scalars = ["POINTS", "RTData"]
    light.GradientContrast = 8.0
    light.Solver = "Time Stepping"  # iterations of FTCS per rank
    light.ConvergenceTolerance = 0.0
    light.ComputeIrradiance = 0
    for g in ghosts:
        light.GhostLayers = g
        per_iter, sent, exch = [], None, []
        for r in range(repeats + 1):
            times, spent = [], []
            for iterations in (40, 240):
                light.NumberOfIterations = iterations
                light.UpdatePipeline()
                image = light.GetClientSideObject().GetOutputDataObject(0)
                times.append(field(image, "LightDiffusionWallTime"))
                spent.append(field(image, "LightDiffusionExchangeTime"))
                if iterations == 240:
                    exchanged = field(image, "LightDiffusionBytesExchanged")
                    updates = field(image, "LightDiffusionPointUpdates")
            if r > 0:  # the first round builds kernels and warms caches
                per_iter.append((times[1] - times[0]) / 200.0 * 1e3)
                exch.append((spent[1] - spent[0]) / 200.0 * 1e3)
            sent = exchanged / 240.0
        if rank == 0:
            exchanges = 1.0 / g if ranks > 1 else 0.0
            print("%d,%d,%d,%.3f,%.3f,%.3f,%.0f,%.3f,%.0f,%.3f" % (
                ranks, size, g, statistics.median(per_iter), min(per_iter), max(per_iter), sent,
                exchanges, updates / 240.0, statistics.median(exch)), flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), [int(g) for g in sys.argv[3].split(",")], int(sys.argv[4]))
