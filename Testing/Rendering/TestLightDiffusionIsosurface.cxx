// SPDX-License-Identifier: BSD-3-Clause
// (c) The input scalars' iso-surface (the airway wall at -500 HU) coloured by the fluence,
// log scale over a fixed range.
#include "ldRenderingTest.h"

#include "vtkActor.h"
#include "vtkFlyingEdges3D.h"
#include "vtkLookupTable.h"
#include "vtkPolyDataMapper.h"

int TestLightDiffusionIsosurface(int, char*[])
{
  auto light = ldrender::Phantom(0);
  light->SetComputeIrradiance(false);
  vtkNew<vtkFlyingEdges3D> wall;
  wall->SetInputConnection(light->GetOutputPort());
  wall->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "CT");
  wall->SetValue(0, -500.0);
  wall->ComputeNormalsOn();
  wall->InterpolateAttributesOn();
  vtkNew<vtkLookupTable> lut;
  lut->SetScaleToLog10();
  lut->SetTableRange(1e-4, 0.3);
  lut->SetHueRange(0.66, 0.0);
  lut->SetBelowRangeColor(0.3, 0.3, 0.3, 1.0);
  lut->UseBelowRangeColorOn();
  lut->Build();
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(wall->GetOutputPort());
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectColorArray("Fluence");
  mapper->SetLookupTable(lut);
  mapper->UseLookupTableScalarRangeOn();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  vtkNew<vtkRenderer> renderer;
  renderer->AddActor(actor);
  auto window = ldrender::Window(renderer);
  ldrender::CoronalCamera(renderer);
  return ldrender::Compare(window, "TestLightDiffusionIsosurface");
}
