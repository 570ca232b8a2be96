#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The steady state beside its anchors, on the same matrices, in one run.

Runs build/bin/ldAnchorBenchmark (our multigrid-CG, OpenCL fp32 and the C++ reference, and
hypre's PFMG-PCG, timed in that process), which exports each case's matrix (ldAnchorSystem.h:
float64 diagonal and +x/+y/+z couplings, b, and every solver's answer, with a JSON header);
then solves the same matrix with PyAMG's smoothed aggregation + CG (accel='cg', PyAMG's
defaults otherwise), and judges every answer with one function: the true relative residual
||b - A x||_2 / ||b||_2 in double, and the relative L2 error against hypre run to 1e-12.
Prints one markdown table; --update-docs writes it into Testing/Benchmarks/RESULTS.md (section
5, between the anchors markers).

    python3 Testing/Benchmarks/anchors.py [--cases hard:64,hard:128,ct:1] [--repeats 3]
                                          [--amg-repeats 1] [--update-docs]

The first run makes its own venv (build/anchors-venv: pyamg, scipy, numpy from PyPI).
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VENV = os.path.join(ROOT, "build", "anchors-venv")
# One BLAS thread, as hypre runs on one core: OpenBLAS's spinning threads, on two cores
# shared with other work, made PyAMG's setup 30 times slower.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
BEGIN = "<!-- anchors.py: begin -->"
END = "<!-- anchors.py: end -->"


def in_venv():
    """Re-runs this script in its own venv (made on first use)."""
    python = os.path.join(VENV, "bin", "python")
    if os.path.abspath(sys.prefix) == os.path.abspath(VENV):
        return
    if not os.path.exists(python):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([python, "-m", "pip", "install", "-q", "pyamg", "scipy", "numpy"])
    os.execv(python, [python] + sys.argv)


def load(case_dir):
    import numpy as np
    import scipy.sparse as sp

    with open(os.path.join(case_dir, "system.json")) as f:
        head = json.load(f)
    nx, ny, nz = head["dims"]
    read = lambda name: np.fromfile(os.path.join(case_dir, name), dtype="<f8")
    diag, xp, yp, zp, b = (read(n + ".f64") for n in ("diag", "xp", "yp", "zp", "b"))
    head["b"] = b
    head["stencil"] = (diag, xp, yp, zp)
    for s in head["solvers"]:
        s["X"] = read(s["x"])
    return head


def csr(head):
    """A from the exported stencil; building it counts in PyAMG's setup."""
    import scipy.sparse as sp

    diag, xp, yp, zp = head["stencil"]
    nx, ny, _ = head["dims"]
    n = diag.size
    upper = sp.diags([xp[: n - 1], yp[: n - nx], zp[: n - nx * ny]], [1, nx, nx * ny], shape=(n, n))
    return (sp.diags(diag, 0, shape=(n, n)) + upper + upper.T).tocsr()


def residual(A, b, x):
    """The one measure of every answer: ||b - A x||_2 / ||b||_2 in double."""
    import numpy as np

    return float(np.linalg.norm(b - A @ x) / np.linalg.norm(b))


def pyamg_run(head, tolerance, repeats):
    import numpy as np
    import pyamg

    setups, solves = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        A = csr(head)
        ml = pyamg.smoothed_aggregation_solver(A)
        t1 = time.perf_counter()
        history = []
        # PyAMG's cg stops on ||r|| < tol ||b|| (criteria 'rr'): the others' norm.
        x = ml.solve(head["b"], x0=np.zeros_like(head["b"]), tol=tolerance, accel="cg",
                     maxiter=1000, residuals=history)
        t2 = time.perf_counter()
        setups.append(t1 - t0)
        solves.append(t2 - t1)
    median = lambda v: sorted(v)[len(v) // 2]
    return {"name": "PyAMG SA-CG", "setup_s": median(setups), "solve_s": median(solves),
            "iterations": len(history) - 1, "X": x, "A": A}


def rows(case_dirs, tolerance, repeats):
    import numpy as np

    out = []
    for d in case_dirs:
        head = load(d)
        amg = pyamg_run(head, tolerance, repeats)
        A, b = amg["A"], head["b"]
        solvers = head["solvers"]
        tight = solvers[-1]["X"]
        ours = next(s for s in solvers if s["name"].startswith("ours OpenCL"))
        for s in solvers[:-1] + [amg]:
            out.append({
                "grid": head["grid"], "case": head["case"], "solver": s["name"],
                "setup": s["setup_s"], "solve": s["solve_s"], "iterations": s["iterations"],
                "residual": residual(A, b, s["X"]),
                "error": float(np.linalg.norm(s["X"] - tight) / np.linalg.norm(tight)),
                "vs_ours": s["solve_s"] / ours["solve_s"],
            })
    return out


def table(data, head_line):
    lines = [head_line, "",
             "| case | grid | solver | setup s | solve s | solve / ours fp32 | iterations | true residual | error vs 1e-12 |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in data:
        lines.append("| {case} | {grid} | {solver} | {setup:.3f} | {solve:.3f} | {vs_ours:.2f} | "
                     "{iterations} | {residual:.2e} | {error:.2e} |".format(**r))
    return "\n".join(lines) + "\n"


def summary(data):
    """One generated line per case: who solves fastest, and by how much (so that the prose
    stays true when the table is regenerated)."""
    lines = [""]
    for case in dict.fromkeys(r["case"] for r in data):
        rs = [r for r in data if r["case"] == case]
        ours = rs[0]
        parts = []
        for r in rs[2:]:
            ratio = r["solve"] / ours["solve"]
            if abs(ratio - 1) < 0.05:
                how = "solves in the same time (within 5 %)"
            else:
                how = "solves {:.2f}x {}".format(max(ratio, 1 / ratio),
                                                 "faster" if ratio < 1 else "slower")
            parts.append("{} {} (setup {:.2f} s against our {:.2f} s)".format(
                r["solver"], how, r["setup"], ours["setup"]))
        lines.append("- {} ({}): against ours OpenCL fp32 ({:.2f} s to solve), {}.".format(
            case, ours["grid"], ours["solve"], "; ".join(parts)))
    return "\n".join(lines) + "\n"


def update_docs(text):
    path = os.path.join(ROOT, "Testing", "Benchmarks", "RESULTS.md")
    with open(path) as f:
        doc = f.read()
    start, stop = doc.index(BEGIN) + len(BEGIN), doc.index(END)
    with open(path, "w") as f:
        f.write(doc[:start] + "\n" + text + doc[stop:])


def main():
    in_venv()
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default="hard:64,hard:128,ct:1")
    parser.add_argument("--repeats", type=int, default=3)
    # PyAMG's runs take 5-25 s each at 128^3 and on the CT: one keeps the command near 3 min.
    parser.add_argument("--amg-repeats", type=int, default=1)
    parser.add_argument("--tolerance", type=float, default=1e-4)
    parser.add_argument("--binary", default=os.path.join(ROOT, "build", "bin", "ldAnchorBenchmark"))
    parser.add_argument("--export", default=os.path.join(ROOT, "build", "anchors"))
    parser.add_argument("--update-docs", action="store_true")
    args = parser.parse_args()
    cmd = [args.binary, "--cases", args.cases, "--repeats", str(args.repeats), "--tolerance",
           str(args.tolerance), "--export", args.export,
           "--ct", os.path.join(ROOT, "Data", "lung-airway.vti")]
    run = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(run.stdout)
    if run.returncode != 0:
        sys.stderr.write(run.stderr)
        sys.exit("ldAnchorBenchmark failed")
    first = run.stdout.splitlines()[0]
    dirs = [os.path.join(args.export, c.replace(":", "-")) for c in args.cases.split(",")]
    data = rows(dirs, args.tolerance, args.amg_repeats)
    import pyamg
    import scipy
    cpu = platform.machine()
    if os.path.exists("/proc/cpuinfo"):
        with open("/proc/cpuinfo") as f:
            cpu = next((l.split(":", 1)[1].strip() for l in f if l.startswith("model name")), cpu)
    text = table(data, "<!-- python3 Testing/Benchmarks/anchors.py --cases {} --repeats {} -->\n"
                 "{} cores ({}); {}; PyAMG {} (scipy {}), {} run(s).".format(
                     args.cases, args.repeats, os.cpu_count(), cpu, first, pyamg.__version__,
                     scipy.__version__, args.amg_repeats))
    text += summary(data)
    print()
    print(text)
    if args.update_docs:
        update_docs(text)


if __name__ == "__main__":
    main()
