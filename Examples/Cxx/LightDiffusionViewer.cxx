// SPDX-License-Identifier: BSD-3-Clause
// A VTK application (no ParaView): reads a volume, injects light at a seed with the Light
// Diffusion filter, and volume-renders the fluence over the CT to a PNG.
//
//   LightDiffusionViewer VOLUME.vti X Y Z OUTPUT.png [ARRAY]
//
// Example: LightDiffusionViewer Data/lung-airway.vti -9.9 -174.9 -65 out/viewer.png CT
#include "LightDiffusionCTRecipe.h"
#include "vtkLightDiffusion.h"

#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkDataArray.h>
#include <vtkDataObject.h>
#include <vtkFieldData.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartVolumeMapper.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>
#include <vtkXMLImageDataReader.h>

#include <cstdio>
#include <cstdlib>

int main(int argc, char* argv[])
{
  if (argc < 6)
  {
    std::fprintf(stderr, "usage: %s VOLUME.vti X Y Z OUTPUT.png [ARRAY]\n", argv[0]);
    return 2;
  }
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(argv[1]);
  vtkNew<vtkPoints> seed;
  seed->InsertNextPoint(std::atof(argv[2]), std::atof(argv[3]), std::atof(argv[4]));
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(seed);

  // The README's CT recipe, solved to the steady state.
  vtkNew<vtkLightDiffusion> light;
  light->SetInputConnection(reader->GetOutputPort());
  light->SetSourceData(seeds);
  if (argc > 6)
  {
    light->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, argv[6]);
  }
  ldexample::ApplyCTRecipe(light);
  light->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
  light->SetConvergenceTolerance(1e-6);
  light->SetComputeIrradiance(false);
  light->Update();
  vtkImageData* out = light->GetOutput();
  vtkDataArray* phi = out->GetPointData()->GetArray("Fluence");
  if (!phi)
  {
    std::fprintf(stderr, "the filter produced no fluence (see the error above)\n");
    return 1;
  }
  const double top = phi->GetRange()[1];
  std::printf("%d iterations on %s, %.2f s, max fluence %g\n", light->GetLastIterations(),
    light->GetLastDevice(), light->GetLastWallTime(), top);

  vtkNew<vtkSmartVolumeMapper> mapper;
  mapper->SetInputData(out);
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectScalarArray("Fluence");
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.0, 0.0, 0.0);
  color->AddRGBPoint(0.003 * top, 0.5, 0.0, 0.6);
  color->AddRGBPoint(0.03 * top, 1.0, 0.4, 0.0);
  color->AddRGBPoint(0.3 * top, 1.0, 1.0, 0.7);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(0.001 * top, 0.0);
  opacity->AddPoint(0.01 * top, 0.2);
  opacity->AddPoint(top, 0.9);
  vtkSmartPointer<vtkRenderer> renderer = ldexample::VolumeRenderer(mapper, color, opacity);
  renderer->SetBackground(0.0, 0.0, 0.0);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(400, 500);
  window->AddRenderer(renderer);
  double b[6];
  out->GetBounds(b);
  const double c[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(c);
  camera->SetPosition(c[0], c[1] - 500.0, c[2]);
  camera->SetViewUp(0, 0, 1);
  camera->ParallelProjectionOn();
  camera->SetParallelScale(0.55 * (b[5] - b[4]));
  renderer->ResetCameraClippingRange();
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputConnection(grab->GetOutputPort());
  writer->SetFileName(argv[5]);
  writer->Write();
  std::printf("wrote %s\n", argv[5]);
  return 0;
}
