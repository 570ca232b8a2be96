"""Phantoms with ground truth for the region-of-interest benchmark and tests (numpy only).

    python3 Testing/Regions/make_phantoms.py OUTPUT_DIR [--only NAME ...] [--size N]

Each phantom is a CT-like volume (tissue at +40 HU, Gaussian noise, partial-volume blur) holding
the tube the seed is in and neighbours that touch or nearly touch it. For each NAME it writes

    NAME.vti   point arrays "CT" (float32, HU) and "Label" (uint8): 0 background, 1 the seeded
               structure (the ground truth), 2 the neighbour structures (touching or not)
    phantoms.json  per phantom: seeds (world mm), a second seed in structure 2 where it is a
               tube (for the two-label runs), and what it is meant to test

Geometry: spacing 1 mm, origin 0. A tube is the set of points within radius r(t) of a polyline
(voxel centres; that is the Label), its image an occupancy clip(r - d + 0.5, 0, 1) blurred by
[1 2 1]/4 along each axis (partial volume) plus noise. Deterministic: fixed seeds per phantom.
The .vti files are VTK XML, binary (inline base64) with zlib compression, the mode this install
of VTK can read back.
"""
import argparse
import base64
import json
import os
import struct
import zlib

import numpy as np

TISSUE = 40.0


def segment_distance(p, a, b):
    """Distance of points p (..., 3) to the segment ab, and the parameter t in [0, 1]."""
    ab = b - a
    t = np.clip(((p - a) @ ab) / float(ab @ ab), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(p - closest, axis=-1), t


class Volume:
    def __init__(self, shape, rng_seed, noise):
        self.shape = shape  # (nx, ny, nz)
        z, y, x = np.meshgrid(np.arange(shape[2]), np.arange(shape[1]), np.arange(shape[0]), indexing="ij")
        self.p = np.stack([x, y, z], axis=-1).astype(np.float64)  # (nz, ny, nx, 3)
        self.value = np.full(self.p.shape[:3], TISSUE)
        self.label = np.zeros(self.p.shape[:3], np.uint8)
        self.rng = np.random.default_rng(rng_seed)
        self.noise = noise

    def tube(self, points, radii, hu, label):
        """A tube along the polyline `points` whose radius goes linearly through `radii`."""
        d_best = np.full(self.value.shape, np.inf)
        r_best = np.zeros(self.value.shape)
        for a, b, ra, rb in zip(points[:-1], points[1:], radii[:-1], radii[1:]):
            d, t = segment_distance(self.p, np.asarray(a, float), np.asarray(b, float))
            r = ra + t * (rb - ra)
            better = d - r < d_best - r_best
            d_best = np.where(better, d, d_best)
            r_best = np.where(better, r, r_best)
        self._paint(d_best, r_best, hu, label)

    def sphere(self, centre, radius, hu, label):
        d = np.linalg.norm(self.p - np.asarray(centre, float), axis=-1)
        self._paint(d, np.full(d.shape, float(radius)), hu, label)

    def _paint(self, d, r, hu, label):
        occupancy = np.clip(r - d + 0.5, 0.0, 1.0)
        self.value = self.value + occupancy * (hu - self.value)
        self.label = np.where((d <= r) & (self.label == 0), label, self.label)

    def finish(self):
        v = self.value
        for axis in range(3):
            v = 0.25 * np.roll(v, 1, axis) + 0.5 * v + 0.25 * np.roll(v, -1, axis)
        v = v + self.rng.normal(0.0, self.noise, v.shape)
        return v.astype(np.float32), self.label


def write_vti(path, arrays, shape, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)):
    """VTK XML ImageData, binary inline base64 with zlib (vtkZLibDataCompressor layout)."""
    types = {np.dtype(np.float32): "Float32", np.dtype(np.uint8): "UInt8", np.dtype(np.float64): "Float64"}
    nx, ny, nz = shape
    out = ['<?xml version="1.0"?>',
           '<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" header_type="UInt64" '
           'compressor="vtkZLibDataCompressor">',
           '  <ImageData WholeExtent="0 %d 0 %d 0 %d" Origin="%r %r %r" Spacing="%r %r %r" Direction="1 0 0 0 1 0 0 0 1">'
           % (nx - 1, ny - 1, nz - 1, *origin, *spacing),
           '    <Piece Extent="0 %d 0 %d 0 %d">' % (nx - 1, ny - 1, nz - 1),
           '      <PointData Scalars="%s">' % list(arrays)[0]]
    for name, a in arrays.items():
        raw = np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<")).tobytes()
        comp = zlib.compress(raw, 6)
        header = struct.pack("<4Q", 1, len(raw), len(raw), len(comp))
        data = base64.b64encode(header).decode() + base64.b64encode(comp).decode()
        out.append('        <DataArray type="%s" Name="%s" format="binary" RangeMin="%r" RangeMax="%r">'
                   % (types[a.dtype], name, float(a.min()), float(a.max())))
        out.append('          ' + data)
        out.append('        </DataArray>')
    out += ['      </PointData>', '      <CellData>', '      </CellData>', '    </Piece>',
            '  </ImageData>', '</VTKFile>', '']
    with open(path, "w") as f:
        f.write("\n".join(out))


