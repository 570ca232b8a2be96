// SPDX-License-Identifier: BSD-3-Clause
// (a) Volume rendering of Fluence with vtkSmartVolumeMapper and fixed colour and opacity
// transfer functions (absolute values, so a change of the fluence changes the picture).
#include "ldRenderingTest.h"

#include "vtkColorTransferFunction.h"
#include "vtkImageData.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkSmartVolumeMapper.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

int TestLightDiffusionVolume(int, char*[])
{
  auto light = ldrender::Phantom(0);
  light->SetComputeIrradiance(false);
  light->Update();
  vtkNew<vtkSmartVolumeMapper> mapper;
  mapper->SetInputConnection(light->GetOutputPort());
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectScalarArray("Fluence");
  mapper->SetRequestedRenderModeToRayCast();
  // Distinct hues per octave of fluence, so that a factor of two moves every band.
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.0, 0.0, 0.0);
  color->AddRGBPoint(0.01, 0.0, 0.0, 1.0);
  color->AddRGBPoint(0.02, 0.0, 1.0, 1.0);
  color->AddRGBPoint(0.04, 0.0, 1.0, 0.0);
  color->AddRGBPoint(0.08, 1.0, 1.0, 0.0);
  color->AddRGBPoint(0.16, 1.0, 0.0, 0.0);
  color->AddRGBPoint(0.32, 1.0, 1.0, 1.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(0.005, 0.0);
  opacity->AddPoint(0.01, 0.2);
  opacity->AddPoint(0.32, 0.5);
  vtkSmartPointer<vtkRenderer> renderer = ldexample::VolumeRenderer(mapper, color, opacity);
  auto window = ldrender::Window(renderer);
  ldrender::CoronalCamera(renderer);
  return ldrender::Compare(window, "TestLightDiffusionVolume");
}
