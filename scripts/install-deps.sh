#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds and tests with.
# ParaView's CMake config calls find_dependency for many libraries, so their -dev
# packages are needed even though the project links none of them directly. libhypre-dev
# (hypre) builds ldAnchorBenchmark and its test: the project builds without it.
set -euo pipefail
pkgs=(
  cmake g++ make git
  paraview paraview-dev python3-paraview python3-numpy
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers clinfo
  xvfb xauth libqt5opengl5-dev valgrind openmpi-bin
  qtbase5-dev qttools5-dev libqt5svg5-dev libqt5x11extras5-dev qtxmlpatterns5-dev-tools
  libhdf5-openmpi-dev libnetcdf-dev libgdal-dev libxml2-dev libjsoncpp-dev libglew-dev
  libfreetype-dev libexpat1-dev libtiff-dev libpng-dev libjpeg-dev liblz4-dev liblzma-dev
  libogg-dev libtheora-dev libavcodec-dev libavformat-dev libswscale-dev libpugixml-dev
  libcgns-dev libprotobuf-dev protobuf-compiler libopenmpi-dev libdouble-conversion-dev
  libgl2ps-dev libpython3-dev libutfcpp-dev nlohmann-json3-dev libfmt-dev libcli11-dev
  libhypre-dev
)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages already installed"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q "${missing[@]}"
