// SPDX-License-Identifier: BSD-3-Clause
// OpenCL faults: a kernel build failure reports the compiler's log; a problem larger than the
// device memory allowed falls back to the C++ backend with a warning, and gives the same
// answer; without any OpenCL platform (ctest runs this test a second time with
// OCL_ICD_VENDORS pointing at an empty folder) the filter warns and uses the C++ backend.
#include "vtkLightDiffusion.h"

#include "ldOpenCLContext.h"
#include "ldTestUtilities.h"

#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"

#include <cstdlib>
#include <cstring>

int TestLightDiffusionDevices(int, char*[])
{
  int failures = 0;
  vtkNew<vtkImageData> image;
  image->SetDimensions(40, 40, 40);
  image->AllocateScalars(VTK_FLOAT, 1);
  std::memset(image->GetScalarPointer(), 0, sizeof(float) * 64000);
  vtkNew<vtkPoints> p;
  p->InsertNextPoint(20, 20, 20);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(p);
  auto run = [&](double limitMiB, ldtest::MessageObserver* observer) {
    auto f = vtkSmartPointer<vtkLightDiffusion>::New();
    f->AddObserver(vtkCommand::WarningEvent, observer);
    f->AddObserver(vtkCommand::ErrorEvent, observer);
    f->SetInputData(image);
    f->SetSourceData(seeds);
    f->SetNumberOfIterations(100);
    f->SetDeviceMemoryLimit(limitMiB);
    f->Update();
    return f;
  };
  auto warned = [](ldtest::MessageObserver* o, const char* needle) {
    for (const std::string& w : o->Warnings)
    {
      if (w.find(needle) != std::string::npos)
      {
        return true;
      }
    }
    return false;
  };

  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  if (!ld::OpenCLContext::ListDevices(devices, why))
  {
    // No platform: the filter must say so and still compute.
    vtkNew<ldtest::MessageObserver> o;
    auto f = run(0.0, o);
    vtkDataArray* phi = f->GetOutput()->GetPointData()->GetArray("Fluence");
    ldtest::Check(phi && phi->GetRange()[1] > 0 && std::string(f->GetLastBackend()) == "C++ reference" &&
        warned(o, "OpenCL is not available"),
      std::string("no OpenCL platform (") + why + "): warning and C++ fallback, fluence computed",
      failures);
    return failures == 0 ? 0 : 1;
  }

  // A build failure names the device, the options and the compiler's message.
  ld::OpenCLContext context;
  std::string error;
  const bool selected = context.Select("", error);
  ldtest::Check(selected, "a device is selected: " + context.GetDevice().Describe(), failures);
  const cl_program broken =
    context.GetProgram("__kernel void k(__global float* x) { x[0] = undefined_name; }", "", error);
  ldtest::Check(broken == nullptr && error.find("Build log") != std::string::npos &&
      error.find("undefined_name") != std::string::npos,
    "a kernel build failure carries the build log: " + error.substr(0, 160), failures);

  // Over the memory limit: C++ fallback, with the numbers, and the same result.
  vtkNew<ldtest::MessageObserver> big;
  auto capped = run(0.1, big); // 0.1 MiB; the state needs 0.5 MiB
  vtkNew<ldtest::MessageObserver> normal;
  auto uncapped = run(0.0, normal);
  vtkFloatArray* a = vtkFloatArray::SafeDownCast(capped->GetOutput()->GetPointData()->GetArray("Fluence"));
  vtkFloatArray* b = vtkFloatArray::SafeDownCast(uncapped->GetOutput()->GetPointData()->GetArray("Fluence"));
  double e = 1.0;
  if (a && b)
  {
    std::vector<float> va(a->GetPointer(0), a->GetPointer(0) + 64000);
    std::vector<float> vb(b->GetPointer(0), b->GetPointer(0) + 64000);
    e = ldtest::RelativeL2(va, vb);
  }
  ldtest::Check(std::string(capped->GetLastBackend()) == "C++ reference" &&
      std::string(uncapped->GetLastBackend()) == "OpenCL" && warned(big, "needs") &&
      warned(big, "using the C++ reference backend") && e < 1e-5,
    "over the device memory limit: warning, C++ fallback, same fluence (rel. L2 " + std::to_string(e) + ")",
    failures);
  return failures == 0 ? 0 : 1;
}
