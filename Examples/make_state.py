"""Writes Examples/light-diffusion.pvsm: the main job's pipeline as a ParaView state.

    pvpython Examples/make_state.py [--plugin PATH]

Open it in the ParaView GUI (File > Load State, after loading the plugin) from the repository
root, or choose "Search files under specified directory" and pick the repository's Data/.
The pipeline: the real CT, Light Diffusion at the top of the trachea (the CT recipe, steady
state), shown as a volume rendering of the fluence over a CT slice; the filter's panel is
ready to play with.
"""
import argparse
import os
import sys

from paraview.simple import *  # noqa: F401,F403

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import main_job  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plugin", default=main_job.default_plugin())
    parser.add_argument("--output", default=os.path.join(HERE, "light-diffusion.pvsm"))
    args = parser.parse_args()
    main_job.load_plugin(args.plugin)
    # Relative path: the state opens from the repository root, or with a data directory.
    volume = XMLImageDataReader(registrationName="lung-airway.vti", FileName=["Data/lung-airway.vti"])
    light = main_job.light_diffusion(volume, [-9.9, -174.9, -65.0])
    RenameSource("Light Diffusion", light)
    view = GetActiveViewOrCreate("RenderView")
    main_job.show_ct_slice(volume, view, -126.0)
    main_job.show_volume(light, view, "Fluence", "Inferno (matplotlib)", (0.0, 0.05))
    SetActiveSource(light)
    view.CameraPosition = [-10.0, -700.0, -145.0]
    view.CameraFocalPoint = [-10.0, -125.0, -145.0]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraParallelProjection = 1
    view.CameraParallelScale = 95.0
    SaveState(args.output)
    print("wrote", args.output)


if __name__ == "__main__":
    os.chdir(ROOT)
    main()
