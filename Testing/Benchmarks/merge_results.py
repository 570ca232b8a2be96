# SPDX-License-Identifier: BSD-3-Clause
"""Merges ldBenchmark and peers.py CSV files into one CSV and the Markdown tables of the docs.

  python3 merge_results.py --ld FILE=LABEL [--ld FILE=LABEL ...] --bandwidth FILE [...]
      --peers FILE --meta FILE --primary LABEL --csv OUT.csv --bandwidth-csv OUT.csv
      --markdown OUT.md [--update-docs ROOT]
  python3 merge_results.py --from-csv RESULTS.csv --from-bandwidth-csv BANDWIDTH.csv
      --meta FILE --primary LABEL --markdown OUT.md [--update-docs ROOT]

Every --ld file is one ldBenchmark run (LABEL describes its medium and start, e.g.
"D field, phi0 = 1"); --primary names the run whose "OpenCL automatic, single" rows (the kernel
chosen by measurement; "fused" where no automatic row exists) are "our OpenCL time" in the ratios. --meta holds key<TAB>value lines (CPU,
OpenCL device, software, command) that head the tables: the facts needed to read the timings,
and nothing about when or under what load they were taken. The second form re-renders the
tables from the merged CSVs a run wrote, without measuring anything.

--update-docs ROOT replaces the generated blocks of ROOT/Testing/Benchmarks/RESULTS.md
(benchmark-machine, benchmark-summary, benchmark-full, benchmark-bandwidth) and of
ROOT/README.md (readme-performance); see doc_blocks.py. Only the standard library is used.
"""

import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import doc_blocks  # noqa: E402

ROW_FIELDS = ["size", "precision", "backend", "variant", "medium", "device",
              "iterations_per_repeat", "repeats", "ms_median", "ms_min", "ms_max",
              "voxel_updates_per_s", "state_bytes_per_voxel", "moved_bytes_per_voxel",
              "achieved_GBps", "copy_GBps", "fraction_of_copy", "notes"]
BW_FIELDS = ["size", "buffer_bytes", "method", "GBps_median", "GBps_min", "GBps_max"]
NUMERIC = ["ms_median", "ms_min", "ms_max", "voxel_updates_per_s", "state_bytes_per_voxel",
           "moved_bytes_per_voxel", "achieved_GBps", "copy_GBps", "fraction_of_copy"]


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def read_meta(path):
    meta = []
    if path:
        with open(path) as fh:
            for line in fh:
                line = line.rstrip("\n")
                if "\t" in line:
                    meta.append(tuple(line.split("\t", 1)))
    return meta


def read_measurements(args):
    """Rows from ldBenchmark's and peers.py's CSV files."""
    rows = []
    for spec in args.ld:
        path, label = spec.split("=", 1)
        with open(path, newline="") as fh:
            for r in csv.DictReader(fh):
                rows.append(dict(
                    size=int(r["size"]), precision=r["precision"], backend=r["backend"],
                    variant=r["kernel"] or "", medium=label, device=r["device"],
                    iterations_per_repeat=r["iterations"], repeats=r["repeats"],
                    ms_median=num(r["ms_per_iteration_median"]), ms_min=num(r["ms_min"]),
                    ms_max=num(r["ms_max"]), voxel_updates_per_s=num(r["voxel_updates_per_s"]),
                    state_bytes_per_voxel=num(r["state_bytes_per_voxel"]),
                    moved_bytes_per_voxel=num(r["moved_bytes_per_voxel"]),
                    achieved_GBps=num(r["achieved_GBps"]), copy_GBps=num(r["copy_GBps"]),
                    fraction_of_copy=num(r["fraction_of_copy"]), notes=""))
    peer_rows = []
    if args.peers:
        try:
            with open(args.peers, newline="") as fh:
                peer_rows = list(csv.DictReader(fh))
        except OSError as e:
            sys.stderr.write("no peers: %s\n" % e)
    for r in peer_rows:
        peer = r["peer"]
        if peer.startswith("numpy"):
            backend = "numpy"
            variant = "faces recomputed" if peer == "numpy-recompute" else "faces precomputed"
            variant += ", 1 thread"
            precision, medium = "single", "D field, phi0 = 1"
        else:
            backend = "VTK aniso3D"
            variant = "6 neighbours" if peer == "vtk6" else "26 neighbours (default)"
            variant += ", %s threads" % (r.get("threads") or "?")
            precision, medium = "double inside, float32 image", "smooth float32 image"
        rows.append(dict(
            size=int(r["size"]), precision=precision, backend=backend, variant=variant,
            medium=medium, device="host CPU",
            iterations_per_repeat=r.get("iterations_per_repeat", ""),
            repeats=r.get("repeats", ""), ms_median=num(r.get("ms_per_iteration_median")),
            ms_min=num(r.get("ms_min")), ms_max=num(r.get("ms_max")),
            voxel_updates_per_s=num(r.get("voxel_updates_per_s")),
            state_bytes_per_voxel=None, moved_bytes_per_voxel=None, achieved_GBps=None,
            copy_GBps=None, fraction_of_copy=None, notes=r.get("notes", "")))
    bw = []
    for path in args.bandwidth:
        with open(path, newline="") as fh:
            for r in csv.DictReader(fh):
                bw.append({k: r[k] for k in BW_FIELDS})
    return rows, bw


