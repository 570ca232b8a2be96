"""The second held-out set (HELDOUT-2) of Testing/Regions/evaluate_heldout.py --set 2: volumes,
reference masks, seeds, geodesic distances and a montage of each, built with heldout_cases.py's
code (run in the evaluation's venv: numpy, scipy, SimpleITK, scikit-image).

    BUILD/heldout-venv/bin/python Testing/Regions/heldout2_cases.py DATA_DIR WORK_DIR

Every structure here is new to the project: none of these volumes, structures, phantom
generators or random seeds appears in make_phantoms.py, benchmark_regions.py or
heldout_cases.py (the tuning cases, including the first held-out set, which has been looked at).
Real data: pyradiomics' lung2 tumour label and one lung of lung2 (the bundled
Data/lung-airway.vti is lung2's trachea, a different structure), pyradiomics' brain2 (never
used), the MNI152 template's fourth ventricle (the first set used a lateral ventricle).
Phantoms: generators not used before (a helix, a trifurcating tree, a bias field, two touching
blobs, 3 mm slices), random seeds 201-205.
"""
import os
import sys

import numpy as np
import scipy.ndimage as nd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import heldout_cases as hc  # noqa: E402
import make_phantoms  # noqa: E402

RADIOMICS = ("pyradiomics-3.0.1", "data")
MNI_T1 = ("nilearn", "datasets", "data", "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz")


def block_mean(a, f):
    """Mean over f x f in-plane blocks of a (z, y, x) array (the trailing rows/columns dropped)."""
    ny, nx = a.shape[1] // f * f, a.shape[2] // f * f
    return a[:, :ny, :nx].reshape(a.shape[0], ny // f, f, nx // f, f).mean(axis=(2, 4))


# ---------------------------------------------------------------- real volumes
def lung2_tumour(data):
    return hc.labelled(data, "lung2", (slice(12, 29), slice(318, 414), slice(300, 420)),
                       "CT, pyradiomics `lung2_image.nrrd`: a lung tumour (lung2's label; the bundled "
                       "airway crop is lung2's trachea), crop k 12-28, j 318-413, i 300-419")


def lung2_lung(data):
    """One lung's air space at 4 x 4 in-plane averaging; the crop stops short of the trachea."""
    ct, sp = hc.read(os.path.join(data, *RADIOMICS, "lung2_image.nrrd"))
    box = (slice(0, 61), slice(120, 416), slice(56, 240))
    ct = ct[box]
    full = ct < -400
    img = block_mean(ct, 4)
    truth = block_mean(full.astype(np.float32), 4) >= 0.5
    # The lung is the largest component (the air outside the body, in the crop's front corners,
    # is separate from it and smaller).
    lab, n = nd.label(truth)
    lung = 1 + int(np.argmax(nd.sum(truth, lab, range(1, n + 1))))
    seed = hc.deepest(lab == lung)
    return img, hc.component(truth, seed), seed, (sp[0] * 4, sp[1] * 4, sp[2]), (
        "CT, pyradiomics `lung2_image.nrrd`: the right lung's air space (bronchi included), crop k 0-60, "
        "j 120-415, i 56-239 (it stops short of the trachea), 4x4 in-plane mean (2.5 mm pixels, 5 mm "
        "slices)", "CT < -400 HU at full resolution in the crop, kept where it covers at least 8 of the "
        "16 pixels of a 4x4 block, its largest 6-connected component (the air outside the body is separate), seed at its deepest voxel")


def brain2_tumour(data):
    return hc.labelled(data, "brain2", (slice(4, 15), slice(125, 200), slice(175, 255)),
                       "MR (brain, 6.5 mm slices), pyradiomics `brain2_image.nrrd`: a lesion, crop k 4-14, "
                       "j 125-199, i 175-254")


def mni_fourth_ventricle(data):
    t1, sp = hc.read(os.path.join(data, *MNI_T1))
    box = (slice(25, 66), slice(70, 115), slice(80, 117))
    seed_full = (45, 93, 94)
    truth = hc.component(t1[box] < 75, tuple(s - b.start for s, b in zip(seed_full, box)))
    seed = hc.deepest(truth)
    return t1[box], truth, seed, sp, (
        "MR T1 template (nilearn's packaged MNI152 2009a, 1 mm): the fourth ventricle, crop k 25-65, "
        "j 70-114, i 80-116", "T1 < 75 in the crop (CSF 55-70, the cerebellum and brain stem above "
        "100), 6-connected to the ventricle's darkest voxel (k 45, j 93, i 94); seed at the deepest voxel of that; at < 80 it spreads into the "
        "cisterns below")


# ---------------------------------------------------------------- new phantoms
def phantom_helix(_):
    """A bright vessel along a helix of 2.5 turns, tapering r 4 -> 1.5."""
    v = make_phantoms.Volume((72, 72, 90), 201, 20.0)
    t = np.linspace(0.0, 2.5 * 2 * np.pi, 80)
    pts = [(36 + 20 * np.cos(a), 36 + 20 * np.sin(a), 6 + 78 * a / t[-1]) for a in t]
    v.tube(pts, list(np.linspace(4.0, 1.5, len(pts))), 300.0, 1)
    img, lab = v.finish()
    seed = (6, 36, 56)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a +300 HU vessel along a helix (2.5 turns, radius 20, 78 voxels high), tapering r 4 -> "
        "1.5, in +40 HU tissue, noise 20 HU; seed at the thick end", "the painted label")


