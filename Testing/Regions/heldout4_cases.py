"""The fourth held-out set (HELDOUT-4) of Testing/Regions/evaluate_heldout.py --set 4: volumes,
reference masks, seeds, geodesic distances and a montage of each, written with heldout_cases.py's
code (run in the evaluation's venv: numpy, scipy, SimpleITK, scikit-image).

    BUILD/heldout-venv/bin/python Testing/Regions/heldout4_cases.py DATA_DIR WORK_DIR

No (volume, structure) pair, phantom generator or random seed here appears in make_phantoms.py,
benchmark_regions.py or the first three held-out sets (all of them tuning cases now). Real data:
two volumes never used before, nibabel's test volume `anatomical.nii` (a 2 mm T1 MR crop around
the ventricles) and nilearn's packaged statistical map `image_10426.nii.gz` (a functional MR
z-map); nilearn's MNI152 template with its packaged grey-matter probability map (a caudate
nucleus: the earlier sets used ventricles and a white-matter block); pyradiomics' brain2 (the
front part of its lateral ventricles; its lesion was set 2's) and lung2 (its left lung; its
trachea, tumour and right lung were used). Phantoms: generators not used before (a five-level
tapering tree with a vessel running through its side, a thin oblique vessel across 4 mm slices,
a bright vessel under a coil's bias field with Rician noise and a brighter ball touching it, a
tube in a textured background, a thin curved plate), random seeds 401-405.
"""
import os
import sys

import numpy as np
import scipy.ndimage as nd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import heldout_cases as hc  # noqa: E402
import heldout3_cases as h3  # noqa: E402
import make_phantoms  # noqa: E402

RADIOMICS = ("pyradiomics-3.0.1", "data")
MNI = ("nilearn", "datasets", "data")
NIBABEL = ("nibabel", "tests", "data")


def largest(mask):
    """The largest 6-connected component of mask."""
    lab, n = nd.label(mask)
    if n == 0:
        raise SystemExit("empty reference mask")
    return lab == 1 + int(np.argmax(nd.sum(mask, lab, range(1, n + 1))))


# ---------------------------------------------------------------- real volumes
def nibabel_ventricle(data):
    """One lateral ventricle of a 2 mm T1 MR crop (CSF dark: 0-2000 against white matter
    9000-12000 and grey matter 6000-8000)."""
    img, sp = hc.read(os.path.join(data, *NIBABEL, "anatomical.nii"))
    truth = hc.component(img < 4000, (14, 24, 14))
    seed = h3.inner(truth, sp)
    return img, truth, seed, sp, (
        "MR T1 (2 mm), nibabel's test volume `anatomical.nii` (a 33 x 41 x 25 crop around the ventricles): "
        "one lateral ventricle (CSF dark), whole volume", "T1 < 4000 (ventricular CSF 0-2000, white matter "
        "9000-12000, grey matter 6000-8000: about midway between CSF and grey matter), 6-connected to a voxel "
        "in the ventricle's body (k 14, j 24, i 14); seed at its innermost voxel")


def stat_cluster(data):
    """The largest positive cluster of a functional MR z-map (3 mm): a smooth blob, no edges."""
    z, sp = h3.read_nifti(os.path.join(data, *MNI, "image_10426.nii.gz"))
    truth = largest(z >= 3.1)
    seed = tuple(int(v) for v in np.unravel_index(np.argmax(np.where(truth, z, -np.inf)), z.shape))
    return z, truth, seed, sp, (
        "fMRI statistical map (z, 3 mm), nilearn's packaged `image_10426.nii.gz` (a NeuroVault map used by "
        "its tests): the largest positive cluster, whole volume", "z >= 3.1 (one-sided p < 0.001), its largest "
        "6-connected component; seed at the cluster's peak")


def mni_caudate(data):
    """A caudate nucleus (head and body); the reference comes from the template's own grey-matter
    probability map, not from a threshold of the T1 image the methods see."""
    t1, sp = hc.read(os.path.join(data, *MNI, "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"))
    gm, _ = hc.read(os.path.join(data, *MNI, "mni_icbm152_gm_tal_nlin_sym_09a_converted.nii.gz"))
    box = CAUDATE_BOX
    truth = hc.component(gm[box] >= CAUDATE_GM, tuple(s - b.start for s, b in zip(CAUDATE_SEED, box)))
    seed = h3.inner(truth, sp)
    return t1[box], truth, seed, sp, (
        "MR T1 template (nilearn's packaged MNI152 2009a, 1 mm): one caudate nucleus (head and body, grey "
        "matter beside the lateral ventricle), crop k %d-%d, j %d-%d, i %d-%d" % tuple(
            v for b in box for v in (b.start, b.stop - 1)),
        "nilearn's packaged grey-matter probability map of the same template >= %d of 255, 6-connected to a "
        "voxel of the caudate's head (k %d, j %d, i %d); seed at its innermost voxel"
        % ((CAUDATE_GM,) + CAUDATE_SEED))


