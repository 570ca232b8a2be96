"""Checks LightDiffusionRegionAdvice: on the tuning phantoms of benchmark_regions.py (never the
held-out volumes of evaluate_heldout.py), runs the benchmark's setting made wrong in one way at
a time, reads the advice of each run, applies one step of every change it names, runs again
and counts the (setting, case) pairs where following the advice raised Dice. Writes
Testing/Regions/ADVICE.md and build/advice/results.json (--from-json re-renders it).

    /usr/bin/python3 Testing/Regions/advice_sweep.py [--build build] [--output Testing/Regions/ADVICE.md]
                     [--from-json RESULTS.json]

One step: GradientContrast x4 (raise) or /4 (lower) from the kappa the run used (automatic
contrast then off); RegionDecay x4 or /4; AbsorptionCoefficient x10 or /10; "use Precision
Double" sets Precision Double. A pair counts as right when the advice names a change and
following it raises Dice by more than 0.005, or when it says "ok" and the wrong setting's Dice
is within 0.02 of the benchmark setting's (that setting did no harm there). The advice never
sees the truth; only the scoring does.
"""
import argparse
import json
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "Testing", "Benchmarks"))
import benchmark_regions  # noqa: E402
import doc_blocks  # noqa: E402

COMMAND = "/usr/bin/python3 Testing/Regions/advice_sweep.py"
# The wrong settings: name, the properties that differ from benchmark_regions.OURS.
WRONG = [
    ("kappa 1000", {"AutomaticContrast": 0, "GradientContrast": 1000.0}),
    ("kappa 400", {"AutomaticContrast": 0, "GradientContrast": 400.0}),
    ("kappa 2", {"AutomaticContrast": 0, "GradientContrast": 2.0}),
    ("kappa 0.5", {"AutomaticContrast": 0, "GradientContrast": 0.5}),
    ("RegionDecay 0.1", {"RegionDecay": 0.1}),
    ("RegionDecay 0.2", {"RegionDecay": 0.2}),
    ("RegionDecay 3", {"RegionDecay": 3.0}),
    ("RegionDecay 8", {"RegionDecay": 8.0}),
    ("absorption 0.03", {"AbsorptionCoefficient": 0.03}),
    ("absorption 0.3", {"AbsorptionCoefficient": 0.3}),
]
STEP = {"GradientContrast": 4.0, "RegionDecay": 4.0, "AbsorptionCoefficient": 10.0}
ACTION = re.compile(r"\b(raise|lower) (GradientContrast|RegionDecay|AbsorptionCoefficient)\b")


def verdict(advice):
    return (advice or "").split(":")[0]


def follow(settings, advice, kappa):
    """The settings after one step of every change the advice names (None: it names none)."""
    out, changed = dict(settings), False
    for direction, prop in ACTION.findall(advice or ""):
        factor = STEP[prop] if direction == "raise" else 1.0 / STEP[prop]
        if prop == "GradientContrast":
            out["AutomaticContrast"] = 0
            out[prop] = kappa * factor
        else:
            out[prop] = benchmark_regions.OURS.get(prop, 3e-4) if prop not in out else out[prop]
            out[prop] = out[prop] * factor
        changed = True
    if "use Precision Double" in (advice or ""):
        out["Precision"] = "Double"
        changed = True
    return out if changed else None


def run_jobs(worker, plugin, jobs, path):
    with open(path + "-jobs.json", "w") as f:
        json.dump(jobs, f)
    subprocess.run(["pvpython", worker, plugin, path + "-jobs.json", path + ".json"], check=True,
                   stdout=subprocess.DEVNULL)
    with open(path + ".json") as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--output", default=os.path.join(HERE, "ADVICE.md"))
    ap.add_argument("--from-json", default="")
    args = ap.parse_args()
    if args.from_json:
        with open(args.from_json) as f:
            write_report(args.output, json.load(f))
        return 0
    import numpy as np
    import make_phantoms
    build = os.path.abspath(args.build)
    work = os.path.join(build, "advice")
    phantom_dir = os.path.join(work, "phantoms")
    os.makedirs(work, exist_ok=True)
    plugin = os.path.join(build, "lib", "paraview-5.11", "plugins", "LightDiffusion", "LightDiffusion.so")
    worker = os.path.join(HERE, "ld_regions.py")
    subprocess.run(["/usr/bin/python3", os.path.join(HERE, "make_phantoms.py"), phantom_dir], check=True,
                   stdout=subprocess.DEVNULL)
    with open(os.path.join(phantom_dir, "phantoms.json")) as f:
        phantoms = json.load(f)
    cases = list(phantoms)
    truth = {c: make_phantoms.read_vti(os.path.join(phantom_dir, phantoms[c]["file"]))[0]["Label"] == 1
             for c in cases}

    def job(case, tag, settings):
        return {"volume": os.path.join(phantom_dir, phantoms[case]["file"]), "seeds": phantoms[case]["seeds"],
                "settings": settings, "repeat": 1, "mask": os.path.join(work, "%s-%s.npy" % (case, tag)),
                "case": case, "tag": tag}

    def dice(j):
        return benchmark_regions.compare(np.load(j["mask"]), truth[j["case"]])[0]

    first = [job(c, "base", dict(benchmark_regions.OURS)) for c in cases]
    first += [job(c, "w%d" % i, dict(benchmark_regions.OURS, **extra)) for i, (_, extra) in enumerate(WRONG)
              for c in cases]
    r1 = run_jobs(worker, plugin, first, os.path.join(work, "first"))
    by = {(j["case"], j["tag"]): (j, r) for j, r in zip(first, r1)}
    second = []
    for j, r in zip(first, r1):
        s = follow(j["settings"], r["advice"], r["kappa"] or benchmark_regions.OURS.get("GradientContrast", 25.0))
        if j["tag"] != "base" and s is not None:
            second.append(job(j["case"], j["tag"] + "-f", s))
    r2 = run_jobs(worker, plugin, second, os.path.join(work, "second")) if second else []
    by.update({(j["case"], j["tag"]): (j, r) for j, r in zip(second, r2)})

    rows = []
    for i, (name, extra) in enumerate(WRONG):
        row = {"setting": name, "cells": []}
        for c in cases:
            base = dice(by[(c, "base")][0])
            j, r = by[(c, "w%d" % i)]
            cell = {"case": c, "base": base, "dice": dice(j), "advice": r["advice"], "evidence": r["evidence"],
                    "kappa": r["kappa"]}
            if (c, "w%d-f" % i) in by:
                jf, rf = by[(c, "w%d-f" % i)]
                cell["followed"] = dice(jf)
                cell["followed_settings"] = {k: v for k, v in jf["settings"].items()
                                             if benchmark_regions.OURS.get(k) != v}
                cell["right"] = cell["followed"] > cell["dice"] + 0.005
            else:
                cell["right"] = verdict(r["advice"]) == "ok" and cell["dice"] >= base - 0.02
            row["cells"].append(cell)
        rows.append(row)
    report = {"rows": rows, "cases": cases,
              "base_advice": {c: by[(c, "base")][1]["advice"] for c in cases},
              "machine": doc_blocks.machine_line(r1[0].get("device"))}
    with open(os.path.join(work, "results.json"), "w") as f:
        json.dump(report, f, indent=1)
    write_report(args.output, report)
    print("wrote", args.output)


