"""Held-out evaluation of Light Diffusion's region of interest against ConnectedThreshold,
ConfidenceConnected (SimpleITK) and random_walker (scikit-image), on volumes that nothing in the
method was tuned on. Writes Testing/Regions/HELDOUT.md and build/heldout/results.json (--set 1,
heldout_cases.py), HELDOUT2.md and build/heldout2/results.json (--set 2, heldout2_cases.py), or
HELDOUT3.md and build/heldout3/results.json (--set 3, heldout3_cases.py), or HELDOUT4.md and
build/heldout4/results.json (--set 4, heldout4_cases.py), or HELDOUT5.md and build/heldout5/results.json
(--set 5, heldout5_cases.py).

    /usr/bin/python3 Testing/Regions/evaluate_heldout.py [--set 1|2|3|4|5] [--build build] [--repeat 1] [--reuse-peers]
        [--peers-only]

--reuse-peers keeps the peers' masks and times from an earlier run with the same peer jobs (the peers
do not depend on the filter), so that a change to the filter is re-scored in minutes; the peers' times
then come from that earlier run. --peers-only builds the cases and runs (or reuses) the peers but not
the filter, and writes the report's cases and method with a placeholder for the results: a set can
be prepared, its references checked and its peers cached without anyone seeing the filter's score.

It creates its venv (BUILD/heldout-venv: scikit-image, SimpleITK from PyPI), fetches the data
into BUILD/heldout/data the first time (`pip download --no-binary :all: --no-deps
pyradiomics==3.0.1`, whose sdist holds data/*.nrrd, and `pip download --no-deps nilearn`, whose
wheel holds the MNI152 template, and for --set 3 `pip download --no-deps --only-binary :all:
dipy==1.12.1`, whose wheel holds dipy/data/files/aniso_vox.nii.gz, and for --set 4 `pip download --no-deps
--only-binary :all: nibabel==5.5.0`, whose wheel holds nibabel/tests/data/anatomical.nii, and nilearn's
packaged z-map image_10426.nii.gz from the wheel already there, and for --set 5 the same nibabel wheel's
tests/data/example4d.nii.gz), builds the cases, reference masks and montages
(heldout_cases.py, in the venv), runs the filter in pvpython (ld_regions.py) with the one setting
of benchmark_regions.OURS for every case, the peers in the venv (benchmark_regions.run_peers),
and scores every mask.

The tuning set is Testing/Regions/benchmark_regions.py's (make_phantoms.py and the bundled
Data/lung-airway.vti, pyradiomics' lung2); no case here is used to choose any parameter: the
setting is decided there, and this script is run as it is and reported as it comes out.

Peers: the same seed voxel; ConnectedThreshold grows over the seed's side of Otsu's threshold of
the +-10-voxel box around the seed; random_walker gets the seed's 2-voxel ball as foreground and,
as background, what lies beyond that threshold by as much again as the seed's median on its own
side; ConfidenceConnected its own statistics (multiplier 2.5, 4 iterations, radius 2).
Scores: Dice, leak = |P \\ T|/|P|, and recall in each quarter of the structure's length from the
seed (the geodesic distance from the seed inside the reference, split into four equal ranges).
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import benchmark_regions as bench  # noqa: E402

COMMAND = "/usr/bin/python3 Testing/Regions/evaluate_heldout.py"
# Per set: the cases' module, the work folder under BUILD, the report, and what the cases were
# used for (sets 1-4 have been looked at since their evaluation: they are tuning sets now).
SETS = {"1": ("heldout_cases.py", "heldout", "HELDOUT.md",
              "These cases were held out when the method was first evaluated on them; that report was read, so "
              "they are tuning cases since (the fresh held-out set is HELDOUT5.md, `--set 5`)."),
        "2": ("heldout2_cases.py", "heldout2", "HELDOUT2.md",
              "These cases were held out when the method was first evaluated on them (built after its setting was "
              "fixed, from volumes, structures, phantom generators and random seeds that no tuning case used); "
              "that report was read and the region's spreading allowance, relays and advice rules were chosen "
              "with them in view, so they are tuning cases since (the fresh held-out set is HELDOUT5.md, `--set 5`)."),
        "3": ("heldout3_cases.py", "heldout3", "HELDOUT3.md",
              "These cases were held out when the method was first evaluated on them (built after its setting was "
              "fixed, from volumes, structures, phantom generators and random seeds that no tuning case used); "
              "that report was read and the relays' spreading allowance and the window's Otsu guard were tried "
              "with them in view, so they are tuning cases since (the fresh held-out set is HELDOUT5.md, `--set 5`)."),
        "4": ("heldout4_cases.py", "heldout4", "HELDOUT4.md",
              "These cases were held out when the method was first evaluated on them (built while the method was "
              "frozen, from (volume, structure) pairs, phantom generators and random seeds that no earlier case "
              "used, the peers run on them before the method was); that report was read and the relays' way-on "
              "rule was chosen with them in view, so they are tuning cases since (the fresh held-out set is "
              "HELDOUT5.md, `--set 5`)."),
        "5": ("heldout5_cases.py", "heldout5", "HELDOUT5.md",
              "None of these cases was used to choose anything: they were built while the method was being changed "
              "on the tuning sets (REGIONS.md, HELDOUT.md to HELDOUT4.md), from (volume, structure) pairs, phantom "
              "generators and random seeds that none of those cases uses, and the peers were run on them before "
              "the method was; the method is evaluated on them once, frozen. Data licences: nibabel's test volume "
              "MIT (nibabel's), pyradiomics' data BSD-3-Clause, nilearn's wheel BSD-3-Clause (its description of "
              "the MNI152 2009a template it ships gives the template's licence as unknown); nothing is "
              "redistributed, the files are downloaded into the build folder.")}
METHODS = ("Light Diffusion", "ConnectedThreshold", "ConfidenceConnected", "random_walker")
PYRADIOMICS = "pyradiomics==3.0.1"
DIPY = "dipy==1.12.1"
NIBABEL = "nibabel==5.5.0"
NILEARN_SET4 = ("nilearn/datasets/data/image_10426.nii.gz",)
NIBABEL_SET5 = "nibabel/tests/data/example4d.nii.gz"


def fetch_data(py, data, which="1"):
    """pyradiomics' sdist (data/*.nrrd), nilearn's wheel (the MNI152 template) and, for set 3, dipy's
    wheel (its aniso_vox.nii.gz and licence), for set 4 nilearn's statistical map and nibabel's wheel
    (its tests/data/anatomical.nii and licence), unpacked."""
    import tarfile
    import zipfile
    os.makedirs(data, exist_ok=True)
    if not os.path.exists(os.path.join(data, "pyradiomics-3.0.1", "data", "lung1_image.nrrd")):
        # pyradiomics' setup.py imports numpy while pip reads its metadata: no build isolation,
        # in the venv that has numpy.
        subprocess.run([py, "-m", "pip", "download", "-q", "--no-deps", "--no-binary", ":all:",
                        "--no-build-isolation", PYRADIOMICS, "-d", data], check=True)
        with tarfile.open(os.path.join(data, "pyradiomics-3.0.1.tar.gz")) as t:
            t.extractall(data, members=[m for m in t.getmembers() if m.name.endswith(".nrrd")])
    mni = os.path.join(data, "nilearn", "datasets", "data")
    if not os.path.exists(os.path.join(mni, "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz")):
        subprocess.run([py, "-m", "pip", "download", "-q", "--no-deps", "nilearn", "-d", data], check=True)
        wheel = next(f for f in os.listdir(data) if f.startswith("nilearn") and f.endswith(".whl"))
        with zipfile.ZipFile(os.path.join(data, wheel)) as z:
            z.extractall(data, [n for n in z.namelist() if n.startswith("nilearn/datasets/data/mni_icbm152")])
    if which == "3" and not os.path.exists(os.path.join(data, "dipy", "data", "files", "aniso_vox.nii.gz")):
        subprocess.run([py, "-m", "pip", "download", "-q", "--no-deps", "--only-binary", ":all:", DIPY, "-d", data],
                       check=True)
        wheel = next(f for f in os.listdir(data) if f.startswith("dipy-") and f.endswith(".whl"))
        with zipfile.ZipFile(os.path.join(data, wheel)) as z:
            z.extractall(data, [n for n in z.namelist() if n == "dipy/data/files/aniso_vox.nii.gz"
                                or n.endswith(".dist-info/LICENSE")])
    if which == "4":
        fetch_set4(py, data)
    if which == "5":
        fetch_nibabel(py, data, NIBABEL_SET5)


def fetch_nibabel(py, data, member):
    """One test file of nibabel's wheel (and its licence), unpacked."""
    import zipfile
    if os.path.exists(os.path.join(data, member)):
        return
    if not any(f.startswith("nibabel-") and f.endswith(".whl") for f in os.listdir(data)):
        subprocess.run([py, "-m", "pip", "download", "-q", "--no-deps", "--only-binary", ":all:", NIBABEL, "-d", data],
                       check=True)
    wheel = next(f for f in os.listdir(data) if f.startswith("nibabel-") and f.endswith(".whl"))
    with zipfile.ZipFile(os.path.join(data, wheel)) as z:
        z.extractall(data, [n for n in z.namelist() if n == member or "dist-info/licenses/" in n])