CAUDATE_BOX = (slice(72, 104), slice(132, 172), slice(74, 96))
CAUDATE_GM = 204
CAUDATE_SEED = (80, 146, 86)


def brain2_ventricles(data):
    """The lateral ventricles' frontal horns and bodies in a contrast T1 brain MR with 6.5 mm slices (CSF
    150-250 against white matter 350-390)."""
    mr, sp = hc.read(os.path.join(data, *RADIOMICS, "brain2_image.nrrd"))
    box = BRAIN2_BOX
    img = mr[box]
    # Enhancing veins (1-2 pixels wide, bright) cross the ventricles and would cut a threshold's
    # component in pieces: the reference thresholds a 5 x 5 in-plane median.
    smooth = nd.median_filter(img, size=(1, 5, 5))
    truth = hc.component(smooth < BRAIN2_CSF, tuple(s - b.start for s, b in zip(BRAIN2_SEED, box)))
    seed = h3.inner(truth, sp)
    return img, truth, seed, sp, (
        "MR (brain, T1 with contrast, 6.5 mm slices), pyradiomics `brain2_image.nrrd`: the frontal horns and "
        "bodies of both lateral ventricles (its lesion was set 2's; the atria, where the enhancing choroid plexus "
        "crosses them, lie outside the crop, j < 135), crop k %d-%d, j %d-%d, i %d-%d"
        % tuple(v for b in box for v in (b.start, b.stop - 1)),
        "the 5 x 5 in-plane median of the MR (it removes the enhancing veins and the thin septum between the "
        "ventricles) < %d in the crop (ventricular CSF 150-250, white matter 350-390), 6-connected to a voxel of a "
        "ventricle's body (k %d, j %d, i %d); seed at its innermost voxel" % ((BRAIN2_CSF,) + BRAIN2_SEED))


BRAIN2_BOX = (slice(10, 19), slice(135, 200), slice(95, 180))
BRAIN2_CSF = 300
BRAIN2_SEED = (13, 146, 142)


def lung2_left_lung(data):
    """The left lung's air space at 4 x 4 in-plane averaging (2.5 mm pixels, 5 mm slices)."""
    ct, sp = hc.read(os.path.join(data, *RADIOMICS, "lung2_image.nrrd"))
    box = (slice(0, 61), slice(120, 416), slice(276, 460))
    ct = ct[box]
    img = h3.hc_block_mean(ct, 4)
    truth = largest(h3.hc_block_mean((ct < -400).astype(np.float32), 4) >= 0.5)
    spacing = (sp[0] * 4, sp[1] * 4, sp[2])
    return img, truth, h3.inner(truth, spacing), spacing, (
        "CT, pyradiomics `lung2_image.nrrd`: the left lung's air space (set 2 had the right one), crop k 0-60, "
        "j 120-415, i 276-459, 4x4 in-plane mean (2.5 mm pixels, 5 mm slices)", "CT < -400 HU at full "
        "resolution, kept where it covers at least 8 of the 16 pixels of a 4x4 block, its largest 6-connected "
        "component; seed at its innermost voxel")


