"""The held-out cases of Testing/Regions/evaluate_heldout.py: volumes, reference masks, seeds,
geodesic distances and a picture of each (run in the evaluation's venv: numpy, scipy,
SimpleITK, scikit-image).

    BUILD/heldout-venv/bin/python Testing/Regions/heldout_cases.py DATA_DIR WORK_DIR

DATA_DIR holds pyradiomics-3.0.1/data/*.nrrd and nilearn/datasets/data/mni_icbm152_*.nii.gz
(evaluate_heldout.py fetches them). For each case it writes into WORK_DIR: NAME.vti (point
array "CT", the volume as float32, origin 0, the case's spacing), NAME-ct.npy, NAME-truth.npy,
NAME-geo.npy (geodesic distance from the seed inside the reference, in mm), NAME.png (the
montage) and cases.json (seed, spacing, the reference's recipe, the peers' windows).

Nothing here was looked at while the method was designed or tuned; the tuning cases are those
of make_phantoms.py and Data/lung-airway.vti (lung2 of pyradiomics, never used here).
"""
import json
import os
import sys

import numpy as np
import scipy.ndimage as nd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import make_phantoms  # noqa: E402


# ---------------------------------------------------------------- real volumes
def read(path):
    """(array z, y, x as float32, spacing x, y, z) of a NRRD or NIfTI file."""
    import SimpleITK as sitk
    im = sitk.ReadImage(path)
    return sitk.GetArrayFromImage(im).astype(np.float32), tuple(float(v) for v in im.GetSpacing())


def component(mask, seed_zyx):
    """The 6-connected component of mask that holds the seed voxel."""
    lab, _ = nd.label(mask)
    if lab[seed_zyx] == 0:
        raise SystemExit("the seed voxel %r is not in the reference mask" % (seed_zyx,))
    return lab == lab[seed_zyx]


def deepest(mask):
    """The voxel of mask farthest from its boundary (a seed well inside a labelled lesion)."""
    d = nd.distance_transform_edt(mask)
    return tuple(int(v) for v in np.unravel_index(np.argmax(d), d.shape))