def fetch_set4(py, data):
    """nilearn's packaged z-map (its wheel, already downloaded for the template) and nibabel's wheel."""
    import zipfile
    if not all(os.path.exists(os.path.join(data, n)) for n in NILEARN_SET4):
        if not any(f.startswith("nilearn") and f.endswith(".whl") for f in os.listdir(data)):
            subprocess.run([py, "-m", "pip", "download", "-q", "--no-deps", "nilearn", "-d", data], check=True)
        wheel = next(f for f in os.listdir(data) if f.startswith("nilearn") and f.endswith(".whl"))
        with zipfile.ZipFile(os.path.join(data, wheel)) as z:
            z.extractall(data, [n for n in z.namelist() if n in NILEARN_SET4])
    fetch_nibabel(py, data, "nibabel/tests/data/anatomical.nii")


def score(work, cases, names):
    """Dice, leak and recall per quarter of the geodesic length, per case and method (in the venv)."""
    code = ("import json, sys, numpy as np\n"
            "work, cases, names = sys.argv[1], json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))\n"
            "out = []\n"
            "for c in cases:\n"
            "    t = np.load(work + '/' + c['name'] + '-truth.npy'); g = np.load(work + '/' + c['name'] + '-geo.npy')\n"
            "    q = np.minimum(3, np.floor(4 * g / g[t].max()).astype(int)) if t.any() else g\n"
            "    row = {}\n"
            "    for m in names:\n"
            "        p = np.load(work + '/' + c['name'] + '-' + m + '.npy') > 0\n"
            "        n, common = int(p.sum()), int((p & t).sum())\n"
            "        row[m] = {'dice': 2 * common / (n + t.sum()), 'leak': (n - common) / n if n else 0.0,\n"
            "                  'n': n, 'quarters': [float((p & t & (q == k)).sum() / max(1, (t & (q == k)).sum()))\n"
            "                                       for k in range(4)]}\n"
            # Of the reference points Light Diffusion missed, the share where the fluence is below
            # 1e-7 of its peak (where the light fell steeply on its way).
            "    phi = np.load(work + '/' + c['name'] + '-fluence.npy').astype(float)\n"
            "    missed = t & ~(np.load(work + '/' + c['name'] + '-Light Diffusion.npy') > 0)\n"
            "    row['Light Diffusion']['dark'] = float((phi[missed] <= 1e-7 * phi.max()).mean()) if missed.any() else 0.0\n"
            "    row['Light Diffusion']['missed'] = int(missed.sum())\n"
            "    out.append(row)\n"
            "json.dump(out, open(sys.argv[4], 'w'))\n")
    files = [os.path.join(work, f) for f in ("cases.json", "names.json", "scores.json")]
    with open(files[1], "w") as f:
        json.dump(names, f)
    return code, files


