"""Regions of interest on phantoms with ground truth, through paraview.simple.

    pvpython TestLightDiffusionRegions.py PLUGIN WORK_DIR

Generates two phantoms of Testing/Regions/make_phantoms.py (their Label volume is the
independent reference) and checks, with the settings of the benchmark (REGIONS.md):
  - Region (the local criterion): Dice >= 0.85 and leak <= 0.05 against the seeded tube
    (tube-vessel, touching-same), advice "ok";
  - DominantSeed with one seed label per tube separates the two touching tubes (Dice >= 0.85 each);
  - AutomaticContrast avoids both failure modes where a fixed kappa fails: with kappa = 1000 the
    light crosses the walls of the branching tree (branching) into the absorbing tissue, so it
    falls steeply along the branches and the local region ends early (at kappa 400 the region's
    relays now carry it on far enough to lose only about 0.05) (Dice at least 0.1 below
    the automatic kappa's, advice "overflow", naming "lower GradientContrast"; on the straight
    tubes, whose absorption window reaches their walls, kappa 1000 loses little); on
    touching-same kappa = 1 stops short (Dice at least 0.15 below the automatic kappa's, leak <= 0.02, advice
    "stops short", naming "raise GradientContrast").
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "Regions"))

import numpy as np  # noqa: E402

import benchmark_regions  # noqa: E402
import ld_regions  # noqa: E402
import make_phantoms  # noqa: E402

failures = []
SETTINGS = benchmark_regions.OURS


def check(ok, what):
    print(("ok  : " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)


def overlap(pred, truth):
    p, t = pred > 0, truth > 0
    return 2.0 * (p & t).sum() / (p.sum() + t.sum()), (p & ~t).sum() / max(1, p.sum())


def main(plugin, work):
    os.makedirs(work, exist_ok=True)
    ld_regions.LoadPlugin(plugin, remote=False, ns=vars(ld_regions))
    import subprocess
    subprocess.run([sys.executable if os.path.basename(sys.executable).startswith("python") else "/usr/bin/python3",
                    os.path.join(os.path.dirname(HERE), "Regions", "make_phantoms.py"), work,
                    "--only", "tube-vessel", "touching-same", "branching"], check=True)
    import json
    with open(os.path.join(work, "phantoms.json")) as f:
        info = json.load(f)
    readers = {}

    def run(name, settings, seeds=None, labels=None):
        path = os.path.join(work, name + ".vti")
        mask = os.path.join(work, "%s-mask.npy" % name)
        out = ld_regions.run_job({"volume": path, "seeds": seeds or info[name]["seeds"], "labels": labels,
                                  "settings": settings, "mask": mask, "repeat": 1}, readers)
        return np.load(mask), out

    automatic_dice = {}
    for name in ("tube-vessel", "touching-same"):
        truth = make_phantoms.read_vti(os.path.join(work, name + ".vti"))[0]["Label"]
        region, out = run(name, SETTINGS)
        dice, leak = overlap(region, truth == 1)
        automatic_dice[name] = dice
        check(dice >= 0.85 and leak <= 0.05, "%s: Region Dice %.3f >= 0.85, leak %.3f <= 0.05 (kappa %.1f)"
              % (name, dice, leak, out["kappa"]))
        check(out["advice"].startswith("ok"), "%s: advice with the automatic kappa is ok: %s" % (name, out["advice"]))

    name = "touching-same"
    truth = make_phantoms.read_vti(os.path.join(work, name + ".vti"))[0]["Label"]
    dominant, out = run(name, SETTINGS, seeds=info[name]["seeds"] + [info[name]["second_seed"]], labels=[1, 2])
    for label in (1, 2):
        dice, leak = overlap(dominant == label, truth == label)
        check(dice >= 0.85, "two labels: DominantSeed == %d against tube %d: Dice %.3f >= 0.85 (leak %.3f)"
              % (label, label, dice, leak))

    tree = make_phantoms.read_vti(os.path.join(work, "branching.vti"))[0]["Label"] == 1
    auto_tree = overlap(run("branching", SETTINGS)[0], tree)[0]
    over, out = run("branching", dict(SETTINGS, AutomaticContrast=0, GradientContrast=1000.0))
    dice, leak = overlap(over, tree)
    check(dice <= auto_tree - 0.1 and out["advice"].startswith("overflow") and "lower GradientContrast" in out["advice"],
          "branching, kappa 1000 overflows: Dice %.3f <= %.3f (the automatic kappa's - 0.1; leak %.3f), advice \"%s\""
          % (dice, auto_tree - 0.1, leak, out["advice"]))
    short, out = run(name, dict(SETTINGS, AutomaticContrast=0, GradientContrast=1.0))
    dice, leak = overlap(short, truth == 1)
    # How far short depends on how far fp32's fluence resolves the tube, which the steady
    # solver's preconditioner changes: judge it against the automatic kappa's Dice.
    check(dice <= automatic_dice[name] - 0.15 and leak <= 0.02,
          "kappa 1 stops short: Dice %.3f <= %.3f (the automatic kappa's - 0.15), leak %.3f <= 0.02 (advice \"%s\")"
          % (dice, automatic_dice[name] - 0.15, leak, out["advice"]))
    check(out["advice"].startswith("stops short") and "raise GradientContrast" in out["advice"],
          "kappa 1: the advice says stops short, raise GradientContrast: \"%s\"" % out["advice"])


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
    print("%d failure(s)" % len(failures))
    sys.stdout.flush()
    os._exit(1 if failures else 0)
