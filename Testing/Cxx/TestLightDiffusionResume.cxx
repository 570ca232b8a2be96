// SPDX-License-Identifier: BSD-3-Clause
// Resuming from an output: N1 iterations, then N2 more started from the first run's Fluence
// (UseInitialFluence), equal one run of N1 + N2 iterations; and an initial state alone (no
// seeds) decays as it should (its total falls under vacuum boundaries, stays under reflective).
#include "vtkLightDiffusion.h"

#include "ldTestUtilities.h"

#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"

#include <sstream>

namespace
{
std::vector<float> Fluence(vtkImageData* image)
{
  vtkFloatArray* a = vtkFloatArray::SafeDownCast(image->GetPointData()->GetArray("Fluence"));
  return a ? std::vector<float>(a->GetPointer(0), a->GetPointer(0) + a->GetNumberOfValues())
           : std::vector<float>();
}

double Sum(const std::vector<float>& v)
{
  double s = 0;
  for (float x : v)
  {
    s += x;
  }
  return s;
}
}

int TestLightDiffusionResume(int, char*[])
{
  int failures = 0;
  vtkNew<vtkImageData> image;
  image->SetDimensions(30, 24, 18);
  image->SetSpacing(1.0, 0.9, 1.3);
  vtkNew<vtkFloatArray> s;
  s->SetName("s");
  s->SetNumberOfTuples(image->GetNumberOfPoints());
  for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
  {
    s->SetValue(i, static_cast<float>(40.0 * ((i / 30) % 24 > 15)));
  }
  image->GetPointData()->SetScalars(s);
  vtkNew<vtkPoints> p;
  p->InsertNextPoint(10, 8, 9);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(p);

  for (int backend : { vtkLightDiffusion::BACKEND_OPENCL, vtkLightDiffusion::BACKEND_REFERENCE })
  {
    const std::string name = backend == vtkLightDiffusion::BACKEND_OPENCL ? "OpenCL" : "C++";
    auto make = [&](int iterations) {
      auto f = vtkSmartPointer<vtkLightDiffusion>::New();
      f->SetBackend(backend);
      f->SetInputData(image);
      f->SetSourceData(seeds);
      f->SetGradientContrast(10.0);
      f->SetConvergenceTolerance(0.0);
      f->SetNumberOfIterations(iterations);
      f->SetComputeIrradiance(false);
      return f;
    };
    auto whole = make(300);
    whole->Update();
    auto first = make(120);
    first->Update();
    auto second = make(180);
    second->SetInputConnection(first->GetOutputPort());
    second->SetUseInitialFluence(true);
    second->SetInputArrayToProcess(
      0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "s");
    second->SetInputArrayToProcess(
      3, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Fluence");
    second->Update();
    const double e = ldtest::RelativeL2(Fluence(second->GetOutput()), Fluence(whole->GetOutput()));
    std::ostringstream m;
    m << name << ": 120 + 180 resumed iterations equal 300 (rel. L2 " << e << ")";
    ldtest::Check(!Fluence(second->GetOutput()).empty() && e < 1e-6, m.str(), failures);

    // An initial state without seeds: it only spreads and leaves.
    for (int boundary : { vtkLightDiffusion::BOUNDARY_VACUUM, vtkLightDiffusion::BOUNDARY_REFLECTIVE })
    {
      auto decay = make(200);
      decay->SetInputConnection(first->GetOutputPort());
      decay->SetSourceData(nullptr);
      decay->RemoveAllInputConnections(1);
      decay->SetUseInitialFluence(true);
      decay->SetAbsorptionCoefficient(0.0);
      decay->SetBoundaryCondition(boundary);
      decay->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "s");
      decay->SetInputArrayToProcess(3, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Fluence");
      decay->Update();
      const std::vector<float> before = Fluence(first->GetOutput());
      const std::vector<float> after = Fluence(decay->GetOutput());
      const double s0 = Sum(before), s1 = after.empty() ? -1.0 : Sum(after);
      std::ostringstream d;
      d << name << (boundary == vtkLightDiffusion::BOUNDARY_VACUUM ? ", vacuum" : ", reflective")
        << ": no seeds, total " << s0 << " -> " << s1;
      const bool ok = boundary == vtkLightDiffusion::BOUNDARY_VACUUM
        ? (s1 > 0.0 && s1 < s0)
        : std::abs(s1 - s0) < 1e-5 * s0;
      ldtest::Check(ok, d.str(), failures);
    }
  }
  return failures == 0 ? 0 : 1;
}