def trifurcate(v, root, direction, length, radius, levels, hu):
    """Each branch ends in three children: straight on at 0.9 x the length, and two turned by
    +-0.7 rad about an axis that alternates, at 0.6 x the length; radius x 0.65 per level."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    end = np.asarray(root, float) + length * d
    v.tube([tuple(root), tuple(end)], [radius, radius * 0.8], hu, 1)
    if levels <= 1:
        return
    helper = np.array([1.0, 0.0, 0.0]) if levels % 2 else np.array([0.0, 1.0, 0.0])
    side = np.cross(d, helper)
    side /= np.linalg.norm(side)
    trifurcate(v, end, d, 0.9 * length, radius * 0.65, levels - 1, hu)
    for sign in (-1.0, 1.0):
        trifurcate(v, end, np.cos(0.7) * d + sign * np.sin(0.7) * side, 0.6 * length, radius * 0.65, levels - 1, hu)


def phantom_trifurcation(_):
    v = make_phantoms.Volume((80, 80, 100), 202, 25.0)
    trifurcate(v, (40, 40, 99), (0, 0, -1), 32, 5.0, 3, -1000.0)
    img, lab = v.finish()
    seed = (92, 40, 40)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: an air tree of 3 levels where every branch splits in three (13 branches, r 5 -> 1.7, "
        "straight child 0.9 x, side children 0.6 x the parent's length) in +40 HU tissue, noise 25 HU",
        "the painted label")


def phantom_bias(_):
    """A bent tube whose contrast drifts: the whole image times a bias field rising 0.6 -> 1.5."""
    v = make_phantoms.Volume((64, 64, 96), 203, 0.0)
    v.tube([(20, 32, 2), (24, 30, 45), (44, 34, 93)], [4.5, 4.0, 3.5], 160.0, 1)
    v.sphere((46, 48, 20), 7, 160.0, 2)
    img, lab = v.finish()
    z = np.arange(img.shape[0], dtype=np.float32)[:, None, None]
    bias = 0.6 + 0.9 * z / (img.shape[0] - 1) + 0.1 * np.sin(np.arange(64) / 9.0)[None, None, :]
    img = (img * bias + np.random.default_rng(203).normal(0.0, 12.0, img.shape)).astype(np.float32)
    seed = (6, 32, 20)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a bent +160 HU tube (r 4.5 -> 3.5) in +40 HU tissue and a same-contrast sphere nearby, "
        "the image multiplied by a bias field rising 0.6 -> 1.5 along the tube (plus a weak sideways "
        "ripple), then noise 12 HU: the tube's value at the far end is 2.5 x that at the seed",
        "the painted label")


def phantom_touching_blobs(_):
    v = make_phantoms.Volume((64, 64, 64), 204, 25.0)
    v.sphere((24, 32, 32), 11, 130.0, 1)
    v.sphere((44, 32, 32), 10, 165.0, 2)
    img, lab = v.finish()
    seed = (32, 32, 22)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: two touching spheres (r 11 at +130 HU, r 10 at +165 HU, centres 20 voxels apart, so "
        "they touch over a disc) in +40 HU tissue, noise 25 HU: their intensities overlap (1.4 sigma "
        "apart)", "the painted label of the +130 HU sphere")


def phantom_three_mm(_):
    """A curved air tube built at 1 mm and imaged with 3 mm slices."""
    v = make_phantoms.Volume((64, 64, 150), 205, 0.0)
    v.tube([(32, 20, 148), (40, 26, 100), (36, 44, 50), (20, 46, 2)], [6.0, 5.0, 4.0, 3.0], -1000.0, 1)
    v.tube([(50, 10, 148), (50, 10, 2)], [3.0, 3.0], -1000.0, 2)
    img, lab = v.finish()
    nz = img.shape[0] // 3
    img = img.reshape(nz, 3, 64, 64).mean(axis=1)
    img = (img + np.random.default_rng(205).normal(0.0, 30.0, img.shape)).astype(np.float32)
    truth = (lab == 1).reshape(nz, 3, 64, 64).mean(axis=1) >= 0.5
    seed = (nz - 3, 20, 32)
    return img, hc.component(truth, seed), seed, (1.0, 1.0, 3.0), (
        "phantom: a curved air tube (r 6 -> 3, 150 mm long) imaged with 3 mm slices (1 mm in-plane), "
        "an air tube beside it: built at 1 mm, averaged over 3 slices, then noise 30 HU",
        "the painted label averaged the same way, kept where at least half of the slice is inside")


CASES = [("lung2-tumour", lung2_tumour), ("lung2-lung", lung2_lung), ("brain2-lesion", brain2_tumour),
         ("mni-4th-ventricle", mni_fourth_ventricle), ("helix", phantom_helix),
         ("trifurcation", phantom_trifurcation), ("bias-field", phantom_bias),
         ("touching-blobs", phantom_touching_blobs), ("three-mm", phantom_three_mm)]
SOURCES = {"lung2-tumour": "pyradiomics lung2 (CT)", "lung2-lung": "pyradiomics lung2 (CT)",
           "brain2-lesion": "pyradiomics brain2 (MR)", "mni-4th-ventricle": "nilearn MNI152 (MR T1)",
           "helix": "new phantom", "trifurcation": "new phantom", "bias-field": "new phantom",
           "touching-blobs": "new phantom", "three-mm": "new phantom"}


if __name__ == "__main__":
    hc.main(*sys.argv[1:3], cases=CASES, sources=SOURCES)