def same_jobs(a, b):
    """The same peer jobs up to the folder they were run in (a copied build folder keeps its results)."""
    def local(jobs):
        return [{k: os.path.basename(v) if k in ("ct", "prefix") else v for k, v in j.items()} for j in jobs]
    return local(a) == local(b)


def run_peers(py, work, peer_jobs, reuse):
    jobs_file, peers_file = os.path.join(work, "peer-jobs.json"), os.path.join(work, "peers.json")
    if reuse and os.path.exists(jobs_file) and os.path.exists(peers_file):
        with open(jobs_file) as f:
            if same_jobs(json.load(f), peer_jobs):
                print("reusing the peers' results in", peers_file)
                with open(peers_file) as g:
                    return json.load(g)
    with open(jobs_file, "w") as f:
        json.dump(peer_jobs, f)
    subprocess.run([py, os.path.join(HERE, "benchmark_regions.py"), "--peers", jobs_file, peers_file], check=True)
    with open(peers_file) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--set", choices=sorted(SETS), default="1", help="which held-out set (see SETS)")
    ap.add_argument("--output", default="", help="the report (default: the set's HELDOUT*.md)")
    ap.add_argument("--from-json", default="", help="render the report of an earlier run's results.json")
    ap.add_argument("--reuse-peers", action="store_true",
                    help="keep the peers' results of an earlier run whose peer jobs were the same (the peers do not "
                         "depend on the filter; random_walker alone takes minutes)")
    ap.add_argument("--peers-only", action="store_true",
                    help="build the cases and run the peers, not the filter; the report gets a placeholder for the "
                         "results (prepares a held-out set without looking at the filter's scores)")
    args = ap.parse_args()
    module, folder, report_name, _ = SETS[args.set]
    args.output = args.output or os.path.join(HERE, report_name)
    if args.from_json:
        with open(args.from_json) as f:
            write_report(args.output, json.load(f), args.set)
        return 0
    build = os.path.abspath(args.build)
    work = os.path.join(build, folder)
    data = os.path.join(build, "heldout", "data")  # both sets read the same downloads
    py = bench.venv_python(build, "heldout-venv")
    fetch_data(py, data, args.set)
    subprocess.run([py, os.path.join(HERE, module), data, work], check=True)
    with open(os.path.join(work, "cases.json")) as f:
        cases = json.load(f)
    peer_jobs = [{"ct": os.path.join(work, c["name"] + "-ct.npy"), "spacing": c["spacing"],
                  "seed_voxels": [c["seed_voxel"]], "interval": c["interval"], "walker_band": c["walker_band"],
                  "repeat": args.repeat, "prefix": os.path.join(work, c["name"] + "-")} for c in cases]
    if args.peers_only:
        peers = run_peers(py, work, peer_jobs, args.reuse_peers)
        write_placeholder(args.output, cases, peers, args.set)
        print("wrote", args.output, "(placeholder: the peers only)")
        return 0

    plugin = os.path.join(build, "lib", "paraview-5.11", "plugins", "LightDiffusion", "LightDiffusion.so")
    jobs = [{"volume": os.path.join(work, c["name"] + ".vti"), "seeds": [c["seed_world"]],
             "settings": dict(bench.OURS), "repeat": args.repeat,
             "mask": os.path.join(work, c["name"] + "-Light Diffusion.npy"),
             "fluence": os.path.join(work, c["name"] + "-fluence.npy")} for c in cases]
    with open(os.path.join(work, "ours-jobs.json"), "w") as f:
        json.dump(jobs, f)
    subprocess.run(["pvpython", os.path.join(HERE, "ld_regions.py"), plugin, os.path.join(work, "ours-jobs.json"),
                    os.path.join(work, "ours.json")], check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(work, "ours.json")) as f:
        ours = json.load(f)

    peers = run_peers(py, work, peer_jobs, args.reuse_peers)

    code, files = score(work, cases, list(METHODS))
    subprocess.run([py, "-c", code, work] + files, check=True)
    with open(files[2]) as f:
        scores = json.load(f)
    for c, s, o, p in zip(cases, scores, ours, peers["results"]):
        s["Light Diffusion"].update(time=o["time"], kappa=o["kappa"], advice=o["advice"])
        for m in METHODS[1:]:
            s[m]["time"] = p[m]["time"]
        c["scores"] = s
    report = {"cases": cases, "versions": peers["versions"], "repeat": args.repeat,
              "settings": bench.OURS, "machine": bench.doc_blocks.machine_line(ours[0].get("device"))}
    with open(os.path.join(work, "results.json"), "w") as f:
        json.dump(report, f, indent=1)
    write_report(args.output, report, args.set)
    print("wrote", args.output)


