"""Region-of-interest benchmark: Light Diffusion's Region against scikit-image's random_walker
and SimpleITK's ConnectedThreshold and ConfidenceConnected, on the same phantoms and seeds, in
one run. Writes Testing/Regions/REGIONS.md (every case, losses included) and
build/regions/results.json (everything the report shows, so that --from-json re-renders it
without measuring).

    /usr/bin/python3 Testing/Regions/benchmark_regions.py [--build build] [--repeat 3]
                     [--output Testing/Regions/REGIONS.md] [--from-json RESULTS.json]

It creates its own virtual environment (BUILD/roi-venv, /usr/bin/python3 -m venv, then
pip install scikit-image SimpleITK from PyPI) the first time, generates the phantoms
(make_phantoms.py) and the airway mask of the real CT (recipe below), runs the filter in
pvpython (ld_regions.py, one process, warm) and the peers in the venv (one process), and
compares every mask with the ground truth: Dice = 2|P and T|/(|P|+|T|), leak = |P \\ T|/|P|.
Times are medians of --repeat runs of the segmentation call alone (files already read).

Information each method gets (the same seeds; no method sees the truth):
- Light Diffusion: the seed points; Steady State, AutomaticContrast, AutomaticAbsorption,
  SourceRadius 2, reflective faces, tolerance 1e-4, the local region (RegionScale Local,
  RegionDecay 0.5: grown from the seed while ln phi falls by at most 0.5 per voxel, plus the
  partial-volume rim; RegionThreshold 0.2 only turns it on; RegionRelays 4), no irradiance. RegionDecay 0.5,
  the absorption window's 20 spreads and the test that narrows the window to them
  (ld::AutoContrast::SeparateClass) were chosen on these cases and on evaluate_heldout.py's
  first set (decays 0.5, 1, 1.5; spreads 5, 10, 20, 30, 40); evaluate_heldout.py --set 2 uses
  the setting unchanged.
- ConnectedThreshold: the seed voxels and the interval [m - w, m + w], m and w from the filter's
  automatic estimate (LightDiffusionSeedValue, |LightDiffusionEdgeValue - m|): the widest
  interval our absorption window can take (it takes 20 spreads of the seed's values when that is
  narrower and a class of values lies between), so both see the same intensity information.
- ConfidenceConnected: the seed voxels; multiplier 2.5, 4 iterations, initial radius 2 (its
  own statistics).
- random_walker: foreground markers = the voxels within 2 voxels of the seeds, background
  markers = the voxels whose value is beyond m +- 1.5 w (where our absorption is full);
  data scaled to [0, 1], beta 2000 (the best of 130 (the default), 2000 and 20000 on these
  phantoms: tuned in its favour), mode cg_j, tol 1e-3.

Airway mask of Data/lung-airway.vti (the real CT): CT < -900 HU, the 6-connected component of
the trachea seed voxel (81, 49, 33). Checked slice by slice in the table it prints (one or two
2-D components per slice, areas as in Data/README.md; the same component at -950 and -850 HU
differs by under 7 %). It is itself a connected threshold: ConnectedThreshold with the upper
bound -900 would reproduce it exactly; given our window instead (m + w lies above the lungs'
-850 HU), it leaks into the lungs.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "Testing", "Benchmarks"))
import doc_blocks  # noqa: E402
COMMAND = "/usr/bin/python3 Testing/Regions/benchmark_regions.py"

LUNG_SEED_WORLD = [-9.9, -174.9, -65.0]
LUNG_SEED_VOXEL = (81, 49, 33)  # x, y, z
OURS = {"Solver": "Steady State", "AutomaticContrast": 1, "AutomaticAbsorption": 1, "SourceRadius": 2.0,
        "ConvergenceTolerance": 1e-4, "ComputeIrradiance": 0, "BoundaryCondition": "Reflective",
        "RegionThreshold": 0.2, "RegionScale": "Local", "RegionDecay": 0.5, "RegionRelays": 4}


def venv_python(build, name="roi-venv"):
    """BUILD/NAME/bin/python, with scikit-image and SimpleITK (pip from PyPI the first time)."""
    venv = os.path.join(build, name)
    py = os.path.join(venv, "bin", "python")
    if not os.path.exists(py):
        subprocess.run(["/usr/bin/python3", "-m", "venv", venv], check=True)
    probe = subprocess.run([py, "-c", "import skimage, SimpleITK"], capture_output=True)
    if probe.returncode != 0:
        r = subprocess.run([py, "-m", "pip", "install", "-q", "scikit-image", "SimpleITK"])
        if r.returncode != 0:
            sys.exit("pip could not install scikit-image and SimpleITK from PyPI (no network?); "
                     "the peers cannot run.")
    return py


# ---------------------------------------------------------------- peers (in the venv)
def run_peers(jobs_path, results_path):
    import numpy as np
    import SimpleITK as sitk
    import skimage
    from skimage.segmentation import random_walker
    with open(jobs_path) as f:
        jobs = json.load(f)
    results = []
    for job in jobs:
        ct = np.load(job["ct"]).astype(np.float32)  # (z, y, x)
        spacing = job["spacing"]
        seeds = [tuple(int(round(v)) for v in s) for s in job["seed_voxels"]]  # (x, y, z)
        # ConnectedThreshold's interval and random_walker's unmarked band: the job's own, or
        # from our automatic estimate (seed value m, wall contrast w).
        m, w = job.get("seed_value", 0.0), job.get("window", 0.0)
        lower, upper = job.get("interval", [m - w, m + w])
        band = job.get("walker_band", [m - 1.5 * w, m + 1.5 * w])
        image = sitk.GetImageFromArray(ct)
        image.SetSpacing(spacing)
        out = {}

        def timed(fn):
            times, mask = [], None
            for _ in range(job["repeat"]):
                t0 = time.perf_counter()
                mask = fn()
                times.append(time.perf_counter() - t0)
            return mask, statistics.median(times), times

        def connected():
            f = sitk.ConnectedThresholdImageFilter()
            f.SetLower(float(lower))
            f.SetUpper(float(upper))
            f.SetSeedList(seeds)
            f.SetReplaceValue(1)
            return sitk.GetArrayFromImage(f.Execute(image)) > 0

        def confidence():
            f = sitk.ConfidenceConnectedImageFilter()
            f.SetMultiplier(2.5)
            f.SetNumberOfIterations(4)
            f.SetInitialNeighborhoodRadius(2)
            f.SetSeedList(seeds)
            f.SetReplaceValue(1)
            return sitk.GetArrayFromImage(f.Execute(image)) > 0

        zz, yy, xx = np.indices(ct.shape)

        def walker():
            markers = np.zeros(ct.shape, np.int32)
            markers[(ct < band[0]) | (ct > band[1])] = 2
            for x, y, z in job["seed_voxels"]:
                ball = ((xx - x) * spacing[0]) ** 2 + ((yy - y) * spacing[1]) ** 2 + ((zz - z) * spacing[2]) ** 2 \
                    <= (2.0 * min(spacing)) ** 2
                markers[ball] = 1
            lo, hi = float(ct.min()), float(ct.max())
            data = (ct - lo) / (hi - lo if hi > lo else 1.0)
            labels = random_walker(data, markers, beta=2000, mode="cg_j", tol=1e-3, spacing=spacing[::-1])
            return labels == 1

        for name, fn in (("ConnectedThreshold", connected), ("ConfidenceConnected", confidence),
                         ("random_walker", walker)):
            mask, t, ts = timed(fn)
            np.save(job["prefix"] + name + ".npy", mask)
            out[name] = {"time": t, "times": ts}
        results.append(out)
    with open(results_path, "w") as f:
        json.dump({"results": results, "versions": {"scikit-image": skimage.__version__,
                                                    "SimpleITK": sitk.Version_VersionString(),
                                                    "numpy": np.__version__}}, f, indent=1)


# ---------------------------------------------------------------- driver
def compare(pred, truth):
    p, t = pred > 0, truth > 0
    common = int((p & t).sum())
    dice = 2.0 * common / (p.sum() + t.sum()) if p.sum() + t.sum() else 1.0
    leak = float((p & ~t).sum()) / p.sum() if p.sum() else 0.0
    return float(dice), float(leak), int(p.sum())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--output", default=os.path.join(HERE, "REGIONS.md"))
    ap.add_argument("--from-json", default="", help="render the report of an earlier run's results.json")
    ap.add_argument("--peers", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.peers:
        return run_peers(*args.peers)
    if args.from_json:
        with open(args.from_json) as f:
            write_report(args.output, json.load(f))
        print("wrote", args.output)
        return 0

    import numpy as np
    import make_phantoms
    build = os.path.abspath(args.build)
    work = os.path.join(build, "regions")
    os.makedirs(work, exist_ok=True)
    plugin = os.path.join(build, "lib", "paraview-5.11", "plugins", "LightDiffusion", "LightDiffusion.so")
    worker = os.path.join(HERE, "ld_regions.py")
    py = venv_python(build)

    phantom_dir = os.path.join(work, "phantoms")
    subprocess.run(["/usr/bin/python3", os.path.join(HERE, "make_phantoms.py"), phantom_dir], check=True,
                   stdout=subprocess.DEVNULL)
    with open(os.path.join(phantom_dir, "phantoms.json")) as f:
        phantoms = json.load(f)

    # Cases: the phantoms, then the real CT with its threshold mask.
    cases = []
    for name, info in phantoms.items():
        arrays, shape = make_phantoms.read_vti(os.path.join(phantom_dir, info["file"]))
        np.save(os.path.join(work, name + "-ct.npy"), arrays["CT"])
        cases.append({"name": name, "volume": os.path.join(phantom_dir, info["file"]), "seeds": info["seeds"],
                      "seed_voxels": info["seeds"], "spacing": [1.0, 1.0, 1.0], "truth": arrays["Label"] == 1,
                      "ct": os.path.join(work, name + "-ct.npy"), "what": info["description"],
                      "second_seed": info["second_seed"], "labels": arrays["Label"]})
    lung_vti = os.path.join(ROOT, "Data", "lung-airway.vti")
    lung_npy = os.path.join(work, "lung-ct.npy")
    with open(os.path.join(work, "export.json"), "w") as f:
        json.dump([{"export": lung_vti, "npy": lung_npy}], f)
    subprocess.run(["pvpython", worker, plugin, os.path.join(work, "export.json"), os.path.join(work, "grid.json")],
                   check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(work, "grid.json")) as f:
        grid = json.load(f)[0]
    lung_mask, lung_slices = lung_truth(np.load(lung_npy), py, work)
    cases.append({"name": "lung-airway (real CT)", "volume": lung_vti, "seeds": [LUNG_SEED_WORLD],
                  "seed_voxels": [list(LUNG_SEED_VOXEL)], "spacing": grid["spacing"], "truth": lung_mask,
                  "ct": lung_npy, "what": "Data/lung-airway.vti, trachea seed; mask CT < -900 HU, "
                  "6-connected to the seed", "second_seed": None, "lung": True})

    # Ours, plus the fixed kappas for the automatic-contrast table, plus the label-cost runs.
    jobs = []
    for i, c in enumerate(cases):
        settings = dict(OURS)
        if c.get("lung"):
            settings["SourceRadius"] = 3.0
        c["ours_settings"] = settings
        for tag, extra in (("auto", {}), ("k400", {"AutomaticContrast": 0, "GradientContrast": 400.0}),
                           ("k1", {"AutomaticContrast": 0, "GradientContrast": 1.0})):
            if c.get("lung") and tag != "auto":
                continue
            jobs.append({"case": i, "tag": tag, "volume": c["volume"], "seeds": c["seeds"],
                         "settings": dict(settings, **extra), "repeat": args.repeat if tag == "auto" else 1,
                         "mask": os.path.join(work, "%d-%s.npy" % (i, tag))})
    # cost per extra label: touching-same, 1..4 labels (extra seeds along the two tubes)
    ts = next(c for c in cases if c["name"] == "touching-same")
    a, b = ts["seeds"][0], ts["second_seed"]
    label_seeds = [a, b, [a[0], a[1], a[2] - 16.0], [b[0], b[1], b[2] + 16.0]]
    for k in range(1, 5):
        jobs.append({"case": cases.index(ts), "tag": "labels%d" % k, "volume": ts["volume"],
                     "seeds": label_seeds[:k], "labels": list(range(1, k + 1)), "settings": dict(OURS),
                     "repeat": max(args.repeat, 5), "mask": os.path.join(work, "labels%d.npy" % k)})
    jobs.append({"case": cases.index(ts), "tag": "labels0", "volume": ts["volume"], "seeds": label_seeds[:1],
                 "settings": dict(OURS), "repeat": max(args.repeat, 5), "mask": None})
    with open(os.path.join(work, "ours-jobs.json"), "w") as f:
        json.dump(jobs, f)
    subprocess.run(["pvpython", worker, plugin, os.path.join(work, "ours-jobs.json"),
                    os.path.join(work, "ours.json")], check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(work, "ours.json")) as f:
        ours = json.load(f)
    by = {(j["case"], j["tag"]): r for j, r in zip(jobs, ours)}

    # Peers, with the window of our automatic estimate.
    peer_jobs = []
    for i, c in enumerate(cases):
        r = by[(i, "auto")]
        peer_jobs.append({"ct": c["ct"], "spacing": c["spacing"], "seed_voxels": c["seed_voxels"],
                          "seed_value": r["seed_value"], "window": abs(r["edge_value"] - r["seed_value"]),
                          "repeat": args.repeat, "prefix": os.path.join(work, "%d-" % i)})
    with open(os.path.join(work, "peer-jobs.json"), "w") as f:
        json.dump(peer_jobs, f)
    subprocess.run([py, os.path.abspath(__file__), "--peers", os.path.join(work, "peer-jobs.json"),
                    os.path.join(work, "peers.json")], check=True)
    with open(os.path.join(work, "peers.json")) as f:
        peers = json.load(f)

    rows, auto_rows = [], []
    wins = 0
    for i, c in enumerate(cases):
        truth = c["truth"]
        row = {"case": c["name"], "what": c["what"], "truth": int(truth.sum())}
        r = by[(i, "auto")]
        d, l, n = compare(np.load(by_path(work, i, "auto")), truth)
        row["Light Diffusion"] = {"dice": d, "leak": l, "n": n, "time": r["time"], "kappa": r["kappa"]}
        for name in ("ConnectedThreshold", "ConfidenceConnected", "random_walker"):
            d2, l2, n2 = compare(np.load(os.path.join(work, "%d-%s.npy" % (i, name))), truth)
            row[name] = {"dice": d2, "leak": l2, "n": n2, "time": peers["results"][i][name]["time"]}
        sitk_best = max(row["ConnectedThreshold"]["dice"], row["ConfidenceConnected"]["dice"])
        row["beats_sitk"] = row["Light Diffusion"]["dice"] > sitk_best
        row["beats_all"] = row["Light Diffusion"]["dice"] > max(sitk_best, row["random_walker"]["dice"])
        wins += row["beats_all"]
        rows.append(row)
        if not c.get("lung"):
            auto = {"case": c["name"]}
            for tag in ("auto", "k400", "k1"):
                rr = by[(i, tag)]
                dd, ll, _ = compare(np.load(by_path(work, i, tag)), truth)
                auto[tag] = {"dice": dd, "leak": ll, "kappa": rr["kappa"], "flow": rr["edge_flow"],
                             "open": rr["open_boundary"], "advice": rr["advice"]}
            auto_rows.append(auto)

    # two labels on touching-same: DominantSeed against labels 1 and 2
    dom = np.load(os.path.join(work, "labels2.npy"))
    sep = [compare(dom == k, ts["labels"] == k) for k in (1, 2)]
    label_costs = [(k, by[(cases.index(ts), "labels%d" % k)]["time"], by[(cases.index(ts), "labels%d" % k)]["times"])
                   for k in range(1, 5)]
    plain = by[(cases.index(ts), "labels0")]["time"]
    slope = np.polyfit([k for k, _, _ in label_costs], [t for _, t, _ in label_costs], 1)[0]

    report = {"rows": rows, "auto": auto_rows, "separation": sep, "labels": label_costs, "plain": plain,
              "slope": float(slope), "lung_slices": lung_slices, "versions": peers["versions"],
              "repeat": args.repeat, "wins": int(wins),
              "machine": doc_blocks.machine_line(by[(0, "auto")].get("device"))}
    with open(os.path.join(work, "results.json"), "w") as f:
        json.dump(report, f, indent=1)
    write_report(args.output, report)
    print("wrote", args.output, "and", os.path.join(work, "results.json"))


def by_path(work, i, tag):
    return os.path.join(work, "%d-%s.npy" % (i, tag))


def lung_truth(ct, py, work):
    """CT < -900, the 6-connected component of the seed; per-slice areas and 2-D components."""
    import numpy as np
    code = ("import numpy as np, scipy.ndimage as nd, json, sys\n"
            "ct = np.load(sys.argv[1]); x, y, z = %r\n"
            "out = {}\n"
            "for thr in (-950, -900, -850):\n"
            "    lab, _ = nd.label(ct < thr)\n"
            "    comp = lab == lab[z, y, x]\n"
            "    out[thr] = comp\n"
            "np.save(sys.argv[2], out[-900])\n"
            "rows = []\n"
            "for k in range(ct.shape[0] - 1, -1, -1):\n"
            "    sl, n = nd.label(out[-900][k])\n"
            "    rows.append([k, int(out[-900][k].sum()), int(n), int(out[-950][k].sum()), int(out[-850][k].sum())])\n"
            "json.dump(rows, open(sys.argv[3], 'w'))\n") % (LUNG_SEED_VOXEL,)
    mask_path, rows_path = os.path.join(work, "lung-mask.npy"), os.path.join(work, "lung-slices.json")
    subprocess.run([py, "-c", code, os.path.join(work, "lung-ct.npy"), mask_path, rows_path], check=True)
    with open(rows_path) as f:
        return np.load(mask_path), json.load(f)


def write_report(path, report):
    rows, auto_rows, sep = report["rows"], report["auto"], report["separation"]
    label_costs, plain, slope = report["labels"], report["plain"], report["slope"]
    versions, repeat, wins = report["versions"], report["repeat"], report["wins"]
    methods = ("Light Diffusion", "ConnectedThreshold", "ConfidenceConnected", "random_walker")
    L = ["# Regions of interest: Light Diffusion against region growing and the random walker", "",
         "This file is written by `%s` (about 3 minutes, more the first time, when it installs "
         "scikit-image and SimpleITK from PyPI into `build/roi-venv`): do not edit it by hand." % COMMAND, "",
         "Measured on: %s. Peers: scikit-image %s, SimpleITK %s, numpy %s (venv). Light Diffusion: OpenCL, fp32. "
         "Times are medians of %d runs of the segmentation call alone (files already read); Dice and leak depend on "
         "the machine only through rounding." % (report["machine"], versions["scikit-image"], versions["SimpleITK"],
                                        versions["numpy"], repeat), "",
         "## Method", "",
         "The same seeds for every method; no method sees the truth. Light Diffusion: Steady State, "
         "AutomaticContrast, AutomaticAbsorption, SourceRadius 2 (3 mm on the real CT), reflective faces, "
         "tolerance 1e-4, the local region (RegionScale Local, RegionDecay 0.5, RegionRelays 4; RegionThreshold 0.2 turns it on). "
         "ConnectedThreshold and "
         "random_walker also get the intensity window of our automatic estimate (seed value m, wall contrast w); "
         "ConfidenceConnected uses its own statistics. The details (and the airway mask of the real CT) are in "
         "the benchmark's docstring. Dice = 2|P∩T|/(|P|+|T|); leak = |P \\ T|/|P| (the share of the predicted "
         "region outside the truth).", "",
         "## Dice, leak and time", "",
         "| case | truth points | " + " | ".join("%s Dice / leak / time" % m for m in methods) + " | LD best Dice? |",
         "|---|---:|" + "---|" * len(methods) + "---|"]
    for r in rows:
        cells = ["%.3f / %.3f / %.3g s" % (r[m]["dice"], r[m]["leak"], r[m]["time"]) for m in methods]
        verdict = "yes" if r["beats_all"] else ("beats SimpleITK only" if r["beats_sitk"] else "**no**")
        L.append("| %s | %d | %s | %s |" % (r["case"], r["truth"], " | ".join(cells), verdict))
    sitk_times = [r[m]["time"] for r in rows for m in ("ConnectedThreshold", "ConfidenceConnected")]
    ours_times = [r["Light Diffusion"]["time"] for r in rows]
    faster = sum(1 for r in rows if r["Light Diffusion"]["time"] <=
                 min(r["ConnectedThreshold"]["time"], r["ConfidenceConnected"]["time"]))
    L += ["", "Light Diffusion has the best Dice of the four methods on %d of %d cases, and a better Dice than both "
          "SimpleITK filters on %d of %d. It is never the fastest: the SimpleITK region growers take %.2g–%.2g s, "
          "the diffusion solve %.2g–%.2g s (at equal or lower time than both on %d of %d cases). Against "
          "random_walker, the other method that solves a linear system, the time ratio (random_walker / ours) is: "
          "%s." % (wins, len(rows), sum(r["beats_sitk"] for r in rows), len(rows), min(sitk_times), max(sitk_times),
                   min(ours_times), max(ours_times), faster, len(rows),
                   ", ".join("%s %.2f" % (r["case"], r["random_walker"]["time"] / r["Light Diffusion"]["time"])
                             for r in rows)), ""]
    L += ["Cases:", ""] + ["- **%s**: %s" % (r["case"], r["what"]) for r in rows] + [""]

    L += ["## Automatic contrast against the two failure modes (paper Fig. 2c/2d)", "",
          "Same settings (automatic absorption on), kappa automatic, fixed too high (400: overflow) and too low "
          "(1: stops short). Diagnostics from the filter's field data: edge flow = share of the light flow "
          "through faces at wall-gradient points (`LightDiffusionEdgeFlowFraction`), open = share of the "
          "region's boundary that opens onto more of the structure (`LightDiffusionOpenBoundaryFraction`), "
          "and the advice string (`LightDiffusionRegionAdvice`).", "",
          "| case | auto kappa | auto Dice / leak | kappa 400 Dice / leak | kappa 1 Dice / leak | edge flow auto / 400 / 1 | open auto / 400 / 1 | advice auto / 400 / 1 |",
          "|---|---:|---|---|---|---|---|---|"]
    short = lambda a: (a or "").split(":")[0]
    for a in auto_rows:
        L.append("| %s | %.1f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.2f / %.2f / %.2f | %.3f / %.3f / %.3f | %s / %s / %s |" % (
            a["case"], a["auto"]["kappa"], a["auto"]["dice"], a["auto"]["leak"], a["k400"]["dice"], a["k400"]["leak"],
            a["k1"]["dice"], a["k1"]["leak"], a["auto"]["flow"], a["k400"]["flow"], a["k1"]["flow"],
            a["auto"]["open"], a["k400"]["open"], a["k1"]["open"], short(a["auto"]["advice"]),
            short(a["k400"]["advice"]), short(a["k1"]["advice"])))
    # "overflow and stops short" counts for both words.
    count = lambda tag, word: sum(1 for a in auto_rows if word in short(a[tag]["advice"]))
    L += ["", "The advice says \"ok\" for %d of %d automatic runs, \"overflow\" for %d of %d kappa-400 runs and "
          "\"stops short\" for %d of %d kappa-1 runs." % (
              count("auto", "ok"), len(auto_rows), count("k400", "overflow"), len(auto_rows),
              count("k1", "stops short"), len(auto_rows))]
    L += ["", "## Several seeds: one run per label", "",
          "touching-same, two labels (one seed in each tube): DominantSeed == 1 against tube 1: Dice %.3f, "
          "leak %.3f; DominantSeed == 2 against tube 2: Dice %.3f, leak %.3f." % (sep[0][0], sep[0][1], sep[1][0], sep[1][1]),
          "", "| labels | time (median) | runs |", "|---:|---:|---|"]
    L.append("| none (plain run, 1 seed) | %.3f s | |" % plain)
    for k, t, ts in label_costs:
        L.append("| %d | %.3f s | %s |" % (k, t, ", ".join("%.3f" % v for v in ts)))
    L += ["", "Cost per extra label (least-squares slope over 1–4 labels): %.3f s, about one more solve; "
          "the wrapper itself costs the difference between the 1-label and the plain run." % slope, ""]
    L += ["## The real CT's airway mask, slice by slice", "",
          "CT < -900 HU, 6-connected to the trachea seed voxel (81, 49, 33). Per slice (k from the top): points "
          "in the mask, its 2-D components, and the same component at -950 and -850 HU. What to look for: one "
          "component (the trachea, 160–690 px per slice in Data/README.md) from the top down to the carina, "
          "which Data/README.md puts between source slices 40 and 39 (crop k = 14 and 13); two (the main "
          "bronchi) below it, three where a lobar bronchus branches off; and no jump into the lungs: a leak "
          "would add thousands of points per slice, and would appear at -850 HU first.", "",
          "| k | points (-900) | 2-D components | points (-950) | points (-850) |", "|---:|---:|---:|---:|---:|"]
    for k, n, comps, a, b in report["lung_slices"]:
        L.append("| %d | %d | %d | %d | %d |" % (k, n, comps, a, b))
    L.append("")
    with open(path, "w") as f:
        f.write("\n".join(L))


if __name__ == "__main__":
    main()
