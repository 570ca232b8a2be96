# SPDX-License-Identifier: BSD-3-Clause
"""Per-iteration times of two peers of ldBenchmark's OpenCL FTCS step, on the same grids.

  pvpython Testing/Benchmarks/peers.py [--sizes 64,128] [--repeats 5] [--csv FILE]
      [--peers numpy,numpy-recompute,vtk6,vtk26] [--budget 60] [--vtk-threads N]
      [--vtk-smp on|off] [--check-fluence FILE --check-size 64 --check-iterations 100]

Peers:
  numpy            plain numpy FTCS of the same discretisation as the ld_step kernel, float32:
                   conservative 7-point stencil, harmonic-mean face coefficients
                   D_f = 2ab/(a+b), vacuum boundary (phi = 0 one spacing outside, the boundary
                   face taking the point's own D), constant Ka treated as in ld::Solver
                   (phi' = (phi + dt sum_f D_f (phi_nb - phi)/h^2) / (1 + dt Ka), clamped at 0,
                   then + dt q/(1 + dt Ka) at the source). The face coefficients times dt/h^2
                   are computed once (what a numpy user would write; the stronger baseline).
  numpy-recompute  the same, recomputing the harmonic means every step (the work the kernel does).
  vtk6, vtk26      vtkImageAnisotropicDiffusion3D, one iteration per Update() (timed per Update,
                   Modified() in between), on a float32 image; vtk6: faces only (the 7-point
                   shape), vtk26: the filter's defaults (faces, edges and corners). It is a
                   different equation (a thresholded homogeneous diffusion, in double internally);
                   it is timed as the stock VTK way of doing one diffusion step on an image.

The problem is ldBenchmark's: n^3 grid, unit spacing, D = 0.6 + 0.3 sin(0.01 i) over the flat
index i (x fastest), Ka = 1e-3, one continuous source of rate 1 in the centre, dt = 0.9 x the
stability limit. The timed state starts at phi = 1 everywhere (as ldBenchmark
--initial-fluence uniform): the whole grid is active from the first step, with no warm-up of
n/2 steps (about 30 s for numpy at 256^3).

A numpy size runs only when its estimated time (from one step) fits --budget seconds, with
fewer repeats (at least 3) when that makes it fit; a VTK size always runs, with fewer repeats
(at least 3) when the repeats would exceed the budget. --check-fluence compares numpy's FTCS from phi = 0 with a
fluence written by ldBenchmark --dump-fluence (same size and iteration count).

VTK's SMP backend is taken from VTK_SMP_BACKEND_IN_USE, set here to STDThread unless the
environment says otherwise (Debian's default is Sequential).
"""

import argparse
import csv
import math
import os
import platform
import sys
import time

os.environ.setdefault("VTK_SMP_BACKEND_IN_USE", "STDThread")

import numpy as np  # noqa: E402

F32 = np.float32
KA = 1e-3
RATE = 1.0


def make_d(n):
    i = np.arange(n ** 3, dtype=np.float64)
    return (0.6 + 0.3 * np.sin(0.01 * i)).astype(F32).reshape(n, n, n)  # [k, j, i]


def harmonic(a, b):
    """2ab/(a+b), 0 where a + b = 0 (double or float32, following the inputs)."""
    s = a + b
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s > 0, 2 * lo * (hi / s), 0).astype(a.dtype)


def face_d(d, axis):
    """Face coefficients along an axis: n+1 faces, the two boundary faces with the point's D."""
    n = d.shape[axis]
    lo = np.take(d, range(0, n - 1), axis=axis)
    hi = np.take(d, range(1, n), axis=axis)
    inner = harmonic(lo, hi)
    first = np.take(d, [0], axis=axis)
    last = np.take(d, [n - 1], axis=axis)
    return np.concatenate([first, inner, last], axis=axis)


def stability_limit(d):
    """1 / max_i sum_faces D_f / h^2, in double, as ld::Problem::StabilityLimit (vacuum)."""
    dd = d.astype(np.float64)
    total = np.zeros_like(dd)
    for axis in range(3):
        f = face_d(dd, axis)
        n = dd.shape[axis]
        total += np.take(f, range(0, n), axis=axis) + np.take(f, range(1, n + 1), axis=axis)
    return 1.0 / total.max()


