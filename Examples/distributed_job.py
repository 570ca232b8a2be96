"""The main job on several MPI ranks: each rank solves its piece of the real CT.

    mpirun -np 2 pvbatch Examples/distributed_job.py [--plugin PATH] [--output FILE.pvti]

pvbatch runs this script on rank 0 and the pipeline on every rank: the reader gives each rank
a piece of Data/lung-airway.vti, Light Diffusion iterates every piece and exchanges ghost
layers with the neighbouring ranks (the result equals the serial one; see the MPI tests), and
the parallel writer stores one file per piece plus a .pvti that ParaView opens as one image.
Printed: the ranks used, the solve, and the fluence range over all ranks.
"""
import argparse
import os
import sys

from paraview.simple import *  # noqa: F401,F403

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import main_job  # noqa: E402  (the CT recipe and the plugin loader)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", default=main_job.default_plugin())
    parser.add_argument("--data", default=os.path.join(main_job.ROOT, "Data", "lung-airway.vti"))
    parser.add_argument("--seed", type=float, nargs=3, default=[-9.9, -174.9, -65.0])
    parser.add_argument("--output", default=os.path.join(main_job.ROOT, "out", "distributed",
                                                         "fluence.pvti"))
    args = parser.parse_args()
    main_job.load_plugin(args.plugin)
    volume = XMLImageDataReader(FileName=[args.data])
    light = main_job.light_diffusion(volume, args.seed)
    light.ComputeIrradiance = 0
    light.UpdatePipeline()
    fd = light.FieldData
    ranks = fd["LightDiffusionRanks"].GetRange()[0] if "LightDiffusionRanks" in fd.keys() else 1
    print("Light Diffusion on %d rank(s): %d CG iterations, relative residual %.2g, %.1f s; "
          "fluence %.3g .. %.3g over all ranks" % (
              ranks, fd["LightDiffusionIterations"].GetRange()[0],
              fd["LightDiffusionRelativeChange"].GetRange()[0],
              fd["LightDiffusionWallTime"].GetRange()[1],
              *light.PointData["Fluence"].GetRange()))
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    SaveData(args.output, proxy=light, PointDataArrays=["Fluence"], DataMode="Binary",
             CompressorType="ZLib")
    print("wrote", args.output)


if __name__ == "__main__":
    main()
