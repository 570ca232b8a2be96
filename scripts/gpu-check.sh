#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The OpenCL backend on an NVIDIA GPU where nothing can be installed: ldGpuCheck (linked only
# with the VTK-free core, libOpenCL and a static C++ runtime) against the C++ reference, then
# step timings at 128^3, 256^3 and 512^3 with the device's copy bandwidth.
#
#   scripts/gpu-check.sh prepare        here: builds ldGpuCheck and copies it and the ICD
#                                       loader (ocl-icd's libOpenCL.so.1) into build/gpu-check
#   scripts/gpu-check.sh run [OUTDIR]   on the GPU machine, over a copy of the working tree that
#                                       carries build/gpu-check: registers the NVIDIA driver's
#                                       OpenCL library (libnvidia-opencl.so.1) in an ICD file of
#                                       its own (OCL_ICD_VENDORS), runs the check, and writes
#                                       gpu-check.{md,csv,log}, step-kernels.txt and
#                                       nvidia-smi.txt to OUTDIR (default $OUT, else build/gpu-check/out)
#
# A dry run here on PoCL: GPU_CHECK_ICD=libpocl.so.2 GPU_CHECK_DEVICE=pthread
# GPU_CHECK_SIZES=32 scripts/gpu-check.sh run /tmp/gpu-check (the defaults are the NVIDIA ones).
# The run stays under 8 minutes: the check's own time budget stops the timings after 300 s and a
# timeout ends it at 450 s. Its exit status is ldGpuCheck's (1: an accuracy check failed).
set -uo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
carried="$root/build/gpu-check"

prepare() {
  set -e
  cmake --build "$root/build" --target ldGpuCheck
  mkdir -p "$carried"
  cp "$root/build/bin/ldGpuCheck" "$carried/"
  local loader
  loader="$(ldconfig -p | awk '/libOpenCL\.so\.1 .*x86-64/ {print $NF; exit}')"
  if [ -z "$loader" ]; then
    echo "no libOpenCL.so.1 (ocl-icd) here to carry: install ocl-icd-libopencl1" >&2
    exit 1
  fi
  cp -L "$loader" "$carried/libOpenCL.so.1"
  du -sh "$carried"
  echo "ready: call the device tool with carry [\"build/gpu-check\"] and the command"
  echo "  bash scripts/gpu-check.sh run"
}

run() {
  local out="${1:-${OUT:-$carried/out}}"
  mkdir -p "$out"
  if [ ! -x "$carried/ldGpuCheck" ] || [ ! -e "$carried/libOpenCL.so.1" ]; then
    echo "build/gpu-check is incomplete: run 'scripts/gpu-check.sh prepare' first and carry it" | tee "$out/gpu-check.log"
    return 1
  fi
  nvidia-smi > "$out/nvidia-smi.txt" 2>&1 || true
  # The driver's OpenCL library: where the loader's cache or the usual folders have it.
  local lib
  local name="${GPU_CHECK_ICD:-libnvidia-opencl.so.1}"
  lib="$(ldconfig -p 2>/dev/null | awk -v n="$name" '$1 == n {print $NF; exit}')"
  if [ -z "$lib" ]; then
    lib="$(find /usr/local/nvidia /usr/lib /usr/lib64 -name "$name" 2>/dev/null | head -1)"
  fi
  if [ -z "$lib" ]; then
    echo "$name not found (ldconfig -p, /usr/local/nvidia, /usr/lib*)" | tee "$out/gpu-check.log"
    return 1
  fi
  local icd
  icd="$(mktemp -d)"
  echo "$lib" > "$icd/nvidia.icd"
  export OCL_ICD_VENDORS="$icd"
  export LD_LIBRARY_PATH="$carried:$(dirname "$lib")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  export LD_STEP_KERNEL_CACHE="$out/step-kernels.txt"
  echo "ICD: $lib; loader: $carried/libOpenCL.so.1" | tee "$out/gpu-check.log"
  timeout 450 "$carried/ldGpuCheck" --device "${GPU_CHECK_DEVICE:-NVIDIA}" \
    --kernels automatic,split,points --sizes "${GPU_CHECK_SIZES:-128,256,512}" --budget 300 \
    --out "$out" 2>&1 | tee -a "$out/gpu-check.log"
  return "${PIPESTATUS[0]}"
}

case "${1:-}" in
  prepare) prepare ;;
  run) shift; run "$@" ;;
  *) sed -n '3,17p' "$0" | sed 's/^# \?//'; exit 2 ;;
esac
