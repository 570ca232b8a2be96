# Run by Documentation/gui-screenshot.sh inside the ParaView GUI (paraview --script=...):
# the main job's pipeline, with the Light Diffusion filter selected so that its panel shows.
import os
from paraview.simple import *  # noqa: F401,F403

root = os.environ["LD_ROOT"]
LoadPlugin(os.path.join(root, "build/lib/paraview-5.11/plugins/LightDiffusion/LightDiffusion.so"),
           remote=False, ns=globals())
volume = XMLImageDataReader(FileName=[os.path.join(root, "Data/lung-airway.vti")])
light = LightDiffusion(Input=volume)
light.Scalars = ["POINTS", "CT"]
light.SeedType.Center = [-9.9, -174.9, -65.0]
light.SeedType.NumberOfPoints = 1
light.SeedType.Radius = 0.0
light.SourceRadius = 3.0
light.AbsorptionMode = "Transfer Function"
light.AbsorptionTransferFunction = [-1100, 1e-4, -600, 1e-4, -300, 0.3, 3000, 0.3]
light.Solver = "Steady State"
view = GetActiveViewOrCreate("RenderView")
display = Show(light, view)
display.SetRepresentationType("Volume")
ColorBy(display, ("POINTS", "Fluence"))
GetColorTransferFunction("Fluence").ApplyPreset("Inferno (matplotlib)", True)
GetColorTransferFunction("Fluence").RescaleTransferFunction(0.0, 0.05)
view.CameraPosition = [-10.0, -700.0, -145.0]
view.CameraFocalPoint = [-10.0, -125.0, -145.0]
view.CameraViewUp = [0.0, 0.0, 1.0]
SetActiveSource(light)
Render(view)