# ---------------------------------------------------------------- new phantoms
def five_level_tree(v, rng, root, direction, length, radius, level):
    """Each branch tapers to 0.8 x its radius and ends in two children of 0.85 x that radius and
    0.8 x its length, turned by +-(0.4-0.6) rad about an axis that turns by 90 degrees (plus a
    random 0-0.5 rad) from one level to the next, as in a lung."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    end = np.asarray(root, float) + length * d
    v.tube([tuple(root), tuple(end)], [radius, 0.8 * radius], -900.0, 1)
    if level >= 5:
        return
    helper = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = np.cross(d, helper)
    a /= np.linalg.norm(a)
    b = np.cross(d, a)
    turn = (level % 2) * np.pi / 2 + rng.uniform(0.0, 0.5)
    axis = np.cos(turn) * a + np.sin(turn) * b
    for sign in (1.0, -1.0):
        angle = sign * rng.uniform(0.4, 0.6)
        child = np.cos(angle) * d + np.sin(angle) * axis
        five_level_tree(v, rng, end, child, 0.8 * length, 0.85 * 0.8 * radius, level + 1)


def phantom_deep_tree(_):
    v = make_phantoms.Volume((76, 76, 100), 401, 20.0)
    five_level_tree(v, np.random.default_rng(401), (38, 38, 99), (0, 0, -1), 24.0, 5.0, 1)
    vessel = [(8, 60, 2), (30, 40, 40), (30, 30, 98)], [2.5, 2.5, 2.5]
    v.tube(*vessel, 250.0, 2)
    img, lab = v.finish()
    # Where the vessel crosses a branch its value replaced the air's, but the label keeps the branch:
    # the vessel's own points (painted alone) are taken out of the reference.
    alone = make_phantoms.Volume(v.shape, 0, 0.0)
    alone.tube(*vessel, 250.0, 2)
    seed = (93, 38, 38)
    return img, hc.component((lab == 1) & (alone.label != 2), seed), seed, (1.0, 1.0, 1.0), (
        "phantom: an air tree of 5 levels (31 straight branches, each tapering to 0.8 x, children 0.85 x that "
        "radius and 0.8 x the length, r 5 -> 1.1, bifurcation planes turning by about 90 degrees per level) "
        "in +40 HU tissue, noise 20 HU, a +250 HU vessel running through the tree's side (it overwrites the "
        "air where it crosses a branch)", "the painted label's 6-connected component of the seed (the "
        "vessel's own points, painted alone, taken out of it)")


def phantom_thin_oblique(_):
    """A thin +200 HU vessel (r 1.8 -> 1.4) at about 30 degrees to the slices' normal, built at 1 mm and
    averaged over 4 slices, then noise: in each 4 mm slice it is a blurred ellipse a few voxels long."""
    v = make_phantoms.Volume((64, 64, 120), 402, 0.0)
    v.tube([(12, 14, 2), (30, 26, 60), (52, 46, 117)], [1.8, 1.6, 1.4], 200.0, 1)
    v.tube([(52, 10, 2), (52, 10, 117)], [2.0, 2.0], 200.0, 2)
    img, lab = v.finish()
    nz = img.shape[0] // 4
    img = img.reshape(nz, 4, 64, 64).mean(axis=1)
    img = (img + np.random.default_rng(402).normal(0.0, 15.0, img.shape)).astype(np.float32)
    truth = (lab == 1).reshape(nz, 4, 64, 64).mean(axis=1) >= 0.25
    seed = (2, 15, 13)
    return img, hc.component(truth, seed), seed, (1.0, 1.0, 4.0), (
        "phantom: a thin +200 HU vessel (r 1.8 -> 1.4, about 30 degrees to the slices' normal) imaged with "
        "4 mm slices (1 mm in-plane): built at 1 mm, averaged over 4 slices, then noise 15 HU; a straight "
        "vessel (r 2) beside it", "the painted label averaged the same way, kept where at least a quarter of "
        "the slice is inside (a thin oblique vessel fills half a 4 mm slice only near its axis), the seed's "
        "6-connected component")


def phantom_bias_rician(_):
    """A bright vessel (MR angiography-like magnitude image) under a surface coil's sensitivity that
    falls from 1.6 to 0.45 across the volume, a 1.35 x brighter blob touching the vessel's side,
    complex Gaussian noise of sigma 0.12 (of the vessel's signal) on both channels, then the magnitude."""
    v = make_phantoms.Volume((64, 72, 96), 403, 0.0)
    v.value[:] = 0.0
    v.tube([(10, 36, 2), (30, 30, 40), (40, 44, 70), (54, 40, 93)], [4.0, 3.5, 3.0, 2.5], 100.0, 1)
    v.sphere((30 + 8.5, 30, 40), 5.5, 135.0, 2)
    img, lab = v.finish()
    x = np.arange(img.shape[2], dtype=float)[None, None, :]
    y = np.arange(img.shape[1], dtype=float)[None, :, None]
    coil = 0.45 + 1.15 * np.exp(-np.hypot(x + 10.0, y - 36.0) / 45.0)
    signal = coil * (0.25 + 0.75 * img / 100.0)
    rng = np.random.default_rng(403)
    img = np.hypot(signal + rng.normal(0.0, 0.12, signal.shape), rng.normal(0.0, 0.12, signal.shape))
    seed = (5, 36, 10)
    return (100.0 * img).astype(np.float32), hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a bent bright vessel (r 4 -> 2.5) in a magnitude image: signal 100 in the vessel and 25 "
        "around, times a coil sensitivity falling 1.6 -> 0.45 with distance from one side, Rician noise "
        "(complex sigma 12 per channel), a 1.35 x brighter sphere (r 5.5) touching the vessel's side; seed "
        "at the vessel's end near the coil", "the painted label of the vessel (the sphere is not in it)")


