# SPDX-License-Identifier: BSD-3-Clause
"""Merges ldBenchmark and peers.py CSV files into one CSV and one Markdown report.

  python3 merge_results.py --ld FILE=LABEL [--ld FILE=LABEL ...] --bandwidth FILE [...]
      --peers FILE --meta FILE --primary LABEL --csv OUT.csv --markdown OUT.md

Every --ld file is one ldBenchmark run (LABEL describes its medium and start, e.g.
"D field, phi0 = 1"); --primary names the run whose "OpenCL fused, single" rows (the default kernel on CPUs;
"vector", "split" or "points" for runs made before it existed) are "our OpenCL time" in the ratios. --meta holds key<TAB>value lines (machine, command, load averages) that head
the Markdown. Only the standard library is used.
"""

import argparse
import csv
import sys


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def short_device(d):
    return (d or "").replace("Portable Computing Language", "PoCL").replace(
        "Intel(R) Xeon(R) Processor", "Xeon")


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ld", action="append", default=[])
    ap.add_argument("--bandwidth", action="append", default=[])
    ap.add_argument("--peers", default="")
    ap.add_argument("--meta", default="")
    ap.add_argument("--primary", required=True)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--markdown", required=True)
    args = ap.parse_args()

    meta = []
    if args.meta:
        with open(args.meta) as fh:
            for line in fh:
                line = line.rstrip("\n")
                if "\t" in line:
                    meta.append(tuple(line.split("\t", 1)))
    metad = dict(meta)

    rows = []
    for spec in args.ld:
        path, label = spec.split("=", 1)
        with open(path, newline="") as fh:
            for r in csv.DictReader(fh):
                backend = r["backend"]
                variant = r["kernel"] or ""
                rows.append(dict(
                    size=int(r["size"]), precision=r["precision"], backend=backend,
                    variant=variant, medium=label, device=short_device(r["device"]),
                    iterations_per_repeat=r["iterations"], repeats=r["repeats"],
                    ms_median=num(r["ms_per_iteration_median"]), ms_min=num(r["ms_min"]),
                    ms_max=num(r["ms_max"]), voxel_updates_per_s=num(r["voxel_updates_per_s"]),
                    state_bytes_per_voxel=num(r["state_bytes_per_voxel"]),
                    moved_bytes_per_voxel=num(r["moved_bytes_per_voxel"]),
                    achieved_GBps=num(r["achieved_GBps"]), copy_GBps=num(r["copy_GBps"]),
                    fraction_of_copy=num(r["fraction_of_copy"]),
                    load_at_start=metad.get("load average (1, 5, 15 min) before: " + label, "")))
    peer_rows = []
    if args.peers:
        try:
            with open(args.peers, newline="") as fh:
                peer_rows = list(csv.DictReader(fh))
        except OSError as e:
            sys.stderr.write("no peers: %s\n" % e)
    if peer_rows:
        for r in peer_rows:
            peer = r["peer"]
            if peer.startswith("numpy"):
                backend, variant = "numpy", (
                    "faces recomputed" if peer == "numpy-recompute" else "faces precomputed")
                precision = "single"
                device = "host CPU, 1 thread"
                medium = "D field, phi0 = 1"
            else:
                backend = "VTK aniso3D"
                variant = "6 neighbours" if peer == "vtk6" else "26 neighbours (default)"
                precision = "double inside, float32 image"
                device = "host CPU, %s threads" % (r.get("threads") or "?")
                medium = "smooth float32 image"
            rows.append(dict(
                size=int(r["size"]), precision=precision, backend=backend, variant=variant,
                medium=medium, device=device,
                iterations_per_repeat=r.get("iterations_per_repeat", ""),
                repeats=r.get("repeats", ""), ms_median=num(r.get("ms_per_iteration_median")),
                ms_min=num(r.get("ms_min")), ms_max=num(r.get("ms_max")),
                voxel_updates_per_s=num(r.get("voxel_updates_per_s")),
                state_bytes_per_voxel=None, moved_bytes_per_voxel=None, achieved_GBps=None,
                copy_GBps=None, fraction_of_copy=None, notes=r.get("notes", ""),
                load_at_start=metad.get("load average (1, 5, 15 min) before: peers", "")))

    # Our OpenCL time per size: the primary run, single precision, the default kernel (fused;
    # vector, split or points in runs made before they existed).
    ours = {}
    kernel = next((k for k in ("fused", "vector", "split") if any(r["variant"] == k for r in rows)),
                  "points")
    for r in rows:
        if (r["medium"] == args.primary and r["backend"] == "OpenCL" and r["variant"] == kernel
                and r["precision"] == "single" and r["ms_median"]):
            ours[r["size"]] = r["ms_median"]
    for r in rows:
        t = ours.get(r["size"])
        r["opencl_time_ratio"] = t / r["ms_median"] if t and r["ms_median"] else None

    order = {"OpenCL": 0, "C++ reference": 1, "numpy": 2, "VTK aniso3D": 3}
    labels = [spec.split("=", 1)[1] for spec in args.ld]
    rows.sort(key=lambda r: (r["size"], order.get(r["backend"], 9),
                             labels.index(r["medium"]) if r["medium"] in labels else 99,
                             r["precision"], r["variant"]))

    fields = ["size", "precision", "backend", "variant", "medium", "device",
              "iterations_per_repeat", "repeats", "ms_median", "ms_min", "ms_max",
              "voxel_updates_per_s", "state_bytes_per_voxel", "moved_bytes_per_voxel",
              "achieved_GBps", "copy_GBps", "fraction_of_copy", "opencl_time_ratio",
              "load_at_start", "notes"]
    with open(args.csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k, "")) for k in fields})

    md = []
    if meta:
        md.append("| | |")
        md.append("|---|---|")
        for k, v in meta:
            md.append("| %s | %s |" % (k, v.replace("|", "\\|")))
        md.append("")
    md.append("All times are per iteration: the median of the repeats, with min–max. "
              "\"t_OpenCL/t\" is the time of our OpenCL step (%s kernel, single precision, "
              "run \"%s\") divided by the row's time: below 1, ours is faster."
              % (kernel, args.primary))
    md.append("")
    md.append("| size | precision | backend | variant | medium | device | ms/iter | min–max | "
              "Mvox/s | B/voxel held | moved B/voxel | GB/s | % of copy | t_OpenCL/t |")
    md.append("|---:|---|---|---|---|---|---:|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        if r["ms_median"] is None:
            md.append("| %d | %s | %s | %s | %s | %s | - | %s | | | | | | |" % (
                r["size"], r["precision"], r["backend"], r["variant"], r["medium"], r["device"],
                r.get("notes", "")))
            continue
        md.append("| %d | %s | %s | %s | %s | %s | %.3f | %.3f–%.3f | %.1f | %s | %s | %s | %s | %s |"
                  % (r["size"], r["precision"], r["backend"], r["variant"], r["medium"],
                     r["device"], r["ms_median"], r["ms_min"], r["ms_max"],
                     r["voxel_updates_per_s"] / 1e6, fmt(r["state_bytes_per_voxel"], ".2f"),
                     fmt(r["moved_bytes_per_voxel"], ".0f"), fmt(r["achieved_GBps"], ".2f"),
                     "-" if r["fraction_of_copy"] is None else "%.0f%%" % (
                         100 * r["fraction_of_copy"]),
                     fmt(r["opencl_time_ratio"], ".3f")))
    md.append("")

    # Summary: our time against the peers, per size.
    def pick(size, backend, variant, medium=None):
        for r in rows:
            if (r["size"] == size and r["backend"] == backend and r["variant"] == variant
                    and (medium is None or r["medium"] == medium) and r["ms_median"]):
                return r["ms_median"]
        return None

    md.append("| size | OpenCL ms | numpy ms | OpenCL/numpy | numpy (recomputed faces) ms | "
              "OpenCL/that | VTK 6-nb ms | OpenCL/VTK 6-nb | VTK 26-nb ms | OpenCL/VTK 26-nb |")
    md.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for size in sorted(ours):
        t = ours[size]
        cells = ["%d" % size, "%.3f" % t]
        for b, v in (("numpy", "faces precomputed"), ("numpy", "faces recomputed"),
                     ("VTK aniso3D", "6 neighbours"), ("VTK aniso3D", "26 neighbours (default)")):
            p = pick(size, b, v)
            cells += ["-", "-"] if p is None else ["%.3f" % p, "%.3f (%.2fx %s)" % (
                t / p, max(p / t, t / p), "faster" if t <= p else "slower")]
        md.append("| " + " | ".join(cells) + " |")
    md.append("")

    bw = []
    for path in args.bandwidth:
        with open(path, newline="") as fh:
            bw.extend(csv.DictReader(fh))
    if bw:
        md.append("Copy bandwidth of the OpenCL device, buffers of one fluence array "
                  "(read + write counted; add: 2 reads + 1 write), GB/s median (min–max):")
        md.append("")
        methods = []
        for r in bw:
            if r["method"] not in methods:
                methods.append(r["method"])
        md.append("| size | buffer MiB | runs | " + " | ".join(methods) + " |")
        md.append("|---:|---:|---:|" + "---:|" * len(methods))
        seen = {}
        for r in bw:
            key = (int(r["size"]), int(r["buffer_bytes"]))
            seen.setdefault(key, {}).setdefault(r["method"], []).append(r)
        for (size, nbytes), by in sorted(seen.items()):
            runs = max(len(v) for v in by.values())
            cells = ["%d" % size, "%.1f" % (nbytes / 2 ** 20), "%d" % runs]
            for m in methods:
                rs = by.get(m, [])
                if not rs:
                    cells.append("-")
                    continue
                meds = sorted(float(x["GBps_median"]) for x in rs)
                k = len(meds) // 2
                med = meds[k] if len(meds) % 2 else 0.5 * (meds[k - 1] + meds[k])
                cells.append("%.1f (%.1f–%.1f)" % (med, min(float(x["GBps_min"]) for x in rs),
                                                  max(float(x["GBps_max"]) for x in rs)))
            md.append("| " + " | ".join(cells) + " |")
        md.append("")
        md.append("Each ldBenchmark run (one per medium and size) measures the bandwidth before "
                  "its solvers; shown: the median of the runs' medians and the extreme repeats. "
                  "The \"% of copy\" column uses that run's own best copy median.")
        md.append("")

    text = "\n".join(md)
    with open(args.markdown, "w") as fh:
        fh.write(text + "\n")
    sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
