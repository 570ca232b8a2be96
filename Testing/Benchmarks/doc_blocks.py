# SPDX-License-Identifier: BSD-3-Clause
"""Generated blocks in the Markdown documentation, shared by the benchmark generators.

A block is the text between two HTML comments (Markdown hides them):

    <!-- begin generated: NAME -->
    ...
    <!-- end generated: NAME -->

replace_block(path, name, text) replaces what lies between them and leaves the rest of the
file, hand-written prose included, as it is. Only the standard library is used, so that
python3 and pvpython scripts can both import it.
"""
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _markers(name):
    return "<!-- begin generated: %s -->" % name, "<!-- end generated: %s -->" % name


def replace_block(path, name, text):
    """Replaces block NAME of the file at path with text; raises if the markers are missing."""
    begin, end = _markers(name)
    with open(path, encoding="utf-8") as f:
        doc = f.read()
    a = doc.find(begin)
    b = doc.find(end)
    if a < 0 or b < a:
        raise SystemExit("%s: no block '%s' (expected the lines %s and %s)" % (path, name, begin, end))
    doc = doc[:a + len(begin)] + "\n" + text.strip("\n") + "\n" + doc[b:]
    with open(path, "w", encoding="utf-8") as f:
        f.write(doc)


def block(name, text):
    """text wrapped in block NAME's markers, for a file that a generator writes whole."""
    begin, end = _markers(name)
    return "%s\n%s\n%s" % (begin, text.strip("\n"), end)


def cpu_model():
    """The CPU model from /proc/cpuinfo and the number of logical CPUs."""
    model = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            model = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return "%s, %d logical CPUs" % (model, os.cpu_count() or 0)


def cpu_flags():
    """The widest x86 vector extension the CPU reports (AVX-512, AVX2, ...), or ''."""
    try:
        with open("/proc/cpuinfo") as f:
            flags = next(l.split(":", 1)[1].split() for l in f if l.startswith("flags"))
    except (OSError, StopIteration):
        return ""
    for flag, name in (("avx512f", "AVX-512"), ("avx2", "AVX2"), ("avx", "AVX"), ("sse4_2", "SSE4.2")):
        if flag in flags:
            return name
    return ""


def code_commit():
    """The commit of this checkout, marked when Filters/ or Kernels/ differ from it."""
    try:
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "diff", "--quiet", "HEAD", "--", "Filters", "Kernels"]).returncode
    except (OSError, subprocess.CalledProcessError):
        return "unknown commit"
    return commit + (" + uncommitted changes in Filters/ or Kernels/" if dirty else "")


def machine_line(device):
    """One line naming what the timings depend on: the CPU, the OpenCL device and the code."""
    simd = cpu_flags()
    return "CPU: %s%s; OpenCL device: %s; code: commit %s" % (
        cpu_model(), ", " + simd if simd else "", device or "?", code_commit())
