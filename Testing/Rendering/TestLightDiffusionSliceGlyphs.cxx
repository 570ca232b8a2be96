// SPDX-License-Identifier: BSD-3-Clause
// (b) An axis-aligned (coronal) slice of Fluence, log-coloured over a fixed range, with arrows
// along Irradiance (E = -D grad phi, fixed length) on every fourth point where the fluence
// exceeds 1e-3.
#include "ldRenderingTest.h"

#include "vtkActor.h"
#include "vtkArrowSource.h"
#include "vtkDataSetSurfaceFilter.h"
#include "vtkExtractVOI.h"
#include "vtkGlyph3D.h"
#include "vtkLookupTable.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkThreshold.h"

int TestLightDiffusionSliceGlyphs(int, char*[])
{
  auto light = ldrender::Phantom(1500);
  vtkNew<vtkExtractVOI> slice;
  slice->SetInputConnection(light->GetOutputPort());
  slice->SetVOI(0, 63, 31, 31, 0, 79);
  vtkNew<vtkDataSetSurfaceFilter> surface;
  surface->SetInputConnection(slice->GetOutputPort());
  vtkNew<vtkLookupTable> lut;
  lut->SetScaleToLog10();
  lut->SetTableRange(1e-4, 0.3);
  lut->SetHueRange(0.66, 0.0);
  lut->SetBelowRangeColor(0.0, 0.0, 0.0, 1.0);
  lut->UseBelowRangeColorOn();
  lut->Build();
  vtkNew<vtkPolyDataMapper> sliceMapper;
  sliceMapper->SetInputConnection(surface->GetOutputPort());
  sliceMapper->SetScalarModeToUsePointFieldData();
  sliceMapper->SelectColorArray("Fluence");
  sliceMapper->SetLookupTable(lut);
  sliceMapper->UseLookupTableScalarRangeOn();
  vtkNew<vtkActor> sliceActor;
  sliceActor->SetMapper(sliceMapper);

  vtkNew<vtkExtractVOI> sparse;
  sparse->SetInputConnection(light->GetOutputPort());
  sparse->SetVOI(0, 63, 31, 31, 0, 79);
  sparse->SetSampleRate(4, 1, 4);
  vtkNew<vtkThreshold> lit;
  lit->SetInputConnection(sparse->GetOutputPort());
  lit->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Fluence");
  lit->SetThresholdFunction(vtkThreshold::THRESHOLD_UPPER);
  lit->SetUpperThreshold(1e-3);
  vtkNew<vtkArrowSource> arrow;
  arrow->SetTipRadius(0.2);
  arrow->SetShaftRadius(0.07);
  vtkNew<vtkGlyph3D> glyphs;
  glyphs->SetInputConnection(lit->GetOutputPort());
  glyphs->SetSourceConnection(arrow->GetOutputPort());
  glyphs->SetInputArrayToProcess(1, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Irradiance");
  glyphs->SetVectorModeToUseVector();
  glyphs->SetScaleModeToDataScalingOff();
  glyphs->SetScaleFactor(6.0);
  glyphs->OrientOn();
  vtkNew<vtkPolyDataMapper> glyphMapper;
  glyphMapper->SetInputConnection(glyphs->GetOutputPort());
  glyphMapper->ScalarVisibilityOff();
  vtkNew<vtkActor> glyphActor;
  glyphActor->SetMapper(glyphMapper);
  glyphActor->GetProperty()->SetColor(0.0, 0.0, 0.0);
  glyphActor->GetProperty()->LightingOff();
  glyphActor->SetPosition(0.0, -1.0, 0.0); // in front of the slice

  vtkNew<vtkRenderer> renderer;
  renderer->AddActor(sliceActor);
  renderer->AddActor(glyphActor);
  auto window = ldrender::Window(renderer);
  ldrender::CoronalCamera(renderer);
  return ldrender::Compare(window, "TestLightDiffusionSliceGlyphs");
}
