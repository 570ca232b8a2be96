# SPDX-License-Identifier: BSD-3-Clause
"""The table of the step kernel chosen by measurement against its candidates.

Reads the CSVs of `ldBenchmark --autotune` (one per PoCL thread count), prints the Markdown
table and, with --update-docs ROOT, writes it into the block "autotune" of
Testing/Benchmarks/RESULTS.md (doc_blocks.py). Only the standard library is used.

    python3 autotune_table.py build/benchmarks/autotune-1.csv build/benchmarks/autotune-2.csv \
        [--update-docs ROOT]
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import doc_blocks  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--update-docs", default="", metavar="ROOT")
    args = ap.parse_args()
    lines = ["| size | PoCL threads | choice | ms/iter | slowest ratio against | its ms/iter | "
             "choice / candidate | measurement (ms) |",
             "|---:|---:|---|---:|---|---:|---:|---:|"]
    worst = 0.0
    for path in args.csv:
        with open(path, newline="") as fh:
            for r in csv.DictReader(fh):
                ratio = float(r["ratio"])
                worst = max(worst, ratio)
                lines.append("| %s | %s | %s | %.3f | %s | %.3f | %.3f | %.0f |" % (
                    r["size"], r["threads"], r["choice"], float(r["choice_ms"]), r["best"],
                    float(r["best_ms"]), ratio, float(r["measurement_ms"])))
    lines.append("")
    lines.append("Largest ratio: %.3f (at most 1.10 is the goal: the choice within 10 %% of the "
                 "best candidate)." % worst)
    text = "\n".join(lines)
    print(text)
    if args.update_docs:
        doc_blocks.replace_block(os.path.join(args.update_docs, "Testing", "Benchmarks",
                                              "RESULTS.md"), "autotune", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
