"""Crop the trachea and main bronchi out of pyradiomics' lung2_image.nrrd.

Run with ParaView's Python (it needs VTK and numpy):

    pvpython Data/make_lung_crop.py <lung2_image.nrrd> Data/lung-airway.vti [--downsample 2]
                                    [--preview DIR]

Normally called by Data/make_lung_crop.sh, which fetches the NRRD from the
pyradiomics 3.0.1 source distribution on PyPI.

The source volume is int16 HU, 512 x 512 x 61, spacing 0.627 x 0.627 x 5 mm,
NRRD space left-posterior-superior (LPS) with origin (-170.5, -324.5, -360) mm.
Slice index k grows towards the head (k = 60 is the top slice, at the cricoid).

The crop box below was chosen by inspecting the data; the script re-derives
the airway (trachea, carina, main bronchi) from the HU values, prints the
numbers and checks that the airway lies inside the box with a margin.

The output keeps the scanner (LPS, mm) world coordinates: origin = NRRD origin
+ first cropped index * spacing, extent starting at 0.
"""
import argparse
import os
import sys

import numpy as np
from vtkmodules.vtkIOImage import vtkNrrdReader, vtkPNGWriter
from vtkmodules.vtkImagingCore import vtkExtractVOI, vtkImageChangeInformation
from vtkmodules.vtkIOXML import vtkXMLImageDataWriter, vtkXMLImageDataReader
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.util.numpy_support import vtk_to_numpy, numpy_to_vtk

# Crop box in original voxel indices (inclusive): i (x, R->L), j (y, A->P), k (z, I->S).
BOX = dict(i=(175, 350), j=(190, 350), k=(26, 60))
AIR_HU = -900          # air threshold for the airway lumen
EXPECTED_DIMS = (512, 512, 61)


# ----------------------------------------------------------------- 2-D helpers
def dilate(m):
    o = m.copy()
    o[1:] |= m[:-1]
    o[:-1] |= m[1:]
    o[:, 1:] |= m[:, :-1]
    o[:, :-1] |= m[:, 1:]
    return o


def grow(seed, mask):
    """4-connected region of `mask` reachable from `seed`."""
    r = seed & mask
    while True:
        n = dilate(r) & mask
        if np.array_equal(n, r):
            return r
        r = n


def components(mask, touching):
    """Connected components of `mask` that contain a pixel of `touching`."""
    out, seen = [], np.zeros_like(mask)
    for idx in np.argwhere(touching & mask):
        if seen[tuple(idx)]:
            continue
        s = np.zeros_like(mask)
        s[tuple(idx)] = True
        r = grow(s, mask)
        seen |= r
        out.append(r)
    return out


def inner_air(sl):
    """Air pixels of an axial slice that are not connected to the image border."""
    air = sl < AIR_HU
    border = np.zeros_like(air)
    border[0, :] = border[-1, :] = border[:, 0] = border[:, -1] = True
    return air & ~grow(border, air)


def centroid(m):
    jj, ii = np.nonzero(m)
    return ii.mean(), jj.mean()


