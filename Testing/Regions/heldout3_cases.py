"""The third held-out set (HELDOUT-3) of Testing/Regions/evaluate_heldout.py --set 3: volumes,
reference masks, seeds, geodesic distances and a montage of each, written with heldout_cases.py's
code (run in the evaluation's venv: numpy, scipy, SimpleITK, scikit-image).

    BUILD/heldout-venv/bin/python Testing/Regions/heldout3_cases.py DATA_DIR WORK_DIR

Every structure here is new to the project: none of these structures, phantom generators or
random seeds appears in make_phantoms.py, benchmark_regions.py, heldout_cases.py or
heldout2_cases.py (the tuning cases, including the first two held-out sets, which have been
looked at), and only two volumes do (pyradiomics' brain1 and lung1, for other structures). Real
data: dipy's packaged `aniso_vox.nii.gz` (a diffusion MR b0 volume, 4 x 4 x 5 mm, never used), the MNI152 template's third ventricle and a frontal white-matter block whose
reference is nilearn's packaged white-matter probability map (the earlier sets used a lateral
and the fourth ventricle), a lateral ventricle of pyradiomics' brain1 (its tumour was used) and
the left lung of pyradiomics' lung1 (its airways and tumour were used). Phantoms: generators
not used before (an aneurysm on a bent vessel, Rician noise on a magnitude image, a random
asymmetric tree of curved tapering branches, a low-contrast tube imaged with 5 mm slices, a
blurred stenosis), random seeds 301-305.
"""
import gzip
import os
import struct
import sys

import numpy as np
import scipy.ndimage as nd

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import heldout_cases as hc  # noqa: E402
import make_phantoms  # noqa: E402

RADIOMICS = ("pyradiomics-3.0.1", "data")
MNI = ("nilearn", "datasets", "data")
DIPY = ("dipy", "data", "files")


def read_nifti(path):
    """(array z, y, x as float32, spacing x, y, z) of a NIfTI-1 file, read from its header
    directly: SimpleITK refuses some of dipy's files (their direction cosines are not orthonormal),
    and only the voxels and their spacing matter here."""
    with (gzip.open if path.endswith(".gz") else open)(path, "rb") as f:
        raw = f.read()
    if struct.unpack("<i", raw[:4])[0] != 348:
        raise SystemExit("%s: not a little-endian NIfTI-1 file" % path)
    dim = struct.unpack("<8h", raw[40:56])
    code = struct.unpack("<h", raw[70:72])[0]
    pixdim = struct.unpack("<8f", raw[76:108])
    offset = int(struct.unpack("<f", raw[108:112])[0])
    slope, inter = struct.unpack("<2f", raw[112:120])
    types = {2: np.uint8, 4: np.int16, 8: np.int32, 16: np.float32, 64: np.float64, 512: np.uint16}
    shape = dim[1:1 + dim[0]]
    a = np.frombuffer(raw, types[code], int(np.prod(shape)), offset).reshape(shape[::-1]).astype(np.float32)
    if slope not in (0.0, 1.0) or inter != 0.0:
        a = a * (slope or 1.0) + inter
    return a, tuple(float(v) for v in pixdim[1:4])


def inner(mask, spacing):
    """The voxel of mask farthest from its boundary, the crop's faces counting as boundary
    (heldout_cases.deepest measures only to the mask's own edges, so a structure cut by the crop
    gets its seed on the cut face); distances in mm (spacing x, y, z)."""
    d = nd.distance_transform_edt(np.pad(mask, 1), sampling=spacing[::-1])[1:-1, 1:-1, 1:-1]
    return tuple(int(v) for v in np.unravel_index(np.argmax(d), d.shape))


def darkest(img, centre, half):
    """The voxel of lowest value in the box of +-half voxels around centre (z, y, x)."""
    box = tuple(slice(c - h, c + h + 1) for c, h in zip(centre, half))
    k = np.unravel_index(np.argmin(img[box]), img[box].shape)
    return tuple(int(b.start + v) for b, v in zip(box, k))