def write_report(path, report):
    rows, cases = report["rows"], report["cases"]
    cells = [c for r in rows for c in r["cells"]]
    right = sum(c["right"] for c in cells)
    settings_right = sum(1 for r in rows if all(c["right"] for c in r["cells"]))
    L = ["# RegionAdvice: does following it help?", "",
         "This file is written by `%s` (about 3 minutes): do not edit it by hand. Measured on: %s. "
         "Dice depends on the machine only through rounding." % (COMMAND, report["machine"]), "",
         "The cases are the six phantoms of `Testing/Regions/benchmark_regions.py` (the tuning set; the "
         "held-out volumes of `evaluate_heldout.py` are not used here), the setting is the benchmark's "
         "(Steady State, AutomaticContrast, AutomaticAbsorption, SourceRadius 2, RegionScale Local, "
         "RegionDecay 0.5, RegionRelays 4) with one property made wrong. Each run's `LightDiffusionRegionAdvice` is read, one "
         "step of every change it names is applied (GradientContrast x4 or /4 from the kappa used, "
         "RegionDecay x4 or /4, AbsorptionCoefficient x10 or /10, Precision Double) and the filter runs again. "
         "A pair is right when following the advice raises Dice by more than 0.005, or when the advice says "
         "\"ok\" and the wrong setting's Dice is within 0.02 of the benchmark setting's. The advice reads only "
         "the solution (where the region ends, where the light flows); the truth only scores.", "",
         "With the benchmark setting the advice is: %s." % ", ".join(
             "%s %s" % (c, verdict(report["base_advice"][c])) for c in cases), "",
         "Each cell: Dice with the wrong setting -> after one step of the advice (the advice's verdict and "
         "changes); = where it said ok.", "",
         "| wrong setting | " + " | ".join(cases) + " | right |", "|---|" + "---|" * len(cases) + "---:|"]
    for r in rows:
        out = []
        for c in r["cells"]:
            changes = ", ".join(ACTION_SHORT(c["advice"]))
            if "followed" in c:
                out.append("%.3f -> %.3f%s (%s: %s)" % (c["dice"], c["followed"], "" if c["right"] else " **x**",
                                                        verdict(c["advice"]), changes))
            else:
                out.append("%.3f =%s (%s; base %.3f)" % (c["dice"], "" if c["right"] else " **x**",
                                                         verdict(c["advice"]), c["base"]))
        L.append("| %s | %s | %d/%d |" % (r["setting"], " | ".join(out), sum(c["right"] for c in r["cells"]),
                                          len(r["cells"])))
    harmless = sum(1 for c in cells if not c["right"] and c["dice"] >= c["base"] - 0.02)
    L += ["", "Following the advice (or trusting its \"ok\") is right in **%d of %d** (setting, case) pairs "
          "(%.2f; the goal is 9 in 10); %d of %d wrong settings are right in all their cases. Of the %d pairs "
          "where it is not, %d are runs whose wrong setting did no harm (Dice within 0.02 of the benchmark "
          "setting's) where the advice still named a change." % (
              right, len(cells), right / float(len(cells)), settings_right, len(rows), len(cells) - right,
              harmless), ""]
    wrong = [(r["setting"], c) for r in rows for c in r["cells"] if not c["right"]]
    if wrong:
        L += ["Where it was not right (the advice in full):", ""]
        L += ["- %s, %s: Dice %.3f%s; \"%s\"" % (s, c["case"], c["dice"],
                                               " -> %.3f" % c["followed"] if "followed" in c else "", c["advice"])
              for s, c in wrong]
        L.append("")
    with open(path, "w") as f:
        f.write("\n".join(L))


def ACTION_SHORT(advice):
    acts = ["%s %s" % (d, p) for d, p in ACTION.findall(advice or "")]
    return acts + (["Precision Double"] if "use Precision Double" in (advice or "") else [])


if __name__ == "__main__":
    main()
