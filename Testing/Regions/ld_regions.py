"""Runs the Light Diffusion filter on a phantom from pvpython (a helper for the region tests and
the benchmark; paraview.simple, the same proxies a ParaView user has).

    pvpython Testing/Regions/ld_regions.py PLUGIN JOBS.json RESULTS.json

JOBS.json: a list of {"volume": path, "seeds": [[x,y,z],...], "labels": [..] or null,
"settings": {property: value}, "mask": path.npy or null, "fluence": path.npy (optional), "repeat": n}, or {"export": path.vti, "npy": path.npy} jobs only
(then it writes each file's CT array and RESULTS.json holds the grids). For each job it runs the
filter `repeat` times (after one warm-up run per process, which builds the OpenCL kernels),
records the median time of the filter's Update() (forced to re-execute; the reader is
already up to date), the filter's own LightDiffusionWallTime and the
chosen kappa, and writes the Region array (z, y, x order) to `mask` (DominantSeed with labels).
"""
import json
import statistics
import sys
import time

import numpy as np
from paraview import servermanager
from paraview.simple import *  # noqa: F401,F403
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonCore import vtkIntArray, vtkPoints
from vtkmodules.vtkCommonDataModel import vtkPolyData


def seed_producer(points, labels=None):
    poly = vtkPolyData()
    pts = vtkPoints()
    pts.SetDataTypeToDouble()
    for p in points:
        pts.InsertNextPoint(*p)
    poly.SetPoints(pts)
    if labels is not None:
        a = vtkIntArray()
        a.SetName("SeedLabel")
        for v in labels:
            a.InsertNextValue(int(v))
        poly.GetPointData().AddArray(a)
    producer = TrivialProducer()
    producer.GetClientSideObject().SetOutput(poly)
    return producer


def field(data, name):
    a = data.GetFieldData().GetAbstractArray(name)
    if a is None:
        return None
    return a.GetValue(0) if a.GetNumberOfTuples() == 1 else [a.GetValue(i) for i in range(a.GetNumberOfTuples())]


def run_job(job, readers):
    path = job["volume"]
    if path not in readers:
        readers[path] = XMLImageDataReader(FileName=[path])
        readers[path].UpdatePipeline()
    seeds = seed_producer(job["seeds"], job.get("labels"))
    light = LightDiffusionWithCustomSource(Input=readers[path], SeedSource=seeds)
    light.Scalars = ["POINTS", job.get("array", "CT")]
    if job.get("labels") is not None:
        light.SeedLabelArray = "SeedLabel"
    for k, v in job["settings"].items():
        setattr(light, k, v)
    light.UpdatePipeline()
    times = []
    algorithm = light.GetClientSideObject()  # the vtkLightDiffusion itself (builtin session)
    for _ in range(max(1, job.get("repeat", 1))):
        algorithm.Modified()  # re-execute the filter only (the reader is up to date)
        t0 = time.perf_counter()
        algorithm.Update()
        times.append(time.perf_counter() - t0)
    data = servermanager.Fetch(light)
    out = {"time": statistics.median(times), "times": times,
           "filter_wall_time": field(data, "LightDiffusionWallTime"),
           "kappa": field(data, "LightDiffusionGradientContrast"),
           "label_kappas": field(data, "LightDiffusionLabelGradientContrasts"),
           "label_times": field(data, "LightDiffusionLabelWallTimes"),
           "seed_value": field(data, "LightDiffusionSeedValue"),
           "edge_value": field(data, "LightDiffusionEdgeValue"),
           "noise_gradient": field(data, "LightDiffusionNoiseGradient"),
           "edge_gradient": field(data, "LightDiffusionEdgeGradient"),
           "edge_flow": field(data, "LightDiffusionEdgeFlowFraction"),
           "open_boundary": field(data, "LightDiffusionOpenBoundaryFraction"),
           "advice": field(data, "LightDiffusionRegionAdvice"),
           "evidence": {k: field(data, "LightDiffusion" + k) for k in (
               "DarkFraction", "RegionDiffusion", "MediumFall", "BackgroundFraction",
               "UnlikeBoundaryFraction", "RegionPoints", "RegionRelays")},
           "iterations": field(data, "LightDiffusionIterations"),
           "device": field(data, "LightDiffusionDevice")}
    name = "DominantSeed" if job.get("labels") is not None else "Region"
    dims = data.GetDimensions()
    for key, array in (("mask", name), ("fluence", "Fluence")):
        arr = data.GetPointData().GetArray(array)
        if job.get(key) and arr is not None:
            np.save(job[key], numpy_support.vtk_to_numpy(arr).reshape(dims[2], dims[1], dims[0]))
    Delete(light)
    Delete(seeds)
    return out


def export(job):
    """Writes a point array of a .vti (any VTK-written one) as a (z, y, x) .npy, with its grid."""
    reader = XMLImageDataReader(FileName=[job["export"]])
    data = servermanager.Fetch(reader)
    dims = data.GetDimensions()
    a = numpy_support.vtk_to_numpy(data.GetPointData().GetArray(job.get("array", "CT")))
    np.save(job["npy"], a.reshape(dims[2], dims[1], dims[0]))
    Delete(reader)
    return {"dims": list(dims), "spacing": list(data.GetSpacing()), "origin": list(data.GetOrigin())}


def main(plugin, jobs_path, results_path):
    LoadPlugin(plugin, remote=False, ns=globals())
    with open(jobs_path) as f:
        jobs = json.load(f)
    exports = [export(job) for job in jobs if "export" in job]
    jobs = [job for job in jobs if "export" not in job]
    if exports:
        with open(results_path, "w") as f:
            json.dump(exports, f, indent=1)
        return
    readers = {}
    if jobs:  # warm-up: builds the OpenCL kernels once per process
        run_job(dict(jobs[0], mask=None, repeat=1), readers)
    results = [run_job(job, readers) for job in jobs]
    with open(results_path, "w") as f:
        json.dump(results, f, indent=1)


if __name__ == "__main__":
    main(*sys.argv[1:4])
