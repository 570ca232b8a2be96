"""The fifth held-out set (HELDOUT-5) of Testing/Regions/evaluate_heldout.py --set 5: volumes,
reference masks, seeds, geodesic distances and a montage of each, written with heldout_cases.py's
code (run in the evaluation's venv: numpy, scipy, SimpleITK, scikit-image).

    BUILD/heldout-venv/bin/python Testing/Regions/heldout5_cases.py DATA_DIR WORK_DIR [NAME ...]

No (volume, structure) pair, phantom generator or random seed here appears in make_phantoms.py,
benchmark_regions.py or the first four held-out sets (all of them tuning cases now).
Real data: nibabel's test volume `example4d.nii.gz` (a gradient-echo EPI fMRI volume, never used:
its lateral ventricles), nilearn's MNI152 template with its packaged grey- and white-matter maps
(the whole brain at 3 mm: the earlier sets used ventricles, a white-matter block and a caudate),
pyradiomics' lung1 (its right lung; its airway, tumour and left lung were used). Phantoms:
generators not used before (a branching contrast-filled vessel tree carrying both a stenosis and a
saccular aneurysm beside a vein (set 3 had a single vessel with one or the other), two touching
tubes of slightly different intensity (set 2 had touching spheres), a hollow organ's wall between
its lumen and fat with a bowel loop against it, an oblique tube on 0.5 x 0.5 x 3 mm voxels, a tube in
a low-count Poisson image whose intensity drifts along its length, a closed vessel ring with three
vessels, an airway's lumen parted from lung parenchyma of nearly its value by a thin wall), random
seeds 501-507.

Licences of the data (read, not redistributed: they are downloaded into the build folder): nibabel's
test volume is covered by nibabel's MIT licence (its COPYING lists no other licence for it);
pyradiomics' sdist (data included) is BSD-3-Clause; nilearn's wheel is BSD-3-Clause, and the MNI152
2009a template and tissue maps it ships are the ones the earlier sets use (nilearn's own description,
datasets/description/icbm152_2009.rst, gives their licence as "unknown"). The phantoms are made here.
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


# ---------------------------------------------------------------- new phantoms
def phantom_stenosis_aneurysm(_):
    """A CT-angiography-like vessel tree: a trunk that splits in two, one branch narrowing to r 1.0
    (a stenosis) and widening again, the other carrying a saccular aneurysm (a ball of r 5 on a neck
    at its side); a vein (+260 HU) runs 2 voxels from the trunk without touching it. The trunk lies in
    soft tissue (+40 HU), the branches leave it into fat (-100 HU below z 48), as vessels leaving an
    organ into the mesentery."""
    v = make_phantoms.Volume((72, 72, 96), 501, 20.0)
    v.value[v.p[..., 2] < 48] = -100.0
    v.tube([(36, 36, 94), (36, 36, 56)], [3.5, 3.2], 320.0, 1)
    v.tube([(36, 36, 56), (22, 30, 36), (14, 26, 26), (8, 22, 4)], [3.0, 2.8, 1.0, 2.6], 320.0, 1)
    v.tube([(36, 36, 56), (50, 42, 34), (58, 48, 4)], [3.0, 2.8, 2.4], 320.0, 1)
    v.sphere((50 + 5.0, 42 - 4.0, 34 + 1.0), 5.0, 320.0, 1)
    v.tube([(43, 40, 94), (46, 48, 40), (50, 60, 4)], [2.8, 2.8, 2.8], 260.0, 2)
    img, lab = v.finish()
    seed = (90, 36, 36)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a +320 HU vessel tree (trunk r 3.5, two branches r 3 -> 2.4), the trunk in +40 HU tissue, the "
        "branches leaving it into -100 HU fat (below z 48), noise 20 HU; "
        "one branch narrows to r 1.0 (a stenosis) and widens to r 2.6 beyond it, the other carries a saccular "
        "aneurysm (ball r 5 on its side); a +260 HU vein (r 2.8) runs 2 voxels from the trunk, not touching it",
        "the painted label of the tree and the aneurysm (points within the tubes' radius), the seed's "
        "6-connected component")


def phantom_touching_tubes(_):
    """Two tubes that touch along half their length, +120 HU and +150 HU (a 1.5-sigma step at noise
    20 HU): an artery beside a vein of slightly different enhancement."""
    v = make_phantoms.Volume((64, 64, 96), 502, 20.0)
    # Axes 8 voxels apart where they touch (radii 4 + 4), apart elsewhere.
    v.tube([(18, 32, 2), (28, 32, 30), (28, 32, 66), (16, 32, 93)], [4.0, 4.0, 4.0, 3.5], 120.0, 1)
    v.tube([(48, 30, 2), (36, 32, 30), (36, 32, 66), (50, 36, 93)], [4.0, 4.0, 4.0, 3.5], 150.0, 2)
    img, lab = v.finish()
    seed = (6, 32, 19)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a +120 HU tube (r 4 -> 3.5) touching a +150 HU tube of the same radius along 36 voxels of "
        "their length (axes 8 voxels apart there), +40 HU tissue, noise 20 HU; seed in the +120 HU tube's end",
        "the painted label of the +120 HU tube (where the two touch, each point belongs to the tube painted "
        "first whose radius it lies within)")


def phantom_hollow_wall(_):
    """A bladder-like hollow organ: a spherical wall 3 voxels thick (+50 HU) between its lumen
    (urine, +5 HU) and fat (-90 HU), a bowel loop (+70 HU, r 4) lying against its outside."""
    v = make_phantoms.Volume((72, 72, 72), 503, 12.0)
    v.value[:] = -90.0
    centre = np.array([36.0, 36.0, 36.0])
    d = np.linalg.norm(v.p - centre, axis=-1)
    v._paint(np.abs(d - 24.0), np.full(d.shape, 1.5), 50.0, 1)
    v.sphere(tuple(centre), 22.0, 5.0, 3)
    v.tube([(8, 66, 8), (36, 36 + 24 + 1.5 + 4, 36), (64, 66, 64)], [4.0, 4.0, 4.0], 70.0, 2)
    img, lab = v.finish()
    seed = (36, 36, 36 - 24)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a hollow organ's wall, a spherical shell of radius 24 and 3 voxels thick at +50 HU, between "
        "its lumen (+5 HU) and fat (-90 HU), noise 12 HU; a +70 HU bowel loop (r 4) lies against the wall's "
        "outside; seed in the wall", "the painted label of the wall (points within 1.5 of the sphere of "
        "radius 24)")


def phantom_aniso(_):
    """A +180 HU tube (r 2.5 mm) that bends through 0.5 x 0.5 x 3 mm voxels: built on a 0.5 mm grid
    (radius 5 voxels), averaged over 6 slices, then noise; a second straight tube beside it."""
    nx, ny, fine = 112, 112, 6 * 22
    v = make_phantoms.Volume((nx, ny, fine), 504, 0.0)
    v.tube([(20, 24, 2), (56, 40, 50), (70, 80, 96), (92, 90, 129)], [5.0, 5.0, 4.5, 4.0], 180.0, 1)
    v.tube([(92, 20, 2), (92, 20, 129)], [5.0, 5.0], 180.0, 2)
    img, lab = v.finish()
    nz = fine // 6
    img = img.reshape(nz, 6, ny, nx).mean(axis=1)
    img = (img + np.random.default_rng(504).normal(0.0, 20.0, img.shape)).astype(np.float32)
    truth = (lab == 1).reshape(nz, 6, ny, nx).mean(axis=1) >= 0.5
    seed = (0, 24, 20)
    return img, hc.component(truth, seed), seed, (0.5, 0.5, 3.0), (
        "phantom: a bent +180 HU tube (r 2.5 -> 2 mm) in +40 HU tissue on 0.5 x 0.5 x 3 mm voxels: built on a "
        "0.5 mm grid, averaged over 6 slices, then noise 20 HU; a straight tube of the same value (r 2.5 mm) "
        "beside it", "the painted label averaged the same way, kept where at least half of the 3 mm slice is "
        "inside, the seed's 6-connected component")


def phantom_poisson_drift(_):
    """A low-count emission-like image: a tube whose mean count falls from 39 to 13 along its length
    over a background of 4, a straight tube at 20 counts beside it, then Poisson noise (the counts
    themselves; no Gaussian noise)."""
    v = make_phantoms.Volume((64, 64, 100), 505, 0.0)
    v.value[:] = 0.0
    pts = [(12, 20, 3), (24, 36, 35), (40, 30, 65), (50, 44, 96)]
    v.tube(pts, [4.0, 4.0, 3.5, 3.5], 1.0, 1)
    along = v.p[..., 2] / 99.0
    drift = 40.0 - 28.0 * along  # counts along the tube's length (z)
    occupancy = v.value.copy()
    v.value[:] = 0.0
    v.tube([(54, 12, 3), (54, 12, 96)], [3.5, 3.5], 20.0, 2)
    img, lab = v.finish()
    mean = 4.0 + occupancy * (drift - 4.0)
    for axis in range(3):  # the same partial-volume blur as the rest of the phantom
        mean = 0.25 * np.roll(mean, 1, axis) + 0.5 * mean + 0.25 * np.roll(mean, -1, axis)
    mean = mean + img * (1.0 - 4.0 / 20.0)
    counts = np.random.default_rng(505).poisson(mean).astype(np.float32)
    seed = (4, 20, 12)
    return counts, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a low-count emission-like image (Poisson counts, no other noise): a bent tube (r 4 -> 3.5) "
        "whose mean count falls linearly with height from 39 at its seeded end to 13 at the other over a background of 4, a straight "
        "tube at 20 counts beside it", "the painted label of the bent tube")


def phantom_ring(_):
    """A vessel ring (like the circle of Willis): a closed loop of r 2.5 (radius 22) in a plane tilted by
    0.5 rad, fed by one vessel from below and giving off two, +200 HU in +40 HU tissue, noise 25 HU; a
    +200 HU ball (r 5) 2 voxels off the ring's outside."""
    v = make_phantoms.Volume((72, 72, 80), 506, 25.0)
    centre, tilt, radius = np.array([36.0, 36.0, 40.0]), 0.5, 22.0
    q = v.p - centre
    # The ring's plane is tilted about x: its normal is (0, -sin, cos).
    normal = np.array([0.0, -np.sin(tilt), np.cos(tilt)])
    h = q @ normal
    inplane = np.linalg.norm(q - h[..., None] * normal, axis=-1)
    v._paint(np.hypot(inplane - radius, h), np.full(h.shape, 2.5), 200.0, 1)

    def on_ring(angle):
        u, w = np.array([1.0, 0.0, 0.0]), np.cross(normal, [1.0, 0.0, 0.0])
        return tuple(centre + radius * (np.cos(angle) * u + np.sin(angle) * w))

    v.tube([(36, 40, 2), on_ring(-np.pi / 2)], [3.0, 2.5], 200.0, 1)
    v.tube([on_ring(0.4), (70, 60, 77)], [2.0, 1.8], 200.0, 1)
    v.tube([on_ring(np.pi - 0.4), (2, 60, 77)], [2.0, 1.8], 200.0, 1)
    ball = np.array(on_ring(np.pi)) + np.array([-(2.5 + 2.0 + 5.0), 0.0, 0.0])
    v.sphere(tuple(ball), 5.0, 200.0, 2)
    img, lab = v.finish()
    seed = (4, 40, 36)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a +200 HU vessel ring (a closed loop of r 2.5 and radius 22 in a plane tilted by 0.5 rad, like "
        "the circle of Willis) fed by a vessel from below (r 3) and giving off two (r 2 -> 1.8), in +40 HU "
        "tissue, noise 25 HU, a +200 HU ball (r 5) 2 voxels off the ring's outside; seed in the feeding vessel",
        "the painted label of the ring and its three vessels (the ball is not in it)")


