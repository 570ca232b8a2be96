// SPDX-License-Identifier: BSD-3-Clause
// Uses the installed library as a VTK application would: no ParaView, no project sources.
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkLightDiffusion.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include <cstdio>

int main()
{
  vtkNew<vtkImageData> image;
  image->SetDimensions(24, 24, 24);
  image->AllocateScalars(VTK_FLOAT, 1);
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(12, 12, 12);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(points);

  vtkNew<vtkLightDiffusion> light;
  light->SetInputData(image);
  light->SetSourceData(seeds);
  light->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_CONSTANT);
  light->SetNumberOfIterations(100);
  light->Update();
  vtkDataArray* phi = light->GetOutput()->GetPointData()->GetArray("Fluence");
  if (!phi)
  {
    std::printf("no Fluence array\n");
    return 1;
  }
  double range[2];
  phi->GetRange(range);
  std::printf("downstream: %d iterations on %s (%s), fluence %g .. %g\n",
    light->GetLastIterations(), light->GetLastBackend(), light->GetLastDevice(), range[0],
    range[1]);
  return range[1] > 0.0 && light->GetLastIterations() == 100 ? 0 : 1;
}