def read_merged(path, bw_path):
    """Rows and bandwidth rows from the CSV files an earlier merge wrote."""
    rows = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            r = dict(r)
            r["size"] = int(r["size"])
            for k in NUMERIC:
                r[k] = num(r.get(k))
            rows.append(r)
    bw = []
    if bw_path:
        with open(bw_path, newline="") as fh:
            bw = [dict(r) for r in csv.DictReader(fh)]
    return rows, bw


def our_kernel(rows):
    return next((k for k in ("automatic", "fused", "vector", "split")
                 if any(r["variant"] == k for r in rows)),
                "points")


def ours_by_size(rows, primary, precision="single"):
    kernel = our_kernel(rows)
    ours = {}
    for r in rows:
        if (r["medium"] == primary and r["backend"] == "OpenCL" and r["variant"] == kernel
                and r["precision"] == precision and r["ms_median"]):
            ours[r["size"]] = r
    return ours


def pick(rows, size, backend, variant_prefix):
    for r in rows:
        if (r["size"] == size and r["backend"] == backend and r["variant"].startswith(variant_prefix)
                and r["ms_median"]):
            return r["ms_median"]
    return None


def device_of(rows):
    return next((r["device"] for r in rows if r["backend"] == "OpenCL" and r["device"]), "?")


def machine_table(meta):
    lines = ["| | |", "|---|---|"]
    for k, v in meta:
        lines.append("| %s | %s |" % (k, v.replace("|", "\\|")))
    return "\n".join(lines)