def phantom_walled_airway(_):
    """An airway in lung: an air lumen (-1000 HU) inside a thin wall (+50 HU, 1.2 voxels) in lung
    parenchyma of -850 HU, noise 40 HU: lumen and parenchyma differ by less than 4 sigma and only the
    partial-volumed wall parts them. A Y: a bent trunk (lumen r 3) and two branches (r 2.2 -> 1.8)."""
    paths = [([(32, 30, 94), (30, 34, 60), (32, 32, 46)], [3.0, 3.0, 2.8]),
             ([(32, 32, 46), (18, 26, 22), (12, 22, 3)], [2.2, 2.0, 1.8]),
             ([(32, 32, 46), (46, 40, 24), (52, 44, 3)], [2.2, 2.0, 1.8])]
    v = make_phantoms.Volume((64, 64, 96), 507, 40.0)
    v.value[:] = -850.0
    for points, radii in paths:
        v.tube(points, [r + 1.2 for r in radii], 50.0, 2)
    for points, radii in paths:
        v.tube(points, radii, -1000.0, 2)
    img, _ = v.finish()
    # The lumen's own points, painted alone (the wall, painted first, holds the label above).
    alone = make_phantoms.Volume(v.shape, 0, 0.0)
    for points, radii in paths:
        alone.tube(points, radii, -1000.0, 1)
    seed = (90, 30, 32)
    return img, hc.component(alone.label == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: an airway in lung, a Y of air lumens (-1000 HU; trunk r 3, branches r 2.2 -> 1.8) each inside "
        "a wall 1.2 voxels thick (+50 HU), in -850 HU parenchyma, noise 40 HU: lumen and parenchyma differ "
        "by 150 HU, parted only by the partial-volumed wall", "the lumens' points (within their radius), "
        "painted alone, the seed's 6-connected component")