class NumpyFTCS:
    """phi lives in the interior of a zero-padded array (the vacuum layer), ping-pong."""

    def __init__(self, d, dt, recompute=False, initial=1.0):
        n = d.shape[0]
        self.n = n
        self.recompute = recompute
        self.c = F32(dt)  # dt / h^2 with h = 1
        self.kinv = F32(1.0 / (1.0 + dt * KA))
        self.inc = F32(dt * RATE / (1.0 + dt * KA))
        self.src = (n // 2, n // 2, n // 2)
        self.a = np.zeros((n + 2,) * 3, F32)
        self.b = np.zeros((n + 2,) * 3, F32)
        self.a[1:-1, 1:-1, 1:-1] = initial
        self.d = d
        # Face weights dt/h^2 * D_f: z faces (n+1, n, n), y (n, n+1, n), x (n, n, n+1).
        self.w = [np.empty(s, F32) for s in ((n + 1, n, n), (n, n + 1, n), (n, n, n + 1))]
        self.flux = [np.empty_like(w) for w in self.w]
        self.acc = np.empty((n, n, n), F32)
        if recompute:
            self.s = [np.empty_like(w) for w in self.w]
        else:
            for axis in range(3):
                np.multiply(face_d(d, axis), self.c, out=self.w[axis])

    def _recompute_faces(self):
        # What the kernel does per point and step: s = a + b, 2a(b/s) (D > 0 here, so no test;
        # the min/max symmetrisation of the kernel is left out, it only changes rounding).
        d, c = self.d, self.c
        for axis in range(3):
            w, s = self.w[axis], self.s[axis]
            n = self.n
            inner = [slice(None)] * 3
            inner[axis] = slice(1, n)
            inner = tuple(inner)
            lo = _sl(d, axis, 0, n - 1)
            hi = _sl(d, axis, 1, n)
            np.add(lo, hi, out=s[inner])
            np.divide(hi, s[inner], out=s[inner])
            np.multiply(lo, s[inner], out=w[inner])
            np.multiply(w[inner], F32(2) * c, out=w[inner])
            np.multiply(_sl(d, axis, 0, 1), c, out=_sl(w, axis, 0, 1))
            np.multiply(_sl(d, axis, n - 1, n), c, out=_sl(w, axis, n, n + 1))

    def step(self):
        a, b, acc = self.a, self.b, self.acc
        if self.recompute:
            self._recompute_faces()
        # z (axis 0), y (axis 1), x (axis 2): flux through each face, then its divergence.
        fz, fy, fx = self.flux
        wz, wy, wx = self.w
        np.subtract(a[1:, 1:-1, 1:-1], a[:-1, 1:-1, 1:-1], out=fz)
        np.multiply(fz, wz, out=fz)
        np.subtract(fz[1:], fz[:-1], out=acc)
        np.subtract(a[1:-1, 1:, 1:-1], a[1:-1, :-1, 1:-1], out=fy)
        np.multiply(fy, wy, out=fy)
        np.add(acc, fy[:, 1:], out=acc)
        np.subtract(acc, fy[:, :-1], out=acc)
        np.subtract(a[1:-1, 1:-1, 1:], a[1:-1, 1:-1, :-1], out=fx)
        np.multiply(fx, wx, out=fx)
        np.add(acc, fx[:, :, 1:], out=acc)
        np.subtract(acc, fx[:, :, :-1], out=acc)
        np.add(acc, a[1:-1, 1:-1, 1:-1], out=acc)
        np.multiply(acc, self.kinv, out=acc)
        np.maximum(acc, F32(0), out=b[1:-1, 1:-1, 1:-1])
        k, j, i = self.src
        b[k + 1, j + 1, i + 1] += self.inc
        self.a, self.b = b, a

    def fluence(self):
        return self.a[1:-1, 1:-1, 1:-1]


def _sl(x, axis, lo, hi):
    idx = [slice(None)] * 3
    idx[axis] = slice(lo, hi)
    return x[tuple(idx)]


def summarise(ms):
    ms = sorted(ms)
    m = len(ms) // 2
    med = ms[m] if len(ms) % 2 else 0.5 * (ms[m - 1] + ms[m])
    return med, ms[0], ms[-1]


def time_numpy(n, recompute, repeats, budget, target=0.5):
    d = make_d(n)
    dt = 0.9 * stability_limit(d)
    try:
        s = NumpyFTCS(d, dt, recompute=recompute)
    except MemoryError:
        return None, "out of memory"
    t0 = time.perf_counter()
    s.step()  # warm-up: first touch of the flux arrays
    t1 = time.perf_counter() - t0
    iterations = max(1, min(50, int(round(target / t1))))
    reps = repeats
    if t1 * iterations * reps > budget:
        iterations = 1
        reps = max(3, min(repeats, int(budget / t1)))
        if t1 * reps > budget:
            return None, "skipped: one step took %.1f s, %d repeats exceed the %.0f s budget" % (
                t1, reps, budget)
    ms = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(iterations):
            s.step()
        ms.append((time.perf_counter() - t0) * 1e3 / iterations)
    return (iterations, reps, summarise(ms)), ""


def vtk_threading_note(f):
    from vtkmodules.vtkCommonCore import vtkSMPTools
    return "SMP backend %s (%d threads), EnableSMP %s, NumberOfThreads %d" % (
        vtkSMPTools.GetBackend(), vtkSMPTools.GetEstimatedNumberOfThreads(),
        "on" if f.GetEnableSMP() else "off", f.GetNumberOfThreads())


def time_vtk(n, neighbours, repeats, threads, smp, budget):
    from vtkmodules.util import numpy_support
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkImagingGeneral import vtkImageAnisotropicDiffusion3D

    img = vtkImageData()
    img.SetDimensions(n, n, n)
    img.SetSpacing(1.0, 1.0, 1.0)
    # A smooth positive float32 field (differences far below the threshold: every neighbour
    # diffuses, the filter's full-work path).
    values = make_d(n).ravel()
    arr = numpy_support.numpy_to_vtk(values, deep=1)
    arr.SetName("phi")
    img.GetPointData().SetScalars(arr)
    f = vtkImageAnisotropicDiffusion3D()
    f.SetInputData(img)
    f.SetNumberOfIterations(1)
    if neighbours == 6:
        f.FacesOn()
        f.EdgesOff()
        f.CornersOff()
    f.SetEnableSMP(bool(smp))
    f.SetNumberOfThreads(threads)
    t0 = time.perf_counter()
    f.Update()  # warm-up
    t1 = time.perf_counter() - t0
    if t1 * repeats > budget:
        repeats = max(3, int(budget / t1))
    ms = []
    for _ in range(repeats):
        f.Modified()
        t0 = time.perf_counter()
        f.Update()
        ms.append((time.perf_counter() - t0) * 1e3)
    out = f.GetOutput().GetPointData().GetScalars()
    note = vtk_threading_note(f) + "; scalars %s" % out.GetDataTypeAsString()
    return (1, repeats, summarise(ms)), note


def check_fluence(path, n, iterations):
    ref = np.fromfile(path, dtype=F32)
    if ref.size != n ** 3:
        print("check: %s holds %d values, not %d^3" % (path, ref.size, n))
        return False
    ref = ref.reshape(n, n, n)
    d = make_d(n)
    dt = 0.9 * stability_limit(d)
    ok = True
    for recompute in (False, True):
        s = NumpyFTCS(d, dt, recompute=recompute, initial=0.0)
        for _ in range(iterations):
            s.step()
        mine = s.fluence()
        err = np.abs(mine.astype(np.float64) - ref) / float(ref.max())
        rel = err.max()
        good = rel < 1e-4
        ok &= good
        print("check (%s): %d^3 after %d iterations, dt %.9g, numpy sum %.9g vs ldBenchmark "
              "%.9g; max |diff| / max = %.2e %s" % (
                  "numpy-recompute" if recompute else "numpy", n, iterations, dt,
                  float(mine.sum(dtype=np.float64)), float(ref.sum(dtype=np.float64)), rel,
                  "OK" if good else "MISMATCH"))
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="64,128")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--csv", default="")
    ap.add_argument("--peers", default="numpy,numpy-recompute,vtk6,vtk26")
    ap.add_argument("--budget", type=float, default=60.0,
                    help="seconds one peer may take at one size (one step decides), default 60")
    ap.add_argument("--vtk-threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--vtk-smp", choices=("on", "off"), default="off",
                    help="vtkThreadedImageAlgorithm::EnableSMP (off: vtkMultiThreader)")
    ap.add_argument("--check-fluence", default="")
    ap.add_argument("--check-size", type=int, default=64)
    ap.add_argument("--check-iterations", type=int, default=100)
    args = ap.parse_args()

    if args.check_fluence:
        if not check_fluence(args.check_fluence, args.check_size, args.check_iterations):
            return 1
    sizes = [int(s) for s in args.sizes.split(",") if s]
    peers = [p for p in args.peers.split(",") if p]
    print("python %s, numpy %s, VTK_SMP_BACKEND_IN_USE=%s" % (
        platform.python_version(), np.__version__, os.environ.get("VTK_SMP_BACKEND_IN_USE")))
    rows = []
    fmt = "%6s  %-16s %10s %21s %9s  %s"
    print(fmt % ("size", "peer", "ms/iter", "(min..max)", "Mvox/s", "notes"))
    for n in sizes:
        for peer in peers:
            if peer in ("numpy", "numpy-recompute"):
                res, note = time_numpy(n, peer == "numpy-recompute", args.repeats, args.budget)
                if res:
                    note = "float32, 1 thread (numpy elementwise)"
                    threads = 1
            elif peer in ("vtk6", "vtk26"):
                res, note = time_vtk(n, 6 if peer == "vtk6" else 26, args.repeats,
                                     args.vtk_threads, args.vtk_smp == "on", args.budget)
                threads = args.vtk_threads
            else:
                print("unknown peer %s" % peer)
                return 2
            if not res:
                print(fmt % (n, peer, "-", "", "", note))
                rows.append(dict(size=n, peer=peer, notes=note))
                continue
            iterations, reps, (med, lo, hi) = res
            rng = "(%.3f..%.3f)" % (lo, hi)
            print(fmt % (n, peer, "%.3f" % med, rng, "%.1f" % (n ** 3 / (med * 1e-3) / 1e6), note))
            sys.stdout.flush()
            rows.append(dict(size=n, peer=peer, iterations_per_repeat=iterations, repeats=reps,
                             ms_per_iteration_median=med, ms_min=lo, ms_max=hi,
                             voxel_updates_per_s=n ** 3 / (med * 1e-3), threads=threads,
                             notes=note))
    if args.csv:
        fields = ["size", "peer", "iterations_per_repeat", "repeats", "ms_per_iteration_median",
                  "ms_min", "ms_max", "voxel_updates_per_s", "threads", "notes"]
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=fields)
            w.writeheader()
            for r in rows:
                w.writerow(r)
    return 0


if __name__ == "__main__":
    sys.exit(main())