def full_table(rows, primary):
    kernel = our_kernel(rows)
    ours = {s: r["ms_median"] for s, r in ours_by_size(rows, primary).items()}
    md = ["All times are per iteration: the median of the repeats, with min–max. \"t_ours/t\" "
          "is the time of our OpenCL step (%s kernel, single precision, run \"%s\") divided by "
          "the row's time: below 1, ours is faster." % (kernel, primary), "",
          "| size | precision | backend | variant | medium | ms/iter | min–max | Mvox/s | "
          "B/voxel held | moved B/voxel | GB/s | % of copy | t_ours/t |",
          "|---:|---|---|---|---|---:|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if r["ms_median"] is None:
            md.append("| %d | %s | %s | %s | %s | - | %s | | | | | | |" % (
                r["size"], r["precision"], r["backend"], r["variant"], r["medium"],
                r.get("notes", "")))
            continue
        t = ours.get(r["size"])
        md.append("| %d | %s | %s | %s | %s | %.3f | %.3f–%.3f | %.1f | %s | %s | %s | %s | %s |" % (
            r["size"], r["precision"], r["backend"], r["variant"], r["medium"], r["ms_median"],
            r["ms_min"], r["ms_max"], r["voxel_updates_per_s"] / 1e6,
            fmt(r["state_bytes_per_voxel"], ".2f"), fmt(r["moved_bytes_per_voxel"], ".0f"),
            fmt(r["achieved_GBps"], ".2f"),
            "-" if r["fraction_of_copy"] is None else "%.0f%%" % (100 * r["fraction_of_copy"]),
            fmt(t / r["ms_median"] if t else None, ".3f")))
    return "\n".join(md)


def summary_table(rows, primary):
    ours = ours_by_size(rows, primary)
    md = ["| size | ours ms | numpy ms | ours/numpy | numpy (recomputed faces) ms | ours/that | "
          "VTK 6-nb ms | ours/VTK 6-nb | VTK 26-nb ms | ours/VTK 26-nb |",
          "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for size in sorted(ours):
        t = ours[size]["ms_median"]
        cells = ["%d" % size, "%.3f" % t]
        for b, v in (("numpy", "faces precomputed"), ("numpy", "faces recomputed"),
                     ("VTK aniso3D", "6 neighbours"), ("VTK aniso3D", "26 neighbours")):
            p = pick(rows, size, b, v)
            cells += ["-", "-"] if p is None else ["%.3f" % p, "%.3f (%.1fx %s)" % (
                t / p, max(p / t, t / p), "faster" if t <= p else "slower")]
        md.append("| " + " | ".join(cells) + " |")
    return "\n".join(md)


def bandwidth_table(bw):
    if not bw:
        return "(no bandwidth measured)"
    md = ["Copy bandwidth of the OpenCL device, buffers of one fluence array (read + write "
          "counted; add: 2 reads + 1 write), GB/s: the median over ldBenchmark's runs of each "
          "run's median, and the extreme repeats.", ""]
    methods = []
    for r in bw:
        if r["method"] not in methods:
            methods.append(r["method"])
    md.append("| size | buffer MiB | " + " | ".join(methods) + " |")
    md.append("|---:|---:|" + "---:|" * len(methods))
    seen = {}
    for r in bw:
        key = (int(r["size"]), int(float(r["buffer_bytes"])))
        seen.setdefault(key, {}).setdefault(r["method"], []).append(r)
    for (size, nbytes), by in sorted(seen.items()):
        cells = ["%d" % size, "%.1f" % (nbytes / 2 ** 20)]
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
    md += ["", "Each ldBenchmark run (one per medium and size) measures the bandwidth before its "
           "solvers; the \"% of copy\" column of the full table uses that run's own best copy "
           "median."]
    return "\n".join(md)


def sig3(x):
    """Three significant digits without an exponent (1730, 213, 22.2, 0.924)."""
    if x >= 100:
        return "%.0f" % x
    return "%.3g" % x


def readme_table(rows, primary, meta):
    """The README's performance table: our step in single precision and in half storage
    against the numpy FTCS and VTK's filter, and how close it comes to the copy bandwidth."""
    ours = ours_by_size(rows, primary)
    half = ours_by_size(rows, primary, "half")
    metad = dict(meta)
    md = ["Measured on: %s; OpenCL device %s; code: %s. Per iteration, median of the repeats; "
          "fp32 with a D field (%s B/voxel on the device, half storage %s)." % (
              metad.get("CPU", "?"), metad.get("OpenCL device", "?"), metad.get("code", "?"),
              fmt(next(iter(ours.values()))["state_bytes_per_voxel"] if ours else None, ".0f"),
              fmt(next(iter(half.values()))["state_bytes_per_voxel"] if half else None, ".0f")),
          "",
          "| size | OpenCL ms | half storage ms | numpy FTCS ms | VTK aniso. diffusion (6 nb.) ms "
          "| GB/s (% of the device's copy) |",
          "|---:|---:|---:|---:|---:|---:|"]
    for size in sorted(ours):
        r = ours[size]
        t = r["ms_median"]
        h = half.get(size)
        cells = ["%d³" % size, sig3(t), sig3(h["ms_median"]) if h else "-"]
        for b, v in (("numpy", "faces precomputed"), ("VTK aniso3D", "6 neighbours")):
            p = pick(rows, size, b, v)
            cells.append("-" if p is None else "%s (%.0f× slower)" % (sig3(p), p / t))
        cells.append("-" if r["achieved_GBps"] is None else "%.1f (%s)" % (
            r["achieved_GBps"], "-" if r["fraction_of_copy"] is None
            else "%.0f %%" % (100 * r["fraction_of_copy"])))
        md.append("| " + " | ".join(cells) + " |")
    return "\n".join(md)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ld", action="append", default=[])
    ap.add_argument("--bandwidth", action="append", default=[])
    ap.add_argument("--peers", default="")
    ap.add_argument("--meta", default="")
    ap.add_argument("--primary", required=True)
    ap.add_argument("--csv", default="")
    ap.add_argument("--bandwidth-csv", default="")
    ap.add_argument("--from-csv", default="")
    ap.add_argument("--from-bandwidth-csv", default="")
    ap.add_argument("--markdown", required=True)
    ap.add_argument("--update-docs", default="", metavar="ROOT")
    args = ap.parse_args()

    meta = read_meta(args.meta)
    if args.from_csv:
        rows, bw = read_merged(args.from_csv, args.from_bandwidth_csv)
    else:
        rows, bw = read_measurements(args)
    if not any(k == "OpenCL device" for k, _ in meta):
        meta.insert(1 if meta else 0, ("OpenCL device", device_of(rows)))

    order = {"OpenCL": 0, "C++ reference": 1, "numpy": 2, "VTK aniso3D": 3}
    labels = list(dict.fromkeys([spec.split("=", 1)[1] for spec in args.ld] +
                                [r["medium"] for r in rows]))
    rows.sort(key=lambda r: (r["size"], order.get(r["backend"], 9), labels.index(r["medium"]),
                             r["precision"], r["variant"]))

    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=ROW_FIELDS, extrasaction="ignore")
            w.writeheader()
            for r in rows:
                w.writerow({k: ("" if r.get(k) is None else r.get(k, "")) for k in ROW_FIELDS})
    if args.bandwidth_csv:
        with open(args.bandwidth_csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=BW_FIELDS)
            w.writeheader()
            w.writerows(bw)

    blocks = [("benchmark-machine", machine_table(meta)),
              ("benchmark-summary", summary_table(rows, args.primary)),
              ("benchmark-full", full_table(rows, args.primary)),
              ("benchmark-bandwidth", bandwidth_table(bw))]
    readme = readme_table(rows, args.primary, meta)
    text = "\n\n".join(t for _, t in blocks) + "\n\nREADME:\n\n" + readme
    with open(args.markdown, "w") as fh:
        fh.write(text + "\n")
    sys.stdout.write(text + "\n")
    if args.update_docs:
        results = os.path.join(args.update_docs, "Testing", "Benchmarks", "RESULTS.md")
        for name, t in blocks:
            doc_blocks.replace_block(results, name, t)
        doc_blocks.replace_block(os.path.join(args.update_docs, "README.md"), "readme-performance",
                                 readme)
        sys.stderr.write("updated %s and README.md\n" % results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