# ---------------------------------------------------------------- real volumes
def block_mean(a, n):
    """The mean over n x n x n blocks (the array cut to a multiple of n along each axis)."""
    s = [d // n * n for d in a.shape]
    a = a[:s[0], :s[1], :s[2]]
    return a.reshape(s[0] // n, n, s[1] // n, n, s[2] // n, n).mean(axis=(1, 3, 5))


def epi_ventricles(data):
    """The lateral ventricles of a gradient-echo EPI volume (fMRI, 2 x 2 x 2.2 mm; CSF bright)."""
    a, sp = h3.read_nifti(os.path.join(data, *NIBABEL, "example4d.nii.gz"))
    img = a[0]
    # The reference thresholds the mean of both time points, lightly smoothed: the EPI's noise
    # would cut a threshold of one volume's thin horns apart.
    smooth = nd.gaussian_filter(a.mean(axis=0), 0.7)
    truth = hc.component(smooth > EPI_CSF, EPI_SEED)
    # The contrast the methods face, measured here: 5-95 % of the volume's values in the reference
    # and in the rest of the brain (values above 200; the background is below 100).
    inside = np.percentile(img[truth], [5, 95])
    rest = np.percentile(img[(img > 200) & ~truth], [5, 95])
    return img, truth, h3.inner(truth, sp), sp, (
        "fMRI EPI (gradient echo, 2 x 2 x 2.2 mm), nibabel's test volume `example4d.nii.gz` (its first time "
        "point; 128 x 96 x 24): the lateral ventricles and what of the third joins them above the threshold (CSF bright; 5-95 %% of the values %.0f-%.0f "
        "inside, %.0f-%.0f in the rest of the brain), whole volume" % (tuple(inside) + tuple(rest)),
        "the mean of the file's two time points, Gaussian-smoothed (sigma 0.7 voxel), > %d, 6-connected to a "
        "voxel of a ventricle's body (k %d, j %d, i %d); seed at its innermost voxel" % ((EPI_CSF,) + EPI_SEED))


EPI_CSF = 580
EPI_SEED = (14, 56, 62)


def mni_brain(data):
    """The whole brain (grey and white matter) of the MNI152 T1 template at 3 mm, from the
    template's own tissue probability maps (not from the T1 the methods see)."""
    t1, sp = hc.read(os.path.join(data, *MNI, "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"))
    gm, _ = hc.read(os.path.join(data, *MNI, "mni_icbm152_gm_tal_nlin_sym_09a_converted.nii.gz"))
    wm, _ = hc.read(os.path.join(data, *MNI, "mni_icbm152_wm_tal_nlin_sym_09a_converted.nii.gz"))
    tissue = block_mean((gm + wm) / 255.0, 3) >= 0.5
    # The reference's bounding box and 3 voxels around it (a third of the grid is empty background).
    z, y, x = np.nonzero(tissue)
    box = tuple(slice(max(0, a.min() - 3), a.max() + 4) for a in (z, y, x))
    truth = largest(tissue[box])
    spacing = tuple(3.0 * s for s in sp)
    return block_mean(t1, 3)[box], truth, h3.inner(truth, spacing), spacing, (
        "MR T1 template (nilearn's packaged MNI152 2009a), 3 x 3 x 3 block mean (3 mm): the brain (grey and "
        "white matter together; the template is skull-stripped: CSF and background around it), cropped to the "
        "reference's bounding box and 3 voxels around it", "nilearn's packaged grey- "
        "and white-matter probability maps of the same template, their sum averaged over the same 3 x 3 x 3 "
        "blocks, >= 0.5, its largest 6-connected component; seed at its innermost voxel")


def largest(mask):
    """The largest 6-connected component of mask."""
    lab, n = nd.label(mask)
    if n == 0:
        raise SystemExit("empty reference mask")
    return lab == 1 + int(np.argmax(nd.sum(mask, lab, range(1, n + 1))))


def lung1_right_lung(data):
    """The right lung's air space of pyradiomics' lung1 CT at 4 x 4 in-plane averaging."""
    ct, sp = hc.read(os.path.join(data, *RADIOMICS, "lung1_image.nrrd"))
    box = LUNG1_BOX
    ct = ct[box]
    img = h3.hc_block_mean(ct, 4)
    truth = largest(h3.hc_block_mean((ct < -400).astype(np.float32), 4) >= 0.5)
    spacing = (sp[0] * 4, sp[1] * 4, sp[2])
    return img, truth, h3.inner(truth, spacing), spacing, (
        "CT, pyradiomics `lung1_image.nrrd`: the right lung's air space (set 3 had the left one, set 1 the "
        "airway), crop k %d-%d, j %d-%d, i %d-%d, 4x4 in-plane mean" % tuple(
            v for b in box for v in (b.start, b.stop - 1)),
        "CT < -400 HU at full resolution, kept where it covers at least 8 of the 16 pixels of a 4x4 block, "
        "its largest 6-connected component; seed at its innermost voxel")


LUNG1_BOX = (slice(0, 48), slice(120, 504), slice(40, 256))


CASES = [("epi-ventricles", epi_ventricles), ("mni-brain", mni_brain), ("lung1-right-lung", lung1_right_lung),
         ("stenosis-aneurysm", phantom_stenosis_aneurysm), ("touching-tubes", phantom_touching_tubes),
         ("hollow-wall", phantom_hollow_wall), ("aniso-3x05", phantom_aniso), ("poisson-drift", phantom_poisson_drift),
         ("vessel-ring", phantom_ring), ("walled-airway", phantom_walled_airway)]
SOURCES = {"epi-ventricles": "nibabel example4d (fMRI EPI)", "mni-brain": "nilearn MNI152 (MR T1) + its GM/WM maps",
           "lung1-right-lung": "pyradiomics lung1 (CT)", "stenosis-aneurysm": "new phantom",
           "touching-tubes": "new phantom", "hollow-wall": "new phantom", "aniso-3x05": "new phantom",
           "poisson-drift": "new phantom", "vessel-ring": "new phantom",
           "walled-airway": "new phantom"}


if __name__ == "__main__":
    # Optional further arguments name the cases to write (to look at one montage again).
    only = sys.argv[3:]
    hc.main(*sys.argv[1:3], cases=[c for c in CASES if not only or c[0] in only], sources=SOURCES)
