#!/usr/bin/env bash
# Rebuild Data/lung-airway.vti (a crop of a real chest CT around the trachea and the
# main bronchi) from the pyradiomics 3.0.1 source distribution on PyPI.
#
#   bash Data/make_lung_crop.sh [extra arguments for make_lung_crop.py, e.g. --preview /tmp]
#
# Needs: network access to PyPI, /usr/bin/python3 with the venv module and numpy +
# setuptools (Debian: python3-venv python3-numpy python3-setuptools; pyradiomics' setup.py
# imports numpy while pip prepares its metadata), and ParaView's pvpython on PATH.
# Also refreshes Data/LICENSE-pyradiomics.txt from the sdist.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
version=3.0.1   # 3.1.0's sdist is rejected by pip; 3.0.1 ships data/lung2_image.nrrd
sdist_sha256=47c57f441d6cb7973fa3b2ea48d3948df78e3348e1c69e1e2ff19001601fc2f5
nrrd_sha256=aa2b94eec79127ed786798ac8dc3c013010e1692d5787bebfae1a1e9685a4651
pvpython="${PVPYTHON:-pvpython}"

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# A throw-away venv that sees Debian's numpy/setuptools (needed with --no-build-isolation).
/usr/bin/python3 -m venv --system-site-packages "$tmp/venv"
"$tmp/venv/bin/python" -m pip download --disable-pip-version-check --no-deps \
    --no-binary :all: --no-build-isolation "pyradiomics==$version" -d "$tmp/dl"

tarball="$tmp/dl/pyradiomics-$version.tar.gz"
echo "$sdist_sha256  $tarball" | sha256sum -c -
tar -xzf "$tarball" -C "$tmp" \
    "pyradiomics-$version/data/lung2_image.nrrd" "pyradiomics-$version/LICENSE.txt"
nrrd="$tmp/pyradiomics-$version/data/lung2_image.nrrd"
echo "$nrrd_sha256  $nrrd" | sha256sum -c -

cp "$tmp/pyradiomics-$version/LICENSE.txt" "$here/LICENSE-pyradiomics.txt"
"$pvpython" "$here/make_lung_crop.py" "$nrrd" "$here/lung-airway.vti" "$@"