def phantom_textured(_):
    """A +60 HU tube in tissue whose value wanders: a Gaussian-smoothed (sigma 3 voxels) random texture of
    standard deviation 25 HU plus white noise 15 HU, so that the background's values overlap the tube's."""
    v = make_phantoms.Volume((64, 64, 90), 404, 15.0)
    v.tube([(14, 20, 2), (30, 40, 45), (50, 34, 87)], [5.0, 4.5, 4.0], 100.0, 1)
    img, lab = v.finish()
    texture = nd.gaussian_filter(np.random.default_rng(404).normal(size=img.shape), 3.0)
    img = img + 25.0 * texture / texture.std()
    seed = (5, 20, 14)
    return img.astype(np.float32), hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a bent +100 HU tube (r 5 -> 4) in +40 HU tissue with a smooth random texture (Gaussian-"
        "filtered noise, sigma 3 voxels, 25 HU) and noise 15 HU: the background's slow swings reach the tube's "
        "value", "the painted label")


def phantom_sheet(_):
    """A curved plate 3 voxels thick (a quarter of a cylinder's wall, radius 26, like a cortex or a
    bladder's wall seen in a small field), +150 HU in +40 HU tissue, noise 25 HU, with a +150 HU
    ball 1.5 voxels off its concave side."""
    v = make_phantoms.Volume((72, 72, 64), 405, 25.0)
    x, y, z = v.p[..., 0] - 8.0, v.p[..., 1] - 8.0, v.p[..., 2]
    inside = (np.arctan2(y, x) > 0.15) & (np.arctan2(y, x) < 1.42) & (z > 6) & (z < 58)
    v._paint(np.where(inside, np.abs(np.hypot(x, y) - 40.0), np.inf), np.full(x.shape, 1.5), 150.0, 1)
    v.sphere((8 + 33 * np.cos(0.8), 8 + 33 * np.sin(0.8), 32), 4.0, 150.0, 2)
    img, lab = v.finish()
    seed = (32, int(round(8 + 40 * np.sin(0.8))), int(round(8 + 40 * np.cos(0.8))))
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a curved plate 3 voxels thick (a sector of 73 degrees of a cylinder's wall of radius 40, 52 "
        "voxels high) at +150 HU in +40 HU tissue, noise 25 HU, a +150 HU ball (r 4) 1.5 voxels off its concave "
        "side; seed in the middle of the plate", "the painted label of the plate")


CASES = [("nibabel-t1-ventricle", nibabel_ventricle), ("fmri-z-cluster", stat_cluster),
         ("mni-caudate", mni_caudate), ("brain2-ventricles", brain2_ventricles), ("lung2-left-lung", lung2_left_lung),
         ("deep-tree", phantom_deep_tree), ("thin-oblique", phantom_thin_oblique), ("bias-rician", phantom_bias_rician),
         ("textured", phantom_textured), ("curved-sheet", phantom_sheet)]
SOURCES = {"nibabel-t1-ventricle": "nibabel anatomical.nii (MR T1)",
           "fmri-z-cluster": "nilearn image_10426 (fMRI z-map)",
           "mni-caudate": "nilearn MNI152 (MR T1) + its GM map", "brain2-ventricles": "pyradiomics brain2 (MR)",
           "lung2-left-lung": "pyradiomics lung2 (CT)", "deep-tree": "new phantom", "thin-oblique": "new phantom",
           "bias-rician": "new phantom", "textured": "new phantom", "curved-sheet": "new phantom"}


if __name__ == "__main__":
    # Optional further arguments name the cases to write (to look at one montage again).
    only = sys.argv[3:]
    hc.main(*sys.argv[1:3], cases=[c for c in CASES if not only or c[0] in only], sources=SOURCES)