# ------------------------------------------------------------ airway tracking
def track_airway(a, org, sp):
    """a: HU array [k, j, i].  Returns a dict with the per-slice airway masks."""
    nk = a.shape[0]
    world = lambda i, j, k: (org[0] + i * sp[0], org[1] + j * sp[1], org[2] + k * sp[2])
    print("== Trachea: air region (HU < %d) per axial slice, from the top ==" % AIR_HU)
    print("   k   z(mm)  area(px) centroid(i,j)   world x,y (mm)   HU@centroid  min HU")
    # top slice: the inner-air component closest to the image centre (x) in a central window
    k = nk - 1
    win = np.zeros(a.shape[1:], bool)
    win[150:350, 200:312] = True
    cand = [c for c in components(inner_air(a[k]), win) if c.sum() >= 20]
    if not cand:
        sys.exit("no air column found near the image centre in the top slice")
    trach = min(cand, key=lambda c: abs(centroid(c)[0] - a.shape[2] / 2))
    airway = {}          # k -> list of component masks
    prev = [trach]
    carina_k = None
    while k >= 0:
        ia = inner_air(a[k])
        reach = np.zeros_like(ia)
        for p in prev:
            reach |= p
        for _ in range(6):               # allow ~4 mm of lateral shift between 5 mm slices
            reach = dilate(reach)
        comps = [c for c in components(ia, reach) if 50 <= c.sum() < 3000]
        if not comps:
            break
        comps.sort(key=lambda c: centroid(c)[0])
        airway[k] = comps
        if len(comps) == 1:
            ci, cj = centroid(comps[0])
            x, y, z = world(ci, cj, k)
            print("  %2d %7.1f %8d  (%6.1f,%6.1f)  (%6.1f,%7.1f)   %6d   %6d"
                  % (k, z, comps[0].sum(), ci, cj, x, y,
                     a[k, int(round(cj)), int(round(ci))], a[k][comps[0]].min()))
        else:
            carina_k = k + 1
            break
        prev = comps
        k -= 1
    if carina_k is None:
        sys.exit("the trachea never splits: carina not found")

    # follow each main bronchus from the carina until it divides (lobar bronchi)
    print("== Main bronchi below the carina (i grows towards the patient's LEFT) ==")
    bronchi = {}
    first = airway[carina_k - 1]
    big = sorted([c for c in first if c.sum() >= 50], key=lambda c: centroid(c)[0])
    for name, start in (("right", big[0]), ("left", big[-1])):
        rows, prev_c, kk = [], start, carina_k - 1
        while kk >= 0:
            ia = inner_air(a[kk])
            reach = prev_c
            for _ in range(6):
                reach = dilate(reach)
            comps = [c for c in components(ia, reach) if c.sum() >= 20]
            # exclude pixels belonging to the other bronchus' seed region on the first slice
            if kk == carina_k - 1:
                comps = [start]
            if len(comps) != 1:
                print("  %-5s main bronchus divides at k=%d (z=%.1f): %d branches, areas %s"
                      % (name, kk, world(0, 0, kk)[2], len(comps), [int(c.sum()) for c in comps]))
                break
            ci, cj = centroid(comps[0])
            x, y, z = world(ci, cj, kk)
            print("  %-5s k=%2d z=%7.1f area=%4d centroid(i,j)=(%6.1f,%6.1f) world=(%6.1f,%7.1f)"
                  " HU@centroid=%d" % (name, kk, z, comps[0].sum(), ci, cj, x, y,
                                       a[kk, int(round(cj)), int(round(ci))]))
            rows.append((kk, comps[0]))
            prev_c, kk = comps[0], kk - 1
        bronchi[name] = rows
    return dict(airway=airway, carina_k=carina_k, bronchi=bronchi, world=world)