# ---------------------------------------------------------------- real volumes
def dipy_ventricles(data):
    """The lateral ventricles of a diffusion MR b0 volume (CSF bright), 4 x 4 x 5 mm voxels."""
    b0, sp = read_nifti(os.path.join(data, *DIPY, "aniso_vox.nii.gz"))
    box = (slice(10, 18), slice(18, 43), slice(16, 43))
    img = b0[box]
    seed_full = (13, 26, 27)
    truth = hc.component(img > 520, tuple(s - b.start for s, b in zip(seed_full, box)))
    seed = inner(truth, sp)
    return img, hc.component(truth, seed), seed, sp, (
        "diffusion MR b0 (EPI, 4 x 4 x 5 mm), dipy's packaged `aniso_vox.nii.gz`: the lateral ventricles "
        "(CSF bright), crop k 10-17, j 18-42, i 16-42", "b0 > 520 (ventricular CSF 650-1000, white matter "
        "150-400), 6-connected to a voxel in the ventricles' bodies (k 13, j 26, i 27); seed at its innermost voxel")


def mni_third_ventricle(data):
    t1, sp = hc.read(os.path.join(data, *MNI, "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"))
    box = (slice(62, 92), slice(100, 140), slice(88, 109))
    img = t1[box]
    seed_full = darkest(t1, (80, 116, 98), (3, 4, 1))
    truth = hc.component(img < 75, tuple(s - b.start for s, b in zip(seed_full, box)))
    seed = inner(truth, sp)
    return img, hc.component(truth, seed), seed, sp, (
        "MR T1 template (nilearn's packaged MNI152 2009a, 1 mm): the third ventricle, crop k 62-91, "
        "j 100-139, i 88-108", "T1 < 75 in the crop, 6-connected to the darkest voxel of the midline "
        "box k 77-83, j 112-120, i 97-99 (k %d, j %d, i %d); seed at its innermost voxel" % seed_full)


def mni_frontal_wm(data):
    """A block of frontal white matter; the reference comes from the template's own white-matter
    probability map, not from a threshold of the T1 image the methods see."""
    t1, sp = hc.read(os.path.join(data, *MNI, "mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"))
    wm, _ = hc.read(os.path.join(data, *MNI, "mni_icbm152_wm_tal_nlin_sym_09a_converted.nii.gz"))
    box = (slice(90, 140), slice(150, 200), slice(104, 150))
    truth = wm[box] >= 128
    lab, n = nd.label(truth)
    big = 1 + int(np.argmax(nd.sum(truth, lab, range(1, n + 1))))
    seed = inner(lab == big, sp)
    return t1[box], hc.component(truth, seed), seed, sp, (
        "MR T1 template (nilearn's packaged MNI152 2009a, 1 mm): the white matter of one frontal lobe "
        "with its gyral branches, crop k 90-139, j 150-199, i 104-149", "nilearn's packaged white-matter "
        "probability map of the same template >= 128 of 255 (probability 0.5), its largest 6-connected component in the crop; seed "
        "at its innermost voxel")


def brain1_ventricles(data):
    """The lateral ventricles of a contrast T1 brain MR with 6.5 mm slices (CSF dark, little contrast:
    the ventricles' CSF 250-420 against white matter 500-570)."""
    mr, sp = hc.read(os.path.join(data, *RADIOMICS, "brain1_image.nrrd"))
    box = (slice(12, 20), slice(96, 190), slice(96, 150))
    img = mr[box]
    truth = hc.component(img < 420, (15 - 12, 128 - 96, 106 - 96))
    seed = inner(truth, sp)
    return img, truth, seed, sp, (
        "MR (brain, T1 with contrast, 6.5 mm slices), pyradiomics `brain1_image.nrrd`: the lateral "
        "ventricle on the image's left (its tumour was set 1's), crop k 12-19, j 96-189, i 96-149",
        "MR < 420 in the crop (ventricular CSF 250-420, white matter 500-570), 6-connected to a voxel of "
        "that ventricle's body (k 15, j 128, i 106, placed by hand; the septum keeps the other ventricle out); "
        "seed at its innermost voxel")


def lung1_left_lung(data):
    """The left lung's air space at 3 x 3 in-plane averaging (1.7 mm pixels, 5 mm slices)."""
    ct, sp = hc.read(os.path.join(data, *RADIOMICS, "lung1_image.nrrd"))
    box = (slice(0, 48), slice(150, 420), slice(260, 470))
    ct = ct[box]
    img = hc_block_mean(ct, 3)
    truth = hc_block_mean((ct < -500).astype(np.float32), 3) >= 0.5
    lab, n = nd.label(truth)
    big = 1 + int(np.argmax(nd.sum(truth, lab, range(1, n + 1))))
    seed = inner(lab == big, (sp[0] * 3, sp[1] * 3, sp[2]))
    return img, hc.component(truth, seed), seed, (sp[0] * 3, sp[1] * 3, sp[2]), (
        "CT, pyradiomics `lung1_image.nrrd`: the left lung's air space, crop k 0-47, j 150-419, i 260-469, "
        "3x3 in-plane mean (1.7 mm pixels, 5 mm slices)", "CT < -500 HU at full resolution, kept where it "
        "covers at least 5 of the 9 pixels of a 3x3 block, its largest 6-connected component; seed at its "
        "innermost voxel")


