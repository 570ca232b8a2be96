// SPDX-License-Identifier: BSD-3-Clause
#include "vtkLightDiffusionOutput.h"

#include "ldHistory.h"
#include "ldSolver.h"

#include "vtkCellData.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMatrix3x3.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPointData.h"
#include "vtkStringArray.h"
#include "vtkTable.h"
#include "vtkUnsignedCharArray.h"

#include <algorithm>
#include <cmath>
#include <limits>

void vtkLightDiffusionOutput::AddValue(vtkFieldData* fd, const char* name, double value)
{
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
}

void vtkLightDiffusionOutput::AddString(
  vtkFieldData* fd, const char* name, const std::string& value)
{
  vtkNew<vtkStringArray> a;
  a->SetName(name);
  a->InsertNextValue(value);
  fd->AddArray(a);
}

void vtkLightDiffusionOutput::SetValue(vtkFieldData* fd, const char* name, double value)
{
  fd->RemoveArray(name);
  AddValue(fd, name, value);
}

void vtkLightDiffusionOutput::SetString(
  vtkFieldData* fd, const char* name, const std::string& value)
{
  fd->RemoveArray(name);
  AddString(fd, name, value);
}

void vtkLightDiffusionOutput::RotateToWorld(vtkImageData* image, vtkFloatArray* vectors)
{
  // The solver's gradients are along the index axes; an image with a direction matrix R has
  // them in world axes as R E. The identity keeps its bits (no arithmetic at all).
  vtkMatrix3x3* direction = image->GetDirectionMatrix();
  if (!direction || direction->IsIdentity())
  {
    return;
  }
  const double* r = direction->GetData(); // row-major
  float* e = vectors->GetPointer(0);
  const vtkIdType n = vectors->GetNumberOfTuples();
  for (vtkIdType p = 0; p < n; ++p)
  {
    const double x = e[3 * p], y = e[3 * p + 1], z = e[3 * p + 2];
    for (int a = 0; a < 3; ++a)
    {
      e[3 * p + a] = static_cast<float>(r[3 * a] * x + r[3 * a + 1] * y + r[3 * a + 2] * z);
    }
  }
}

bool vtkLightDiffusionOutput::WriteSolution(vtkObject* filter, ld::Solver& solver,
  const ld::Solution::Layout& layout, bool irradiance, vtkImageData* input, vtkImageData* output)
{
  output->CopyStructure(input);
  output->GetPointData()->PassData(input->GetPointData());
  output->GetCellData()->PassData(input->GetCellData());
  output->GetFieldData()->PassData(input->GetFieldData());
  const vtkIdType points = input->GetNumberOfPoints();
  auto read = [&](vtkFloatArray* field, int components) {
    field->SetNumberOfComponents(components);
    field->SetNumberOfTuples(points);
    if (ld::Solution::Read(solver, components, layout, field->GetPointer(0)))
    {
      return true;
    }
    vtkErrorWithObjectMacro(filter, << solver.GetBackendName() << ": " << solver.GetError());
    return false;
  };
  vtkNew<vtkFloatArray> fluence;
  fluence->SetName("Fluence");
  if (!read(fluence, 1))
  {
    return false;
  }
  vtkIdType nonFinite = 0;
  for (vtkIdType i = 0; i < points; ++i)
  {
    nonFinite += std::isfinite(fluence->GetValue(i)) ? 0 : 1;
  }
  if (nonFinite)
  {
    vtkErrorWithObjectMacro(filter, << nonFinite
                                    << " fluence values do not fit in single precision (over "
                                    << std::numeric_limits<float>::max()
                                    << "); lower SourceStrength or the number of iterations.");
    return false;
  }
  output->GetPointData()->AddArray(fluence);
  output->GetPointData()->SetActiveScalars("Fluence");
  if (irradiance)
  {
    vtkNew<vtkFloatArray> e;
    e->SetName("Irradiance");
    if (!read(e, 3))
    {
      return false;
    }
    RotateToWorld(input, e);
    output->GetPointData()->AddArray(e);
    output->GetPointData()->SetActiveVectors("Irradiance");
  }
  return true;
}

void vtkLightDiffusionOutput::WriteBrightness(
  vtkFloatArray* fluence, double peak, double decades, vtkImageData* output)
{
  vtkNew<vtkFloatArray> log;
  log->SetName("Brightness");
  log->SetNumberOfTuples(fluence->GetNumberOfTuples());
  ld::Solution::LogNormalise(
    fluence->GetPointer(0), fluence->GetNumberOfTuples(), peak, decades, log->GetPointer(0));
  output->GetPointData()->AddArray(log);
  output->GetPointData()->SetActiveScalars("Brightness");
}

void vtkLightDiffusionOutput::WriteRegion(
  const ld::Region::Analysis& analysis, vtkImageData* output)
{
  vtkNew<vtkUnsignedCharArray> region;
  region->SetName("Region");
  region->SetNumberOfTuples(static_cast<vtkIdType>(analysis.Mask.size()));
  std::copy(analysis.Mask.begin(), analysis.Mask.end(), region->GetPointer(0));
  output->GetPointData()->AddArray(region);
  vtkFieldData* fd = output->GetFieldData();
  SetValue(fd, "LightDiffusionRegionPoints", static_cast<double>(analysis.Inside));
  if (analysis.HasWallGradient)
  {
    SetValue(fd, "LightDiffusionWallGradient", analysis.WallGradient);
  }
  if (analysis.HasDiagnostics)
  {
    SetValue(fd, "LightDiffusionEdgeFlowFraction", analysis.Diagnosis.EdgeFlowFraction);
    SetValue(fd, "LightDiffusionOpenBoundaryFraction", analysis.Diagnosis.OpenBoundaryFraction);
    SetValue(fd, "LightDiffusionDarkFraction", analysis.Diagnosis.DarkFraction);
    SetValue(fd, "LightDiffusionRegionDiffusion", analysis.Diagnosis.RegionDiffusion);
    SetValue(fd, "LightDiffusionMediumFall", analysis.Diagnosis.MediumFall);
    SetValue(fd, "LightDiffusionBackgroundFraction", analysis.Diagnosis.BackgroundFraction);
    SetValue(fd, "LightDiffusionUnlikeBoundaryFraction",
      analysis.Diagnosis.UnlikeBoundaryFraction);
    SetString(fd, "LightDiffusionRegionAdvice", analysis.Diagnosis.Advice);
  }
}

void vtkLightDiffusionOutput::WriteHistory(const ld::History& history, vtkTable* table)
{
  const std::vector<ld::History::Row>& rows = history.GetRows();
  for (int c = 0; c < ld::History::NumberOfColumns; ++c)
  {
    vtkNew<vtkDoubleArray> column;
    column->SetName(ld::History::ColumnName(c));
    column->SetNumberOfTuples(static_cast<vtkIdType>(rows.size()));
    for (std::size_t r = 0; r < rows.size(); ++r)
    {
      column->SetValue(static_cast<vtkIdType>(r), rows[r][c]);
    }
    table->AddColumn(column);
  }
}