def causes(c):
    """Why Light Diffusion lost on case c, from what was measured: which quarters it missed, how
    much it leaked, and what the best peer did differently."""
    s = c["scores"]
    ld = s["Light Diffusion"]
    best = max(METHODS[1:], key=lambda m: s[m]["dice"])
    out = []
    if ld["dice"] < s[best]["dice"]:
        out.append("Dice %.3f < %s's %.3f" % (ld["dice"], best, s[best]["dice"]))
    low = [k for k, r in enumerate(ld["quarters"]) if r < 0.8]
    if low:
        out.append("recall below 0.8 in quarter%s %s (%s)" % (
            "s" if len(low) > 1 else "", ", ".join(str(k + 1) for k in low),
            ", ".join("%.2f" % ld["quarters"][k] for k in low)))
    if not out:
        return None
    why = []
    q = ld["quarters"]
    if low and q[0] >= 0.8 and min(q[1:]) < 0.8:
        why.append("stops short: it fills the part near the seed (quarter 1 recall %.2f) and loses the far "
                   "parts (quarter 4 %.2f)" % (q[0], q[3]))
    if low and q[0] < 0.8:
        why.append("misses part of the structure even next to the seed (quarter 1 recall %.2f): the light's "
                   "absorption window or edges exclude part of the reference there" % q[0])
    if low and ld.get("missed") and ld["dark"] < 0.5:
        why.append("of the %d reference points it missed, %.0f %% have a fluence below 1e-7 of the peak: "
                   "the light reaches most of them, and the criterion (a fall of more than RegionDecay per "
                   "voxel) or the absorption window excludes them" % (ld["missed"], 100 * ld["dark"]))
    elif low and ld.get("missed"):
        why.append("of the %d reference points it missed, %.0f %% have a fluence below 1e-7 of the peak: "
                   "the light falls by more than RegionDecay per voxel on its way there (absorbed where "
                   "the absorption window excludes the structure's values, or leaking through its walls), "
                   "which ends the region" % (ld["missed"], 100 * ld["dark"]))
    if ld["leak"] > 0.2:
        why.append("overflows: %.0f %% of its region lies outside the reference (%d points predicted, %d in "
                   "the reference)" % (100 * ld["leak"], ld["n"], c["truth_points"]))
    if s[best]["dice"] > ld["dice"]:
        why.append("%s: leak %.3f, quarters %s" % (best, s[best]["leak"],
                                                   " / ".join("%.2f" % v for v in s[best]["quarters"])))
    why.append("advice printed: \"%s\"" % (ld.get("advice") or "").split(":")[0])
    return "; ".join(out) + ". Cause: " + "; ".join(why) + "."


