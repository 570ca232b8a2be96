"""Distributed runs under ParaView's MPI engine give the serial result.

    pvbatch --symmetric TestLightDiffusionMPI.py PLUGIN REFDIR --write      (one process)
    mpirun -np N pvbatch --symmetric TestLightDiffusionMPI.py PLUGIN REFDIR

The first form runs every case serially and writes its Fluence, Irradiance and history to
REFDIR; the second runs the same cases on N ranks, where every rank compares its own piece of
the output with the serial result. The volume (a Wavelet, 37 x 29 x 23 points) splits
unevenly for every N > 1. Cases: seeds that exist on one rank only; seeds on every plane
through the middle (so some lie on piece boundaries), the same on all ranks; one source
whose radius crosses pieces, with 3 ghost layers per exchange and the energy history; a run
that stops on a convergence tolerance; the C++ backend; time steps (frames 30, 60, 90, each continuing the last); steady states (fp32, fp64, C++, seeds on
one rank); a 3 x 2 image, where ranks beyond
the third get an empty piece.

Expected: Fluence, Irradiance and Brightness (scaled by the global peak) bit-identical to the
serial run (every point is updated by the same arithmetic in the same order), except for the fp32 steady state: conjugate gradients
add their dot products over ranks in another order, so the iterates differ by float rounding;
the README's bound, per rank's piece, is relative L2 < 2e-6 for Fluence (and Brightness)
and < 5e-5 for Irradiance (a gradient, which amplifies the rounding differences). Observed here: 1.1e-7 and
1.3e-7 at most (2-4 ranks); on other volumes up to 9e-7 and 2.5e-5. fp64 and the C++ backend,
rounded to the float output, are bit-identical. Only the global sums of the history and of the
convergence test are added in another order: they must agree to 1e-6 relative with OpenCL
fp32 (partial sums per row in float) and 1e-12 with the C++ backend (double).
"""
import os
import sys

import numpy as np
from paraview.simple import *  # noqa: F401,F403
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkIntArray, vtkPoints
from vtkmodules.vtkCommonDataModel import vtkPolyData

# The fp32 steady state's promised distance from serial, relative L2 per rank's piece
# (Documentation/TESTING.md, Guarantees).
STEADY_FP32_BOUND = {"Fluence": 2e-6, "Irradiance": 5e-5, "Brightness": 2e-6}
# Brightness (log of Fluence over its global peak, which the ranks agree on) follows Fluence.
ARRAYS = ("Fluence", "Irradiance", "Brightness")
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLImageDataWriter
from vtkmodules.vtkParallelCore import vtkCommunicator, vtkMultiProcessController

controller = vtkMultiProcessController.GetGlobalController()
rank = controller.GetLocalProcessId()
ranks = controller.GetNumberOfProcesses()
WHOLE = [0, 36, 0, 28, 0, 22]
failures = []


def check(ok, what):
    print("[rank %d/%d] %s: %s" % (rank, ranks, "ok  " if ok else "FAIL", what), flush=True)
    if not ok:
        failures.append(what)


def seed_producer(points, only_rank=None):
    """Seeds as a dataset; with only_rank, the points exist on that rank and no other."""
    polydata = vtkPolyData()
    pts = vtkPoints()
    if only_rank is None or rank == only_rank % ranks:
        for p in points:
            pts.InsertNextPoint(p)
    polydata.SetPoints(pts)
    producer = TrivialProducer()
    producer.GetClientSideObject().SetOutput(polydata)
    return producer


