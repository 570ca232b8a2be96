// SPDX-License-Identifier: BSD-3-Clause
// Precision = Half (storage) through the filter: it runs on OpenCL, holds at most 8 bytes per
// voxel, and agrees with single precision within what half's rounding allows. The C++
// reference backend ignores it with a warning, and the steady-state solver refuses it.
#include "vtkLightDiffusion.h"

#include "ldOpenCLContext.h"
#include "ldTestUtilities.h"

#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkShortArray.h"

#include <cmath>
#include <sstream>
#include <vector>

namespace
{
std::vector<double> Values(vtkImageData* image, const char* name)
{
  vtkDataArray* a = image->GetPointData()->GetArray(name);
  std::vector<double> v;
  if (a)
  {
    for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
    {
      for (int c = 0; c < a->GetNumberOfComponents(); ++c)
      {
        v.push_back(a->GetComponent(i, c));
      }
    }
  }
  return v;
}

double FieldValue(vtkImageData* image, const char* name)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(image->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetTuple1(0) : std::nan("");
}
}

int TestLightDiffusionHalf(int, char*[])
{
  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  if (!ld::OpenCLContext::ListDevices(devices, why))
  {
    std::printf("skipped: no OpenCL device (%s)\n", why.c_str());
    return ldtest::Skip;
  }
  int failures = 0;
  vtkSmartPointer<vtkImageData> image = ldtest::TubeVolume();
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(15.5 * 0.8, 13.5 * 0.8, 10 * 1.5);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(points);
  const double voxels = static_cast<double>(image->GetNumberOfPoints());

  // D from the gradient (a D field) and Ka from the albedo (computed from D in the kernel):
  // both of half storage's scalings of D are exercised.
  auto run = [&](vtkLightDiffusion* filter, int precision, double tolerance = 0.0) {
    filter->SetInputData(image);
    filter->SetSourceData(seeds);
    filter->SetBackend(vtkLightDiffusion::BACKEND_OPENCL);
    filter->SetPrecision(precision);
    filter->SetBoundaryCondition(vtkLightDiffusion::BOUNDARY_VACUUM);
    filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_ALBEDO);
    filter->SetAlbedo(0.99);
    filter->SetGradientContrast(50.0);
    filter->SetSourceStrength(3.0);
    filter->SetSourceRadius(1.2);
    filter->SetNumberOfIterations(300);
    filter->SetConvergenceTolerance(tolerance);
    filter->SetEmissionMode(vtkLightDiffusion::EMISSION_CONTINUOUS);
    filter->Update();
    return filter->GetOutput();
  };
  vtkNew<vtkLightDiffusion> single, half;
  vtkImageData* a = run(single, vtkLightDiffusion::PRECISION_SINGLE);
  vtkImageData* b = run(half, vtkLightDiffusion::PRECISION_HALF);
  const std::vector<double> phiA = Values(a, "Fluence"), phiB = Values(b, "Fluence");
  if (phiA.empty() || phiB.empty() || phiA.size() != phiB.size())
  {
    std::printf("FAIL: no fluence from one of the runs\n");
    return 1;
  }
  ldtest::Check(std::string(half->GetLastBackend()) == "OpenCL",
    std::string("half runs on OpenCL (") + half->GetLastBackend() + ")", failures);

  // Two fluence buffers and the D buffer, 2 bytes each (plus a few bytes of partial sums).
  const double bytesA = FieldValue(a, "LightDiffusionStateBytes") / voxels;
  const double bytesB = FieldValue(b, "LightDiffusionStateBytes") / voxels;
  std::ostringstream m1;
  m1 << "device bytes per voxel: half " << bytesB << " (<= 8), single " << bytesA;
  ldtest::Check(bytesB <= 8.0 && bytesB < 0.55 * bytesA, m1.str(), failures);

  // 300 steps, each rounding every voxel by at most u = 2^-11 relative (both signs), and D
  // rounded toward zero by less than 2u: an estimate of sqrt(301) u = 8.5e-3; 1e-2 allowed.
  const double u = 1.0 / 2048.0;
  const double tolerance = 1e-2;
  const double e = ldtest::RelativeL2(phiB, phiA);
  std::ostringstream m2;
  m2 << "half fluence vs single: relative L2 " << e << " (u = " << u << ", tolerance "
     << tolerance << ")";
  ldtest::Check(e <= tolerance, m2.str(), failures);
  double mn = 0.0;
  for (double v : phiB)
  {
    mn = std::min(mn, v);
  }
  ldtest::Check(mn >= 0.0, "half fluence is non-negative", failures);

  const std::vector<double> eA = Values(a, "Irradiance"), eB = Values(b, "Irradiance");
  const double ei = eA.size() == eB.size() && !eA.empty() ? ldtest::RelativeL2(eB, eA) : 1.0;
  std::ostringstream m3;
  m3 << "half irradiance vs single: relative L2 " << ei << " (tolerance 2e-2: a difference of "
        "neighbours, so the rounding of both counts)";
  ldtest::Check(ei <= 2e-2, m3.str(), failures);

  // The reference backend has no half mode: it runs in double and says so.
  {
    vtkNew<vtkLightDiffusion> ref;
    vtkNew<ldtest::MessageObserver> messages;
    ref->AddObserver(vtkCommand::WarningEvent, messages);
    ref->AddObserver(vtkCommand::ErrorEvent, messages);
    run(ref, vtkLightDiffusion::PRECISION_HALF);
    ref->SetBackend(vtkLightDiffusion::BACKEND_REFERENCE);
    messages->Clear();
    ref->Update();
    bool warned = false;
    for (const std::string& w : messages->Warnings)
    {
      warned = warned || w.find("Half") != std::string::npos;
    }
    const double er = ldtest::RelativeL2(Values(ref->GetOutput(), "Fluence"), phiA);
    std::ostringstream m4;
    m4 << "C++ reference with Precision = Half: warns, runs in double (vs OpenCL single: " << er
       << ")";
    ldtest::Check(warned && messages->Errors.empty() && er < 1e-4, m4.str(), failures);
  }

  // The steady-state solver refuses half storage with a message that names the way out.
  {
    vtkNew<vtkLightDiffusion> steady;
    vtkNew<ldtest::MessageObserver> messages;
    steady->AddObserver(vtkCommand::ErrorEvent, messages);
    steady->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
    run(steady, vtkLightDiffusion::PRECISION_HALF, 1e-6);
    ldtest::Check(messages->ErrorContains("half storage"),
      "steady state with half storage is refused: " +
        (messages->Errors.empty() ? std::string("(no error)") : messages->Errors.front()),
      failures);
  }
  return failures == 0 ? 0 : 1;
}