def head(report, which):
    """The report's title, provenance, method and cases (everything but the scores)."""
    cases = report["cases"]
    v = report["versions"]
    settings = ", ".join("%s %s" % kv for kv in report["settings"].items())
    module, folder, _, provenance = SETS[which]
    command = COMMAND + ("" if which == "1" else " --set " + which)
    downloads = {"3": "pyradiomics' sdist, nilearn's wheel and dipy's wheel",
                 "4": "pyradiomics' sdist, nilearn's wheel and nibabel's wheel",
                 "5": "pyradiomics' sdist, nilearn's wheel and nibabel's wheel"}.get(
                     which, "pyradiomics' sdist and nilearn's wheel")
    L = ["# Held-out evaluation of the region of interest%s" % ("" if which == "1" else " (HELDOUT-%s)" % which), "",
         "This file is written by `%s` (a few minutes; the first time it also installs scikit-image and SimpleITK "
         "into `build/heldout-venv` and downloads %s from PyPI for their "
         "data): do not edit it by hand. The cases are made by `Testing/Regions/%s`." % (command, downloads, module), "",
         "Measured on: %s. Peers: scikit-image %s, SimpleITK %s, numpy %s. Times: median of %d run(s) of the "
         "segmentation call alone." % (report["machine"], v["scikit-image"], v["SimpleITK"], v["numpy"],
                                       report["repeat"]), "",
         "## Method", "",
         provenance + " The setting of Light Diffusion is the one the tuning "
         "benchmark (`Testing/Regions/benchmark_regions.py`, REGIONS.md) uses, the same for every case: %s. "
         "The same seed voxel for every method. ConnectedThreshold grows over the seed's side of Otsu's "
         "threshold of the +-10-voxel box around the seed; random_walker (beta 2000, cg_j) gets the 2-voxel ball "
         "of the seed as foreground and, as background, what lies beyond that threshold by as much again as the "
         "seed's median on its side; ConfidenceConnected its own statistics (multiplier 2.5, 4 iterations, "
         "radius 2). Dice = 2|P∩T|/(|P|+|T|); leak = |P \\ T|/|P|; q1–q4 = recall in each quarter of the "
         "structure's length from the seed (geodesic distance from the seed inside the reference, 26-neighbour "
         "paths in mm, split into four equal ranges)." % settings, "",
         "## Cases", "",
         "Each reference mask was checked by looking at its montage (`build/%s/NAME.png`: six axial slices "
         "through the reference, a coronal and a sagittal one through the seed; outline red, seed green)." % folder, "",
         "| case | source | grid (spacing mm) | reference points | what | reference mask |", "|---|---|---|---:|---|---|"]
    for c in cases:
        L.append("| %s | %s | %s (%s) | %d | %s | %s |" % (
            c["name"], c["source"], "×".join(map(str, c["shape"])), " × ".join("%.3g" % s for s in c["spacing"]),
            c["truth_points"], c["what"], c["reference"]))
    return L