def cases(wavelet):
    middle = [18.0, 14.0, 11.0]
    planes = [[middle[0], middle[1], float(z)] for z in range(0, 23)]
    planes += [[middle[0] + 0.4, float(y), middle[2] + 0.5] for y in range(0, 29, 3)]
    return [
        ("one_rank", dict(points=[[5.3, 20.1, 3.7], [30.0, 4.0, 19.0]], only_rank=-1),
         dict(NumberOfIterations=120)),
        ("planes", dict(points=planes), dict(NumberOfIterations=60)),
        ("ball", dict(points=[[18.2, 14.1, 11.3]]),
         dict(NumberOfIterations=100, SourceRadius=6.0, GhostLayers=3, ComputeHistory=1)),
        ("converge", dict(points=[[9.0, 9.0, 15.0]]),
         dict(NumberOfIterations=3000, ConvergenceTolerance=2e-3, ConvergenceCheckInterval=10,
              AbsorptionMode="Albedo", Albedo=0.9)),
        ("reference", dict(points=[[25.5, 7.2, 6.6]], only_rank=0),
         dict(NumberOfIterations=80, Backend="C++ Reference", GhostLayers=2, ComputeHistory=1)),
        # Distributed, the steady state runs Jacobi (multigrid is serial): the serial runs
        # compared with it must too.
        ("steady", dict(points=[[12.0, 15.0, 11.0], [27.0, 14.0, 12.0]]),
         dict(Solver="Steady State", ConvergenceTolerance=1e-6, AbsorptionMode="Albedo",
              Albedo=0.95, Preconditioner="Jacobi")),
        ("steady_fp64", dict(points=[[12.0, 15.0, 11.0]]),
         dict(Solver="Steady State", ConvergenceTolerance=1e-9, Precision="Double",
              AbsorptionMode="Albedo", Albedo=0.95, Preconditioner="Jacobi")),
        ("steady_reference", dict(points=[[20.0, 5.0, 11.0]], only_rank=-1),
         dict(Solver="Steady State", ConvergenceTolerance=1e-9, Backend="C++ Reference",
              AbsorptionMode="Albedo", Albedo=0.95, Preconditioner="Jacobi")),
        ("frames", dict(points=[[30.0, 20.0, 5.0]], only_rank=-1),
         dict(NumberOfIterations=90, IterationsPerTimeStep=30, frames=[30.0, 60.0, 90.0],
              ComputeHistory=1)),
        # A device memory limit between the ranks' needs (3 ranks: 117 vs 124 KiB): some
        # would fall back to the C++ backend alone; all ranks must then run the same one.
        ("fallback", dict(points=[[20.0, 14.0, 11.0]]),
         dict(NumberOfIterations=40, DeviceMemoryLimit=0.117)),
        # 3 x 2 points: with 3 or more ranks some get an empty piece and must still take part.
        ("tiny", dict(points=[[1.0, 0.0, 0.0]]), dict(NumberOfIterations=10, ComputeHistory=1),
         [0, 2, 0, 1, 0, 0]),
    ]


def run(wavelet, seeds, settings):
    light = LightDiffusionWithCustomSource(Input=wavelet, SeedSource=seeds)
    light.Scalars = ["POINTS", "RTData"]
    light.GradientContrast = 8.0
    light.Solver = "Time Stepping"  # the panel's default is the steady state; cases may ask for it
    light.ConvergenceTolerance = 0.0
    frames = settings.get("frames")
    for name, value in settings.items():
        if name != "frames":
            setattr(light, name, value)
    # Time steps: each later frame continues from the cached state of the one before.
    for t in frames or [None]:
        light.UpdatePipeline() if t is None else light.UpdatePipeline(t)
    algorithm = light.GetClientSideObject()
    image = algorithm.GetOutputDataObject(0)
    history = algorithm.GetOutputDataObject(1)
    return algorithm, image, history


def arrays(image):
    pd = image.GetPointData()
    return {name: vtk_to_numpy(pd.GetArray(name)).copy() for name in ARRAYS}


def history_table(table):
    if table is None or table.GetNumberOfRows() == 0:
        return np.zeros((0, 7))
    return np.array([[table.GetValue(r, c).ToDouble() for c in range(table.GetNumberOfColumns())]
                     for r in range(table.GetNumberOfRows())])


