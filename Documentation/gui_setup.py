# Run by Documentation/gui-screenshot.sh inside the ParaView GUI (paraview --script=...):
# the main job's filter with the CT recipe (Examples/main_job.py), shown as the panel's defaults
# show it (a Volume of Brightness, one seed), selected so that its panel shows.
import os
import sys
from paraview.simple import *  # noqa: F401,F403

root = os.environ["LD_ROOT"]
sys.path.insert(0, os.path.join(root, "Examples"))
import main_job  # noqa: E402

main_job.load_plugin(main_job.default_plugin())
volume = XMLImageDataReader(FileName=[os.path.join(root, "Data/lung-airway.vti")])
light = main_job.light_diffusion(volume, [-9.9, -174.9, -65.0])
view = GetActiveViewOrCreate("RenderView")
Show(light, view)
view.CameraPosition = [-10.0, -700.0, -145.0]
view.CameraFocalPoint = [-10.0, -125.0, -145.0]
view.CameraViewUp = [0.0, 0.0, 1.0]
SetActiveSource(light)
Render(view)