def phantoms(n):
    """name -> (builder, description). n: the grid size along each axis (default 64)."""
    c = (n - 1) / 2.0
    s = n / 64.0  # lengths below are for n = 64

    def tube_vessel():
        v = Volume((n, n, n), 11, 20.0)
        v.tube([(c - 6 * s, c, 0), (c - 6 * s, c, n - 1)], [5 * s, 5 * s], -1000.0, 1)
        v.tube([(c + 3 * s, c, 0), (c + 3 * s, c, n - 1)], [3 * s, 3 * s], 250.0, 2)   # 1 voxel gap
        return v, [(c - 6 * s, c, c)], (c + 3 * s, c, c), "air tube r=5 beside a +250 HU vessel r=3, 1 voxel of tissue between"

    def touching_same():
        v = Volume((n, n, n), 12, 20.0)
        v.tube([(c - 5 * s, c, 0), (c - 5 * s, c, n - 1)], [4 * s, 4 * s], -1000.0, 1)
        v.tube([(c + 5 * s, c, 0), (c + 5 * s, c, n - 1)], [4 * s, 4 * s], -1000.0, 2)  # 2 voxel gap
        return v, [(c - 5 * s, c, c)], (c + 5 * s, c, c), "two parallel air tubes r=4 of the same contrast, 2 voxels of tissue between (blurred)"

    def branching():
        v = Volume((n, n, n), 13, 20.0)
        top, fork = (c, c, n - 1), (c, c, 30 * s)
        v.tube([top, fork], [5 * s, 4 * s], -1000.0, 1)
        v.tube([fork, (c - 16 * s, c, 0)], [3.5 * s, 3 * s], -1000.0, 1)
        v.tube([fork, (c + 16 * s, c, 0)], [3.5 * s, 3 * s], -1000.0, 1)
        v.tube([(c + 14 * s, c + 5.5 * s, 0), (c + 1 * s, c + 5.5 * s, 30 * s), (c + 1 * s, c + 5.5 * s, n - 1)],
               [2.5 * s, 2.5 * s, 2.5 * s], 250.0, 2)  # touches the trachea and the right branch
        return v, [(c, c, 50 * s)], None, "Y-shaped air tree (r 5 -> 3) with a +250 HU vessel touching the trunk and a branch"

    def low_contrast():
        v = Volume((n, n, n), 14, 20.0)
        v.tube([(c - 6 * s, c, 0), (c - 6 * s, c, n - 1)], [5 * s, 5 * s], 110.0, 1)
        v.tube([(c + 6 * s, c, 0), (c + 6 * s, c, n - 1)], [4 * s, 4 * s], 110.0, 2)  # 3 voxel gap
        return v, [(c - 6 * s, c, c)], (c + 6 * s, c, c), "low contrast: +110 HU tubes in +40 HU tissue (70 HU, noise 20), 3 voxels of tissue between"

    def tapering():
        v = Volume((n, n, n), 15, 20.0)
        v.tube([(c, c, 4 * s), (c, c, n - 5 * s)], [1.5 * s, 5 * s], 300.0, 1)
        v.sphere((c + 12 * s, c, 44 * s), 6 * s, 300.0, 2)  # blob 2 voxels from the tube's side
        return v, [(c, c, 48 * s)], None, "+300 HU vessel tapering r 5 -> 1.5 with a same-contrast blob 2 voxels off its side"

    def tree_crossing():
        v = Volume((n, n, n), 16, 20.0)
        root, f1 = (c, c, n - 1), (c, c, 40 * s)
        v.tube([root, f1], [4 * s, 3.5 * s], 300.0, 1)
        fa, fb = (c - 12 * s, c, 22 * s), (c + 12 * s, c, 22 * s)
        v.tube([f1, fa], [3 * s, 2.5 * s], 300.0, 1)
        v.tube([f1, fb], [3 * s, 2.5 * s], 300.0, 1)
        for f in (fa, fb):
            v.tube([f, (f[0] - 7 * s, c, 0)], [2.5 * s, 2 * s], 300.0, 1)
            v.tube([f, (f[0] + 7 * s, c, 0)], [2.5 * s, 2 * s], 300.0, 1)
        # a crossing vessel along y, touching the top of the left branch
        v.tube([(c - 12 * s, 0, 27.5 * s), (c - 12 * s, n - 1, 27.5 * s)], [2 * s, 2 * s], 300.0, 2)
        return v, [(c, c, 52 * s)], None, "+300 HU tree, two levels (r 4 -> 2), a vessel crossing over a branch, touching it"

    return {"tube-vessel": tube_vessel, "touching-same": touching_same, "branching": branching,
            "low-contrast": low_contrast, "tapering": tapering, "tree-crossing": tree_crossing}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output_dir")
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--size", type=int, default=64)
    args = ap.parse_args()
    os.makedirs(args.output_dir, exist_ok=True)
    info = {}
    for name, build in phantoms(args.size).items():
        if args.only and name not in args.only:
            continue
        v, seeds, second, what = build()
        ct, label = v.finish()
        write_vti(os.path.join(args.output_dir, name + ".vti"),
                  {"CT": ct.ravel(), "Label": label.ravel()}, v.shape)
        info[name] = {"file": name + ".vti", "seeds": [list(map(float, p)) for p in seeds],
                      "second_seed": list(map(float, second)) if second else None,
                      "description": what, "shape": list(v.shape),
                      "truth_points": int((label == 1).sum()), "neighbour_points": int((label == 2).sum())}
        print("%-14s %s  truth %d points, neighbours %d" % (name, what, info[name]["truth_points"],
                                                          info[name]["neighbour_points"]))
    with open(os.path.join(args.output_dir, "phantoms.json"), "w") as f:
        json.dump(info, f, indent=1)


if __name__ == "__main__":
    main()


def read_vti(path):
    """Reads back a file written by write_vti: (arrays as (nz, ny, nx) numpy arrays, shape)."""
    import re
    text = open(path).read()
    ext = [int(v) for v in re.search(r'WholeExtent="([^"]+)"', text).group(1).split()]
    shape = (ext[1] - ext[0] + 1, ext[3] - ext[2] + 1, ext[5] - ext[4] + 1)
    types = {"Float32": np.float32, "UInt8": np.uint8, "Float64": np.float64, "Int16": np.int16}
    arrays = {}
    for m in re.finditer(r'<DataArray type="(\w+)" Name="([^"]+)"[^>]*>\s*(\S+)\s*</DataArray>', text):
        kind, name, data = m.groups()
        header = struct.unpack("<4Q", base64.b64decode(data[:44]))
        raw = zlib.decompress(base64.b64decode(data[44:]))
        assert len(raw) == header[1]
        arrays[name] = np.frombuffer(raw, types[kind]).reshape(shape[2], shape[1], shape[0])
    return arrays, shape