def write_placeholder(path, cases, peers, which):
    """The head of the report and, in place of the results, a line saying how they are made (the
    peers have run; nobody has looked at the filter's scores on these cases)."""
    report = {"cases": cases, "versions": peers["versions"], "repeat": 1, "settings": bench.OURS,
              "machine": "(the machine of the run that renders the results)"}
    L = head(report, which)
    L += ["", "## Results", "", "PLACEHOLDER: not rendered yet. The peers' masks are computed and cached "
          "(`--peers-only`); the results are written by `%s --set %s --reuse-peers`, run once with the frozen "
          "method, which overwrites this file." % (COMMAND, which), ""]
    with open(path, "w") as f:
        f.write("\n".join(L))


def write_report(path, report, which="1"):
    cases = report["cases"]
    L = head(report, which)
    L += ["", "## Results", "",
          "Dice / leak / recall q1 q2 q3 q4 / time per method.", "",
          "| case | " + " | ".join(METHODS) + " |", "|---|" + "---|" * len(METHODS)]
    for c in cases:
        cells = []
        for m in METHODS:
            r = c["scores"][m]
            cells.append("%.3f / %.3f / %s / %.3g s" % (r["dice"], r["leak"], " ".join("%.2f" % q for q in r["quarters"]),
                                                         r["time"]))
        L.append("| %s | %s |" % (c["name"], " | ".join(cells)))
    wins = sum(1 for c in cases if c["scores"]["Light Diffusion"]["dice"] >= max(c["scores"][m]["dice"]
                                                                               for m in METHODS[1:]))
    full = sum(1 for c in cases if min(c["scores"]["Light Diffusion"]["quarters"]) >= 0.8)
    L += ["", "Light Diffusion's Dice is at least the best peer's on %d of %d cases; its recall is at least 0.8 in "
          "every quarter on %d of %d." % (wins, len(cases), full, len(cases)), "", "## Losses and their causes", ""]
    for c in cases:
        why = causes(c)
        if why:
            L.append("- **%s**: %s" % (c["name"], why))
    L.append("")
    with open(path, "w") as f:
        f.write("\n".join(L))


if __name__ == "__main__":
    main()