def hc_block_mean(a, f):
    """Mean over f x f in-plane blocks of a (z, y, x) array (the trailing rows/columns dropped)."""
    ny, nx = a.shape[1] // f * f, a.shape[2] // f * f
    return a[:, :ny, :nx].reshape(a.shape[0], ny // f, f, nx // f, f).mean(axis=(2, 4))


# ---------------------------------------------------------------- new phantoms
def phantom_aneurysm(_):
    """A bent +250 HU vessel with a saccular aneurysm (a sphere on a short neck) at its bend, and
    a second vessel 6 voxels from the sac."""
    v = make_phantoms.Volume((72, 64, 88), 301, 30.0)
    v.tube([(14, 32, 2), (30, 32, 44), (58, 30, 85)], [3.5, 3.0, 2.5], 250.0, 1)
    v.tube([(30, 32, 44), (40, 32, 44)], [2.0, 2.0], 250.0, 1)  # the neck
    v.sphere((46, 32, 44), 7.0, 250.0, 1)
    v.tube([(62, 10, 2), (62, 54, 85)], [2.5, 2.5], 250.0, 2)
    img, lab = v.finish()
    seed = (6, 32, 16)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a bent +250 HU vessel (r 3.5 -> 2.5) with a saccular aneurysm (r 7 on a neck of r 2) at "
        "its bend, in +40 HU tissue, noise 30 HU, a second vessel 6 voxels from the sac; seed at the "
        "vessel's lower end", "the painted label (vessel, neck and sac)")


def phantom_rician(_):
    """A bright Y of tubes in a magnitude MR image: signal 1 in the tubes, 0.35 around, complex
    Gaussian noise of sigma 0.2 on both channels, then the magnitude (Rician noise: the dark
    background is biased up and skewed)."""
    v = make_phantoms.Volume((64, 64, 80), 302, 0.0)
    v.value[:] = 0.0
    v.tube([(32, 32, 2), (32, 30, 40)], [4.5, 4.0], 100.0, 1)
    v.tube([(32, 30, 40), (16, 24, 77)], [3.5, 2.5], 100.0, 1)
    v.tube([(32, 30, 40), (50, 40, 77)], [3.5, 2.5], 100.0, 1)
    img, lab = v.finish()
    rng = np.random.default_rng(302)
    signal = 0.35 + 0.65 * img / 100.0
    img = np.hypot(signal + rng.normal(0.0, 0.2, signal.shape), rng.normal(0.0, 0.2, signal.shape))
    seed = (6, 32, 32)
    return (100.0 * img).astype(np.float32), hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a Y of tubes (trunk r 4.5, branches r 3.5 -> 2.5) in a magnitude image with Rician noise "
        "(signal 100 in the tubes, 35 around, complex noise sigma 20 per channel: SNR 1.75 at the "
        "background)", "the painted label")


