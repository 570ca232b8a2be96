"""Makes Data/airway-phantom.vti: a synthetic CT-like airway phantom (int16, "HU").

Run with ParaView's Python (it needs numpy and VTK):  pvpython Data/make_phantom.py
The output is deterministic (fixed random seed) and written in binary (inline) mode with
zlib compression, which Debian 12's VTK reads back (appended mode is not readable there).

Content, in voxel units of a 64 x 64 x 80 grid (spacing 0.8 x 0.8 x 1.25 mm):
  - soft tissue at +40 HU with noise (sigma 20 HU);
  - a Y-shaped airway (-1000 HU): a trachea from the top face down to z = 48, which splits
    into two bronchi running down and outwards to the bottom face;
  - a blood vessel (+250 HU) parallel to the trachea, 3 voxels from its wall, not connected;
  - partial-volume blur (a 3-voxel binomial filter) before the noise.
"""
import os
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOXML import vtkXMLImageDataWriter

NX, NY, NZ = 64, 64, 80
SPACING = (0.8, 0.8, 1.25)


def segment_distance(p, a, b):
    """Distance from points p (..., 3) to the segment [a, b]."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(p - closest, axis=-1)


def blur(v):
    """Separable [1 2 1]/4 filter along each axis (edges replicated)."""
    for axis in range(3):
        pad = [(0, 0)] * 3
        pad[axis] = (1, 1)
        w = np.pad(v, pad, mode="edge")
        sl = lambda s: tuple(slice(s, s + v.shape[axis]) if a == axis else slice(None) for a in range(3))
        v = 0.25 * w[sl(0)] + 0.5 * w[sl(1)] + 0.25 * w[sl(2)]
    return v


def main(path):
    # Index grid, z fastest in memory order (k, j, i) so that x is the fastest VTK axis.
    k, j, i = np.meshgrid(np.arange(NZ), np.arange(NY), np.arange(NX), indexing="ij")
    p = np.stack([i, j, k], axis=-1).astype(float)
    top = (31.5, 31.5, NZ - 1 + 5)
    carina = (31.5, 31.5, 48)
    left = (14, 31.5, -5)
    right = (49, 31.5, -5)
    airway = np.minimum.reduce([
        segment_distance(p, top, carina) / 5.0,
        segment_distance(p, carina, left) / 3.5,
        segment_distance(p, carina, right) / 3.5,
    ]) <= 1.0
    vessel = segment_distance(p, (31.5, 44.0, NZ + 5), (31.5, 44.0, 30)) <= 2.5
    hu = np.full((NZ, NY, NX), 40.0)
    hu[vessel] = 250.0
    hu[airway] = -1000.0
    hu = blur(hu)
    rng = np.random.default_rng(20181101)
    hu += rng.normal(0.0, 20.0, hu.shape)
    hu = np.clip(np.rint(hu), -1024, 3071).astype(np.int16)

    image = vtkImageData()
    image.SetDimensions(NX, NY, NZ)
    image.SetSpacing(*SPACING)
    image.SetOrigin(0.0, 0.0, 0.0)
    array = numpy_to_vtk(hu.ravel(), deep=True)
    array.SetName("CT")
    image.GetPointData().SetScalars(array)
    writer = vtkXMLImageDataWriter()
    writer.SetFileName(path)
    writer.SetInputData(image)
    writer.SetDataModeToBinary()
    writer.SetCompressorTypeToZLib()
    if not writer.Write():
        sys.exit("could not write " + path)
    print("wrote", path, hu.shape[::-1], "HU range", int(hu.min()), int(hu.max()))


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "airway-phantom.vti"))