# ------------------------------------------------------------------- preview
def save_png(arr, fn, lo=-1000.0, hi=400.0):
    """2-D HU array (row 0 = top of the picture) -> grey PNG, window lo..hi."""
    g = np.clip((arr.astype(float) - lo) / (hi - lo) * 255.0, 0, 255).astype(np.uint8)
    g = np.ascontiguousarray(g[::-1])           # VTK's row 0 is the bottom row
    im = vtkImageData()
    im.SetDimensions(g.shape[1], g.shape[0], 1)
    im.GetPointData().SetScalars(numpy_to_vtk(g.reshape(-1), deep=1))
    w = vtkPNGWriter()
    w.SetFileName(fn)
    w.SetInputData(im)
    w.Write()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("nrrd")
    ap.add_argument("vti")
    ap.add_argument("--downsample", type=int, default=1, choices=(1, 2),
                    help="in-plane sample rate (default 1: full 0.627 mm resolution)")
    ap.add_argument("--preview", metavar="DIR",
                    help="write lung-axial.png / lung-coronal.png of the crop to DIR")
    args = ap.parse_args()

    # vtkNrrdReader refuses partial-extent requests: read the whole volume, then crop.
    rd = vtkNrrdReader()
    rd.SetFileName(args.nrrd)
    rd.Update()
    img = rd.GetOutput()
    dims, sp, org = img.GetDimensions(), img.GetSpacing(), img.GetOrigin()
    print("source: dims %s spacing (%.7g, %.7g, %.7g) origin (%.6g, %.6g, %.6g)"
          % ((dims,) + tuple(sp) + tuple(org)))
    if tuple(dims) != EXPECTED_DIMS:
        sys.exit("unexpected dimensions %s (wanted %s)" % (dims, EXPECTED_DIMS))
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(dims[2], dims[1], dims[0])

    t = track_airway(a, org, sp)
    world, ck = t["world"], t["carina_k"]
    # carina: between the last single-lumen slice (ck) and the first split slice (ck-1)
    ci, cj = centroid(t["airway"][ck][0])
    cx, cy, _ = world(ci, cj, ck)
    print("carina: between k=%d and k=%d, at about world (%.1f, %.1f, %.1f) mm"
          % (ck, ck - 1, cx, cy, world(0, 0, ck - 0.5)[2]))

    # check the box: all trachea + main-bronchus pixels inside, with an in-plane margin
    ks = [k for k in t["airway"]] + [k for rows in t["bronchi"].values() for k, _ in rows]
    mask_i, mask_j = [], []
    for k, comps in t["airway"].items():
        for c in comps:
            jj, ii = np.nonzero(c)
            mask_i += [ii.min(), ii.max()]
            mask_j += [jj.min(), jj.max()]
    for rows in t["bronchi"].values():
        for k, c in rows:
            jj, ii = np.nonzero(c)
            mask_i += [ii.min(), ii.max()]
            mask_j += [jj.min(), jj.max()]
    ext = dict(i=(min(mask_i), max(mask_i)), j=(min(mask_j), max(mask_j)), k=(min(ks), max(ks)))
    print("airway (trachea + main bronchi) index bounds: i %s j %s k %s" % (ext["i"], ext["j"], ext["k"]))
    print("crop box (inclusive):                         i %s j %s k %s" % (BOX["i"], BOX["j"], BOX["k"]))
    for ax, m in (("i", 20), ("j", 20), ("k", 0)):   # every slice with airway is kept
        if not (BOX[ax][0] + m <= ext[ax][0] and ext[ax][1] <= BOX[ax][1] - m):
            sys.exit("crop box %s=%s does not hold the airway %s with a %d-voxel margin"
                     % (ax, BOX[ax], ext[ax], m))
    for name, rows in t["bronchi"].items():
        print("%s main bronchus: k=%d..%d, inside the crop: %s"
              % (name, rows[-1][0], rows[0][0],
                 all(BOX["k"][0] <= k <= BOX["k"][1] for k, _ in rows)))

    # seed: centre of the air region one slice below the top face
    ks_ = dims[2] - 2
    si, sj = centroid(t["airway"][ks_][0])
    seed = world(si, sj, ks_)
    print("seed (top of trachea): voxel (%.1f, %.1f, %d) in the source, world (%.1f, %.1f, %.1f) mm,"
          " HU there %d" % (si, sj, ks_, seed[0], seed[1], seed[2],
                            a[ks_, int(round(sj)), int(round(si))]))

    # ------------------------------------------------------------ crop + write
    r = args.downsample
    voi = vtkExtractVOI()
    voi.SetInputConnection(rd.GetOutputPort())
    voi.SetVOI(BOX["i"][0], BOX["i"][1], BOX["j"][0], BOX["j"][1], BOX["k"][0], BOX["k"][1])
    voi.SetSampleRate(r, r, 1)
    voi.Update()
    cropped = voi.GetOutput()
    e = cropped.GetExtent()
    new_org = tuple(o + lo * s for o, lo, s in zip(cropped.GetOrigin(), e[0::2], cropped.GetSpacing()))
    ci_ = vtkImageChangeInformation()
    ci_.SetInputData(cropped)
    ci_.SetOutputExtentStart(0, 0, 0)
    ci_.SetOutputOrigin(new_org)
    ci_.Update()
    out = vtkImageData()
    out.DeepCopy(ci_.GetOutput())
    sc = out.GetPointData().GetScalars()
    sc.SetName("CT")
    assert sc.GetDataTypeAsString() == "short", sc.GetDataTypeAsString()

    w = vtkXMLImageDataWriter()
    w.SetFileName(args.vti)
    w.SetInputData(out)
    w.SetDataModeToBinary()
    w.SetCompressorTypeToZLib()
    if not w.Write():
        sys.exit("writing %s failed" % args.vti)

    # ------------------------------------------------------------- read back
    rb = vtkXMLImageDataReader()
    rb.SetFileName(args.vti)
    rb.Update()
    o = rb.GetOutput()
    arr = o.GetPointData().GetArray("CT")
    print("written %s (%d bytes): dims %s spacing (%.7g, %.7g, %.7g) origin (%.4f, %.4f, %.4f)"
          % ((args.vti, os.path.getsize(args.vti), o.GetDimensions()) + o.GetSpacing() + o.GetOrigin()))
    print("  array CT: %s, %d components, range %s, scalars=%s"
          % (arr.GetDataTypeAsString(), arr.GetNumberOfComponents(), arr.GetRange(),
             o.GetPointData().GetScalars().GetName()))
    b = vtk_to_numpy(arr).reshape(o.GetDimensions()[::-1])
    src = a[BOX["k"][0]:BOX["k"][1] + 1, BOX["j"][0]:BOX["j"][1] + 1:r, BOX["i"][0]:BOX["i"][1] + 1:r]
    assert np.array_equal(b, src), "read-back differs from the source crop"
    sv = [(s - oo) / d for s, oo, d in zip(seed, o.GetOrigin(), o.GetSpacing())]
    print("  seed in the crop: continuous index (%.2f, %.2f, %.2f), HU at nearest voxel %d"
          % (sv[0], sv[1], sv[2], b[int(round(sv[2])), int(round(sv[1])), int(round(sv[0]))]))

    if args.preview:
        # axial slice just below the carina; coronal plane through the carina; and a curved
        # coronal reformat that follows the trachea's centroid (the trachea runs posteriorly
        # as it descends, so no single coronal plane holds all of it).  Superior at the top.
        up, zf = 2 * r, int(round(o.GetSpacing()[2] / o.GetSpacing()[0])) * 2 * r
        big = lambda m, fy, fx: np.repeat(np.repeat(m, fy, 0), fx, 1)
        ka = ck - 1 - BOX["k"][0]
        save_png(big(b[ka], up, up), os.path.join(args.preview, "lung-axial.png"))
        jc = int(round((cy - o.GetOrigin()[1]) / o.GetSpacing()[1]))
        save_png(big(b[::-1, jc, :], zf, up), os.path.join(args.preview, "lung-coronal.png"))
        rows = []
        for kk in range(b.shape[0]):
            k_src = kk + BOX["k"][0]
            jj = centroid(t["airway"][k_src][0])[1] if k_src in t["airway"] and k_src >= ck else cj
            rows.append(b[kk, int(round((jj - BOX["j"][0]) / r)), :])
        save_png(big(np.array(rows)[::-1], zf, up), os.path.join(args.preview, "lung-coronal-curved.png"))
        print("  previews in %s: lung-axial.png (k=%d), lung-coronal.png (j=%d),"
              " lung-coronal-curved.png (j follows the trachea centroid)"
              % (args.preview, ck - 1, BOX["j"][0] + jc * r))

if __name__ == "__main__":
    main()