def random_tree(v, rng, root, direction, length, radius, levels, hu):
    """Each branch is a curved tube (its midpoint pushed sideways by up to a fifth of its length)
    tapering to 0.75 x its radius, ending in two children of unequal size: radii 0.8 and 0.6 x, lengths
    0.85 and 0.6 x, turned by random angles of 0.35-0.8 rad about a random axis."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    side = np.cross(d, rng.normal(size=3))
    side /= np.linalg.norm(side)
    mid = np.asarray(root, float) + 0.5 * length * d + rng.uniform(-0.2, 0.2) * length * side
    end = np.asarray(root, float) + length * d
    v.tube([tuple(root), tuple(mid), tuple(end)], [radius, 0.87 * radius, 0.75 * radius], hu, 1)
    if levels <= 1:
        return
    axis = np.cross(d, rng.normal(size=3))
    axis /= np.linalg.norm(axis)
    for scale, lscale, sign in ((0.8, 0.85, 1.0), (0.6, 0.6, -1.0)):
        a = sign * rng.uniform(0.35, 0.8)
        child = np.cos(a) * d + np.sin(a) * axis
        random_tree(v, rng, end, child, lscale * length, scale * 0.75 * radius, levels - 1, hu)


def phantom_random_tree(_):
    v = make_phantoms.Volume((72, 72, 100), 303, 20.0)
    random_tree(v, np.random.default_rng(303), (36, 36, 98), (0, 0, -1), 32, 5.5, 4, -900.0)
    img, lab = v.finish()
    seed = (93, 36, 36)
    return img, hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: an asymmetric air tree of 4 levels (15 curved branches; at each bifurcation a major child "
        "0.6 x and a minor child 0.45 x the parent's radius, 0.85 x and 0.6 x its length, random angles; "
        "r 5.5 -> under 1) in +40 HU tissue, noise 20 HU", "the painted label's 6-connected component of the seed "
        "(branch tips thinner than a voxel that lose touch drop out: 14 of its 4014 points)")


def phantom_low_contrast_5mm(_):
    """A curved +70 HU tube (contrast 30 over noise 25 after slicing) imaged with 5 mm slices: made at 1 mm,
    averaged 5 slices at a time, then noise; a +70 HU blob touches the tube's far end."""
    v = make_phantoms.Volume((64, 64, 150), 304, 0.0)
    v.tube([(18, 30, 148), (30, 22, 100), (44, 36, 50), (40, 48, 2)], [6.0, 5.5, 4.5, 4.0], 70.0, 1)
    v.sphere((52, 52, 20), 9.0, 70.0, 2)
    img, lab = v.finish()
    nz = img.shape[0] // 5
    img = img.reshape(nz, 5, 64, 64).mean(axis=1)
    img = (img + np.random.default_rng(304).normal(0.0, 25.0, img.shape)).astype(np.float32)
    truth = (lab == 1).reshape(nz, 5, 64, 64).mean(axis=1) >= 0.5
    seed = (nz - 2, 30, 18)
    return img, hc.component(truth, seed), seed, (1.0, 1.0, 5.0), (
        "phantom: low contrast with 5 mm slices: a curved +70 HU tube (r 6 -> 4, 150 mm long) in +40 HU "
        "tissue, built at 1 mm, averaged over 5 slices, then noise 25 HU (contrast 1.2 sigma: the "
        "intensities overlap), a same-value blob touching its far end", "the painted label averaged the same "
        "way, kept where at least half of the slice is inside")


def phantom_stenosis(_):
    """A vessel that narrows to r 1.2 over 10 voxels and widens again, blurred by a Gaussian of sigma
    1.2 voxels (the scanner's point spread) before the noise."""
    v = make_phantoms.Volume((56, 56, 110), 305, 0.0)
    v.tube([(28, 28, 2), (28, 28, 45), (29, 28, 50), (30, 28, 55), (31, 28, 60), (33, 30, 107)],
           [4.0, 4.0, 1.2, 1.2, 4.0, 3.5], 300.0, 1)
    v.tube([(10, 20, 2), (10, 44, 107)], [3.0, 3.0], 300.0, 2)
    img, lab = v.finish()
    img = nd.gaussian_filter(img, 1.2) + np.random.default_rng(305).normal(0.0, 25.0, img.shape)
    seed = (8, 28, 28)
    return img.astype(np.float32), hc.component(lab == 1, seed), seed, (1.0, 1.0, 1.0), (
        "phantom: a +300 HU vessel (r 4) with a stenosis to r 1.2 over 10 voxels halfway, blurred by a "
        "Gaussian of sigma 1.2 voxels, then noise 25 HU, a parallel vessel beside it; seed below the "
        "stenosis", "the painted label")


CASES = [("dipy-b0-ventricles", dipy_ventricles), ("mni-3rd-ventricle", mni_third_ventricle),
         ("mni-frontal-wm", mni_frontal_wm), ("brain1-ventricles", brain1_ventricles),
         ("lung1-left-lung", lung1_left_lung), ("aneurysm", phantom_aneurysm), ("rician", phantom_rician),
         ("random-tree", phantom_random_tree), ("low-contrast-5mm", phantom_low_contrast_5mm),
         ("stenosis", phantom_stenosis)]
SOURCES = {"dipy-b0-ventricles": "dipy aniso_vox (diffusion MR b0)", "mni-3rd-ventricle": "nilearn MNI152 (MR T1)",
           "mni-frontal-wm": "nilearn MNI152 (MR T1) + its WM map", "brain1-ventricles": "pyradiomics brain1 (MR)",
           "lung1-left-lung": "pyradiomics lung1 (CT)", "aneurysm": "new phantom", "rician": "new phantom",
           "random-tree": "new phantom", "low-contrast-5mm": "new phantom", "stenosis": "new phantom"}


if __name__ == "__main__":
    hc.main(*sys.argv[1:3], cases=CASES, sources=SOURCES)