def compare(name, settings, wavelet, seeds, refdir, write):
    algorithm, image, history = run(wavelet, seeds, settings)
    path = os.path.join(refdir, name + ".vti")
    iterations = image.GetFieldData().GetArray("LightDiffusionIterations").GetValue(0)
    if write:
        writer = vtkXMLImageDataWriter()
        writer.SetInputData(image)
        writer.SetDataModeToBinary()
        writer.SetFileName(path)
        writer.Write()
        np.save(os.path.join(refdir, name + "-history.npy"), history_table(history))
        np.save(os.path.join(refdir, name + "-iterations.npy"), np.array([iterations]))
        print("wrote %s (%d iterations)" % (path, iterations), flush=True)
        return

    reader = vtkXMLImageDataReader()
    reader.SetFileName(path)
    reader.Update()
    whole = reader.GetOutput()
    nx, ny, nz = whole.GetDimensions()
    ext = image.GetExtent()
    mine = arrays(image) if image.GetNumberOfPoints() else \
        {name: np.zeros(0) for name in ARRAYS}
    ref = arrays(whole)
    reported = image.GetFieldData().GetArray("LightDiffusionRanks")
    reported = int(reported.GetValue(0)) if reported else 1
    check(reported == ranks, "%s: ran on %d ranks (field data says %d)" % (name, ranks, reported))
    expected_iterations = int(np.load(os.path.join(refdir, name + "-iterations.npy"))[0])
    check(iterations == expected_iterations, "%s: %d iterations (serial %d)"
          % (name, iterations, expected_iterations))
    for array in ARRAYS:
        comps = 3 if array == "Irradiance" else 1
        full = ref[array].reshape(nz, ny, nx, comps)
        piece = full[ext[4]:ext[5] + 1, ext[2]:ext[3] + 1, ext[0]:ext[1] + 1].reshape(-1)
        local = mine[array].reshape(-1).astype(piece.dtype)
        same = local.shape == piece.shape and np.array_equal(local, piece)
        scale = float(np.abs(full).max()) or 1.0
        worst = (float(np.abs(local - piece).max()) / scale if local.size else 0.0) \
            if local.shape == piece.shape else np.inf
        if name == "fallback":
            # The serial run falls back (it needs 296 KB); a split one may fit on every rank.
            norm = float(np.linalg.norm(piece)) or 1.0
            l2 = float(np.linalg.norm(local - piece)) / norm if local.shape == piece.shape else np.inf
            check(l2 < 1e-5, "%s: %s on extent %s within rel. L2 %.3g < 1e-5 of serial"
                  % (name, array, list(ext), l2))
            continue
        if name == "steady":
            # fp32 conjugate gradients: the ranks add their dot products in another order, so
            # the iterates differ by float rounding; the bounds of Documentation/TESTING.md (Guarantees), exactly.
            bound = STEADY_FP32_BOUND[array]
            norm = float(np.linalg.norm(piece)) or 1.0
            l2 = float(np.linalg.norm(local - piece)) / norm if local.shape == piece.shape else np.inf
            check(l2 < bound, "%s: %s on extent %s within rel. L2 %.3g < %g of serial (max %.3g)"
                  % (name, array, list(ext), l2, bound, worst))
            continue
        check(same, "%s: %s on extent %s bit-identical to serial (max rel. diff %.3g, %d points)"
              % (name, array, list(ext), worst, local.size // comps))
    check(float(ref["Fluence"].max()) > 0.0, "%s: the serial fluence is not all zero" % name)
    backend = image.GetFieldData().GetAbstractArray("LightDiffusionBackend")
    uses_cpp = vtkIntArray()
    uses_cpp.InsertNextValue(1 if backend and backend.GetValue(0).startswith("C++") else 0)
    total = vtkIntArray()
    controller.AllReduce(uses_cpp, total, vtkCommunicator.SUM_OP)
    check(total.GetValue(0) in (0, ranks), "%s: every rank ran the same backend (%d of %d the C++ one)"
          % (name, total.GetValue(0), ranks))
    expected = np.load(os.path.join(refdir, name + "-history.npy"))
    got = history_table(history)
    if rank == 0:
        # The OpenCL backend adds each row of its box in its own precision (fp32 here), and
        # a rank's rows are shorter than the serial ones: sums agree to float rounding.
        rtol = 1e-12 if settings.get("Backend") == "C++ Reference" else 1e-6
        same_shape = got.shape == expected.shape
        rel = float(np.max(np.abs(got - expected) / np.maximum(np.abs(expected), 1e-300))) \
            if same_shape and got.size else 0.0
        check(same_shape and rel <= rtol,
              "%s: history on rank 0 (%d rows) equals the serial one (max rel. diff %.2g <= %g)"
              % (name, len(got), rel, rtol))
    else:
        check(len(got) == 0, "%s: no history rows on rank %d (rank 0 holds them)" % (name, rank))


def main(plugin, refdir, write):
    LoadPlugin(plugin, remote=False, ns=globals())
    os.makedirs(refdir, exist_ok=True)
    for case in cases(None):
        name, seed_args, settings = case[:3]
        wavelet = Wavelet(WholeExtent=case[3] if len(case) > 3 else WHOLE)
        seeds = seed_producer(**seed_args)
        try:
            compare(name, settings, wavelet, seeds, refdir, write)
        except Exception as e:  # a failed case must not leave the other ranks waiting
            check(False, "%s: %s: %s" % (name, type(e).__name__, e))
        for proxy in (FindSource("LightDiffusionWithCustomSource1"), seeds, wavelet):
            if proxy:
                Delete(proxy)

    if ranks > 1 and not write:
        # Computed from one rank's data, so refused on several, on every rank, without a hang.
        wavelet = Wavelet(WholeExtent=WHOLE)
        seeds = seed_producer([[18.0, 14.0, 11.0]])
        light = LightDiffusionWithCustomSource(Input=wavelet, SeedSource=seeds)
        light.Scalars = ["POINTS", "RTData"]
        light.NumberOfIterations = 5
        light.RegionThreshold = 0.5
        light.UpdatePipeline()
        image = light.GetClientSideObject().GetOutputDataObject(0)
        check(image.GetNumberOfPoints() == 0 or image.GetPointData().GetArray("Fluence") is None,
              "RegionThreshold on %d ranks: refused (no output), and every rank got here" % ranks)
        for proxy in (light, seeds, wavelet):
            Delete(proxy)

    # Every rank ends with the same verdict.
    mine = vtkIntArray()
    mine.InsertNextValue(len(failures))
    total = vtkIntArray()
    controller.AllReduce(mine, total, vtkCommunicator.SUM_OP)
    bad = total.GetValue(0)
    if rank == 0:
        print("%d failure(s) over %d rank(s)" % (bad, ranks), flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--write"]
    # pvbatch skips MPI_Finalize on sys.exit, which mpirun reports as a failure: a passing
    # run ends normally, a failing one exits non-zero on every rank.
    if main(args[0], args[1], "--write" in sys.argv):
        sys.exit(1)