def lung_airway(data):
    """pyradiomics lung1 (another patient than the bundled crop, which is lung2)."""
    ct, sp = read(os.path.join(data, "pyradiomics-3.0.1", "data", "lung1_image.nrrd"))
    box = (slice(11, 48), slice(260, 402), slice(180, 346))
    seed_full = (41, 290, 259)  # trachea below the larynx, centre of the air column
    full = component(ct < -900, seed_full)[box]
    ct = ct[box]
    # 2 x 2 in-plane averaging (1.14 mm pixels, 5 mm slices); the reference is the full
    # resolution mask where it covers at least 2 of the 4 pixels.
    ny, nx = ct.shape[1] // 2 * 2, ct.shape[2] // 2 * 2
    down = lambda a: a[:, :ny, :nx].reshape(a.shape[0], ny // 2, 2, nx // 2, 2).mean(axis=(2, 4))
    img, truth = down(ct), down(full.astype(np.float32)) >= 0.5
    seed = (seed_full[0] - 11, (seed_full[1] - 260) // 2, (seed_full[2] - 180) // 2)
    truth = component(truth, seed)
    return img, truth, seed, (sp[0] * 2, sp[1] * 2, sp[2]), (
        "CT, pyradiomics `lung1_image.nrrd` (not the bundled lung2): trachea, carina and main bronchi, "
        "crop k 11-47, j 260-401, i 180-345, 2x2 in-plane mean", "CT < -900 HU at full resolution, "
        "6-connected to the trachea seed, then kept where it covers at least 2 of the 4 pixels of a 2x2 "
        "block, and the seed's 6-connected component of that")


def labelled(data, stem, box, what):
    """pyradiomics' STEM_image.nrrd cropped to box, with label 1 of STEM_label.nrrd as shipped (a
    delineation by its authors) as the reference; the seed at the label's deepest voxel."""
    folder = os.path.join(data, "pyradiomics-3.0.1", "data")
    img, sp = read(os.path.join(folder, stem + "_image.nrrd"))
    lab, _ = read(os.path.join(folder, stem + "_label.nrrd"))
    truth = lab[box] == 1
    seed = deepest(truth)
    return img[box], component(truth, seed), seed, sp, (what, "pyradiomics' `%s_label.nrrd` label 1 as shipped, "
                                                          "its 6-connected component of the seed; seed at the "
                                                          "label's deepest voxel" % stem)


def lung_tumour(data):
    return labelled(data, "lung1", (slice(28, 39), slice(322, 398), slice(182, 254)),
                    "CT, pyradiomics `lung1_image.nrrd`: a lung tumour, crop k 28-38, j 322-397, i 182-253")


def brain_tumour(data):
    return labelled(data, "brain1", (slice(6, 23), slice(66, 172), slice(144, 228)),
                    "MR (brain, 6.5 mm slices), pyradiomics `brain1_image.nrrd`: a tumour, crop k 6-22, "
                    "j 66-171, i 144-227")


def breast_lesion(data):
    return labelled(data, "breast1", (slice(None), slice(None), slice(None)),
                    "MR (breast), pyradiomics `breast1_image.nrrd`, whole volume")


def mni_ventricle(data):
    t1, sp = read(os.path.join(data, "nilearn", "datasets", "data",
                               "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"))
    box = (slice(62, 109), slice(70, 171), slice(56, 106))
    seed_full = (94, 122, 90)
    truth = component(t1 < 100, seed_full)[box]
    seed = (seed_full[0] - 62, seed_full[1] - 70, seed_full[2] - 56)
    return t1[box], truth, seed, sp, (
        "MR T1 template (nilearn's packaged MNI152 2009a, 1 mm): one lateral ventricle, crop k 62-108, "
        "j 70-170, i 56-105", "T1 < 100 (CSF ~60-80, grey matter 167), 6-connected to the seed in the "
        "body of the ventricle: one lateral ventricle (5751 points at < 90, 7790 at < 110, the whole "
        "brain's CSF at < 120)")


# ---------------------------------------------------------------- new phantoms
def tree(v, root, direction, length, radius, levels, hu, label, taper=0.7, spread=0.55):
    """A binary tree: a tube of `length` from root along direction, tapering to taper * radius,
    then two children turned by +-spread rad about the x axis, or y on odd levels."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    end = np.asarray(root, float) + length * d
    v.tube([tuple(root), tuple(end)], [radius, radius * taper], hu, label)
    if levels <= 1:
        return
    axis = 0 if levels % 2 == 0 else 1
    for sign in (-1.0, 1.0):
        c, s = np.cos(sign * spread), np.sin(sign * spread)
        if axis == 0:
            nd_ = np.array([d[0], c * d[1] - s * d[2], s * d[1] + c * d[2]])
        else:
            nd_ = np.array([c * d[0] + s * d[2], d[1], -s * d[0] + c * d[2]])
        tree(v, end, nd_, 0.8 * length, radius * taper, levels - 1, hu, label, taper, spread)


def phantom_long_tree(_):
    v = make_phantoms.Volume((72, 72, 96), 101, 20.0)
    tree(v, (36, 36, 95), (0, 0, -1), 30, 5.0, 4, -1000.0, 1)
    v.tube([(60, 36, 0), (60, 36, 95)], [3, 3], 250.0, 2)  # a vessel beside the tree
    img, lab = v.finish()
    seed = (85, 36, 36)
    return img, component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: an air tree of 4 levels (15 branches, r 5 -> 1.2, each branch 0.8 x longer than "
        "its parent) in +40 HU tissue, noise 20 HU, a +250 HU vessel beside it",
        "the painted label (points within the tubes' radius)")


def phantom_overlap(_):
    v = make_phantoms.Volume((64, 64, 80), 102, 25.0)
    v.tube([(20, 32, 0), (20, 32, 40), (40, 32, 79)], [5, 4, 3], 80.0, 1)
    v.tube([(48, 20, 0), (48, 20, 79)], [4, 4], 80.0, 2)
    img, lab = v.finish()
    seed = (10, 32, 20)
    return img, component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: low contrast, overlapping intensities: a bent tube at +80 HU (r 5 -> 3) in +40 HU "
        "tissue with noise 25 HU (contrast 1.6 sigma), a second tube 4 voxels away",
        "the painted label")


def phantom_thick_slices(_):
    """A branching tree imaged with 5 mm slices: made at 1 mm, then averaged 5 slices at a time."""
    v = make_phantoms.Volume((80, 80, 120), 103, 0.0)
    tree(v, (40, 40, 119), (0, 0, -1), 45, 7.0, 3, -1000.0, 1, taper=0.75, spread=0.5)
    img, lab = v.finish()
    nz = img.shape[0] // 5
    img = img[:nz * 5].reshape(nz, 5, 80, 80).mean(axis=1)
    img = img + np.random.default_rng(103).normal(0.0, 20.0, img.shape)
    truth = lab[:nz * 5].reshape(nz, 5, 80, 80).mean(axis=1) >= 0.5
    seed = (nz - 3, 40, 40)
    img = img.astype(np.float32)
    return img, component(truth, seed), seed, (1.0, 1.0, 5.0), (
        "phantom: an air tree of 3 levels (r 7 -> 3) imaged with 5 mm slices (1 mm in-plane): built at "
        "1 mm, averaged over 5 slices, then noise 20 HU", "the painted label averaged the same way, "
        "kept where at least half of the slice's thickness is inside")


def phantom_noise(_):
    v = make_phantoms.Volume((64, 64, 80), 104, 250.0)
    tree(v, (32, 32, 79), (0, 0, -1), 35, 5.0, 3, -1000.0, 1, taper=0.75)
    v.sphere((52, 32, 30), 6, -1000.0, 2)
    img, lab = v.finish()
    seed = (70, 32, 32)
    return img, component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: strong noise: an air tree of 3 levels (r 5 -> 2.8) with noise 250 HU (contrast 4 "
        "sigma), an air sphere beside it", "the painted label")


CASES = [("lung1-airway", lung_airway), ("lung1-tumour", lung_tumour), ("brain1-tumour", brain_tumour),
         ("breast1-lesion", breast_lesion), ("mni-ventricle", mni_ventricle),
         ("long-tree", phantom_long_tree), ("overlap", phantom_overlap), ("thick-slices", phantom_thick_slices),
         ("strong-noise", phantom_noise)]
SOURCES = {"lung1-airway": "pyradiomics lung1 (CT)", "lung1-tumour": "pyradiomics lung1 (CT)",
           "brain1-tumour": "pyradiomics brain1 (MR)", "breast1-lesion": "pyradiomics breast1 (MR)",
           "mni-ventricle": "nilearn MNI152 (MR T1)", "long-tree": "new phantom", "overlap": "new phantom",
           "thick-slices": "new phantom", "strong-noise": "new phantom"}


# ---------------------------------------------------------------- peers' windows, distances, pictures
def peer_window(img, seed, half=10):
    """Otsu's threshold t of the box of +-half voxels around the seed, the seed's side of it:
    ConnectedThreshold grows over [t, max] (or [min, t]); random_walker marks as background what
    lies as far beyond t on the other side as the seed's median value lies on its own."""
    from skimage.filters import threshold_otsu
    box = tuple(slice(max(0, s - half), s + half + 1) for s in seed)
    values = img[box].ravel()
    t = float(threshold_otsu(values))
    core = tuple(slice(max(0, s - 1), s + 2) for s in seed)
    m = float(np.median(img[core]))
    lo, hi = float(img.min()) - 1.0, float(img.max()) + 1.0
    if m >= t:
        return [t, hi], [t - (m - t), hi], m, t
    return [lo, t], [lo, t + (t - m)], m, t


def geodesic(truth, seed, spacing):
    """Distance from the seed inside the reference (26-neighbour paths, mm); inf outside."""
    from skimage.graph import MCP_Geometric
    costs = np.where(truth, 1.0, np.inf)
    mcp = MCP_Geometric(costs, sampling=spacing[::-1])
    dist, _ = mcp.find_costs([seed])
    return np.where(truth, dist, np.inf)


def montage(path, img, truth, seed, spacing):
    """Six axial slices through the reference, a coronal and a sagittal one through the seed: grey
    levels (1-99 % of the volume), the reference's outline in red, the seed in green."""
    import imageio.v3 as iio
    from skimage.transform import resize
    lo, hi = np.percentile(img, [1, 99])
    grey = np.clip((img - lo) / (hi - lo + 1e-9), 0, 1)
    ks = np.nonzero(truth.any(axis=(1, 2)))[0]
    picks = np.unique(np.linspace(ks.min(), ks.max(), 6).round().astype(int))
    views = [(grey[k], truth[k], (seed[1], seed[2]) if k == seed[0] else None, (spacing[1], spacing[0]))
             for k in picks]
    views.append((grey[:, seed[1], :][::-1], truth[:, seed[1], :][::-1], (img.shape[0] - 1 - seed[0], seed[2]),
                  (spacing[2], spacing[0])))
    views.append((grey[:, :, seed[2]][::-1], truth[:, :, seed[2]][::-1], (img.shape[0] - 1 - seed[0], seed[1]),
                  (spacing[2], spacing[1])))
    tile = 160
    tiles = []
    for g, t, s, (sr, sc) in views:
        h, w = g.shape[0] * sr, g.shape[1] * sc
        scale = tile / max(h, w)
        shape = (max(1, int(round(h * scale))), max(1, int(round(w * scale))))
        g2 = resize(g, shape, order=0, anti_aliasing=False)
        t2 = resize(t.astype(float), shape, order=0, anti_aliasing=False) > 0.5
        edge = t2 & ~nd.binary_erosion(t2)
        rgb = np.stack([g2, g2, g2], axis=-1)
        rgb[edge] = (1, 0, 0)
        if s is not None:
            r, c = int(s[0] * shape[0] / g.shape[0]), int(s[1] * shape[1] / g.shape[1])
            rgb[max(0, r - 2):r + 3, max(0, c - 2):c + 3] = (0, 1, 0)
        canvas = np.zeros((tile, tile, 3))
        canvas[:shape[0], :shape[1]] = rgb
        tiles.append(canvas)
    while len(tiles) % 4:
        tiles.append(np.zeros((tile, tile, 3)))
    rows = [np.concatenate(tiles[i:i + 4], axis=1) for i in range(0, len(tiles), 4)]
    iio.imwrite(path, (np.concatenate(rows, axis=0) * 255).astype(np.uint8))


def main(data, work, cases=None, sources=None):
    """Writes every case of `cases` (default: this file's CASES) into work (see the docstring)."""
    cases, sources = cases or CASES, sources or SOURCES
    os.makedirs(work, exist_ok=True)
    info = []
    for name, make in cases:
        img, truth, seed, spacing, (what, reference) = make(data)
        img = np.ascontiguousarray(img, np.float32)
        nz, ny, nx = img.shape
        make_phantoms.write_vti(os.path.join(work, name + ".vti"), {"CT": img.ravel()}, (nx, ny, nz), spacing)
        np.save(os.path.join(work, name + "-ct.npy"), img)
        np.save(os.path.join(work, name + "-truth.npy"), truth)
        np.save(os.path.join(work, name + "-geo.npy"), geodesic(truth, seed, spacing))
        montage(os.path.join(work, name + ".png"), img, truth, seed, spacing)
        interval, band, m, t = peer_window(img, seed)
        sx, sy, sz = seed[2], seed[1], seed[0]
        info.append({"name": name, "source": sources[name], "what": what, "reference": reference,
                     "shape": [nx, ny, nz], "spacing": list(spacing), "seed_voxel": [sx, sy, sz],
                     "seed_world": [sx * spacing[0], sy * spacing[1], sz * spacing[2]],
                     "truth_points": int(truth.sum()), "interval": interval, "walker_band": band,
                     "seed_median": m, "otsu": t})
        print("%-15s %s points %7d, reference %6d" % (name, img.shape, img.size, truth.sum()))
    with open(os.path.join(work, "cases.json"), "w") as f:
        json.dump(info, f, indent=1)


if __name__ == "__main__":
    main(*sys.argv[1:3])
