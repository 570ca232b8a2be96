// SPDX-License-Identifier: BSD-3-Clause
// vtkLightDiffusion used as a plain VTK filter (no ParaView proxies), checked against
// conservation laws that hold independently of the code:
//  - reflective boundaries, no absorption, impulse: sum(phi) dV equals the injected energy;
//  - reflective boundaries, no absorption, continuous: sum(phi) dV = strength * tau;
//  - the output keeps the input arrays, adds Fluence and Irradiance, and records its run.
#include "vtkLightDiffusion.h"

#include "ldTestUtilities.h"

#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkShortArray.h"
#include "vtkStringArray.h"

#include <cmath>
#include <sstream>

namespace
{
double FieldValue(vtkImageData* image, const char* name)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(image->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetTuple1(0) : std::nan("");
}

double TotalEnergy(vtkImageData* image)
{
  vtkFloatArray* phi = vtkFloatArray::SafeDownCast(image->GetPointData()->GetArray("Fluence"));
  double sum = 0.0;
  for (vtkIdType i = 0; i < phi->GetNumberOfTuples(); ++i)
  {
    sum += phi->GetValue(i);
  }
  const double* h = image->GetSpacing();
  return sum * h[0] * h[1] * h[2];
}
}

int TestLightDiffusionFilter(int, char*[])
{
  int failures = 0;
  vtkSmartPointer<vtkImageData> image = ldtest::TubeVolume(-10.0, 5.0, 2.0);
  vtkNew<vtkPoints> points;
  // Centre of the tube, in world coordinates.
  points->InsertNextPoint(-10.0 + 15.5 * 0.8, 5.0 + 13.5 * 0.8, 2.0 + 10 * 1.5);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(points);

  for (int backend : { vtkLightDiffusion::BACKEND_OPENCL, vtkLightDiffusion::BACKEND_REFERENCE })
  {
    const std::string name = backend == vtkLightDiffusion::BACKEND_OPENCL ? "OpenCL" : "C++";
    vtkNew<vtkLightDiffusion> filter;
    filter->SetInputData(image);
    filter->SetSourceData(seeds);
    filter->SetBackend(backend);
    filter->SetBoundaryCondition(vtkLightDiffusion::BOUNDARY_REFLECTIVE);
    filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_CONSTANT);
    filter->SetAbsorptionCoefficient(0.0);
    filter->SetGradientContrast(50.0);
    filter->SetSourceStrength(3.0);
    filter->SetSourceRadius(1.2);
    filter->SetNumberOfIterations(300);
    filter->SetConvergenceTolerance(0.0);

    filter->SetEmissionMode(vtkLightDiffusion::EMISSION_IMPULSE);
    filter->Update();
    vtkImageData* out = filter->GetOutput();
    ldtest::Check(out->GetPointData()->GetArray("Fluence") != nullptr &&
        out->GetPointData()->GetArray("Irradiance") != nullptr &&
        out->GetPointData()->GetArray("CT") != nullptr,
      name + ": Fluence, Irradiance and the input CT array are on the output", failures);
    if (!out->GetPointData()->GetArray("Fluence"))
    {
      return 1;
    }
    const double impulseEnergy = TotalEnergy(out);
    std::ostringstream m1;
    m1 << name << ": impulse, reflective, Ka = 0 conserves energy: " << impulseEnergy << " vs 3";
    ldtest::Check(std::abs(impulseEnergy - 3.0) < 3.0 * 1e-5, m1.str(), failures);
    ldtest::Check(FieldValue(out, "LightDiffusionIterations") == 300 &&
        filter->GetLastIterations() == 300,
      name + ": 300 iterations recorded in field data", failures);
    vtkStringArray* backendName =
      vtkStringArray::SafeDownCast(out->GetFieldData()->GetAbstractArray("LightDiffusionBackend"));
    ldtest::Check(backendName && backendName->GetValue(0) == filter->GetLastBackend(),
      name + ": backend recorded (" + std::string(filter->GetLastBackend()) + ", " +
        filter->GetLastDevice() + ")",
      failures);

    filter->SetEmissionMode(vtkLightDiffusion::EMISSION_CONTINUOUS);
    filter->Update();
    const double dt = filter->GetLastTimeStep();
    const double continuousEnergy = TotalEnergy(filter->GetOutput());
    const double injected = 3.0 * 300 * dt;
    std::ostringstream m2;
    m2 << name << ": continuous, reflective, Ka = 0: energy " << continuousEnergy
       << " equals strength * tau = " << injected;
    ldtest::Check(std::abs(continuousEnergy - injected) < injected * 1e-5, m2.str(), failures);

    // Light stays in the tube: the fluence just outside its wall is far below the inside.
    vtkFloatArray* phi =
      vtkFloatArray::SafeDownCast(filter->GetOutput()->GetPointData()->GetArray("Fluence"));
    const double inside = phi->GetValue(15 + 32 * (13 + 28 * 4));
    const double outside = phi->GetValue(23 + 32 * (13 + 28 * 4));
    std::ostringstream m3;
    m3 << name << ": confined by the tube wall: inside " << inside << ", outside " << outside;
    ldtest::Check(inside > 0.0 && outside < 1e-2 * inside, m3.str(), failures);

    // Irradiance points away from the seed along the tube axis (z).
    vtkDataArray* e = filter->GetOutput()->GetPointData()->GetArray("Irradiance");
    const double up = e->GetComponent(15 + 32 * (13 + 28 * 15), 2);
    const double down = e->GetComponent(15 + 32 * (13 + 28 * 5), 2);
    std::ostringstream m4;
    m4 << name << ": irradiance flows away from the seed: Ez above " << up << ", below " << down;
    ldtest::Check(up > 0.0 && down < 0.0, m4.str(), failures);
  }
  return failures == 0 ? 0 : 1;
}
