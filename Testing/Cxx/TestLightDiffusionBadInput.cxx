// SPDX-License-Identifier: BSD-3-Clause
// Bad input gives a clear error and a failed request, never a crash; the same filter then
// runs correctly on the next valid request.
#include "vtkLightDiffusion.h"

#include "ldOpenCLContext.h"
#include "ldTestUtilities.h"

#include "vtkDoubleArray.h"
#include "vtkExecutive.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkStructuredGrid.h"
#include "vtkTable.h"
#include "vtkTrivialProducer.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <functional>
#include <vector>
#include <limits>

namespace
{
vtkSmartPointer<vtkImageData> MakeImage(int components)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(12, 10, 8);
  vtkNew<vtkFloatArray> s;
  s->SetName(components == 1 ? "density" : "velocity");
  s->SetNumberOfComponents(components);
  s->SetNumberOfTuples(image->GetNumberOfPoints());
  for (vtkIdType i = 0; i < s->GetNumberOfValues(); ++i)
  {
    s->SetValue(i, static_cast<float>(i % 7));
  }
  image->GetPointData()->SetScalars(s);
  return image;
}

vtkSmartPointer<vtkPolyData> MakeSeeds(double x, double y, double z)
{
  auto seeds = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> p;
  p->InsertNextPoint(x, y, z);
  seeds->SetPoints(p);
  return seeds;
}
}

int TestLightDiffusionBadInput(int, char*[])
{
  int failures = 0;
  vtkNew<vtkLightDiffusion> filter;
  vtkNew<ldtest::MessageObserver> observer;
  filter->AddObserver(vtkCommand::ErrorEvent, observer);
  filter->AddObserver(vtkCommand::WarningEvent, observer);
  filter->SetNumberOfIterations(50);
  vtkSmartPointer<vtkImageData> good = MakeImage(1);
  vtkSmartPointer<vtkPolyData> inside = MakeSeeds(5, 5, 4);

  // Runs one request that must fail with an error containing `needle`.
  auto expectError = [&](const char* what, const char* needle, const std::function<void()>& setup) {
    filter->SetInputData(good);
    filter->SetSourceData(inside);
    filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_FRACTION);
    filter->SetDevice("");
    filter->SetGradientContrast(100.0);
    setup();
    ldtest::ExpectRefusal(filter, observer, what, needle, failures);
    // A refusal leaves empty outputs, never the previous result (vtkImageData keeps its active
    // scalars through the executive's PrepareForNewData).
    vtkImageData* out = filter->GetOutput();
    vtkTable* history = vtkTable::SafeDownCast(filter->GetOutputDataObject(1));
    ldtest::Check(out->GetNumberOfPoints() == 0 && !out->GetPointData()->GetArray("Fluence") &&
        !out->GetPointData()->GetArray("Irradiance") && out->GetPointData()->GetNumberOfArrays() == 0 &&
        (!history || history->GetNumberOfColumns() == 0),
      std::string(what) + ": the output is empty (" + std::to_string(out->GetNumberOfPoints()) +
        " points, " + std::to_string(out->GetPointData()->GetNumberOfArrays()) + " point arrays, " +
        std::to_string(history ? history->GetNumberOfColumns() : 0) + " history columns)",
      failures);
    filter->SetComputeHistory(false);
  };
  auto expectSuccess = [&](const char* what) {
    filter->SetInputData(good);
    filter->SetSourceData(inside);
    filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_FRACTION);
    filter->SetDevice("");
    observer->Clear();
    filter->Modified();
    const int ok = filter->GetExecutive()->Update();
    vtkDataArray* phi = filter->GetOutput()->GetPointData()->GetArray("Fluence");
    double range[2] = { 0, 0 };
    if (phi)
    {
      phi->GetRange(range);
    }
    ldtest::Check(ok == 1 && observer->Errors.empty() && phi && range[0] >= 0 && range[1] > 0,
      what, failures);
  };

  expectSuccess("a valid request runs");
  // The executive used to refuse these itself, before the filter ran, and left the old output.
  filter->SetComputeHistory(true);
  expectSuccess("a valid request with a history table");
  expectError("seeds given as an image", "seeds on port 1 are a vtkImageData", [&]() {
    filter->SetComputeHistory(true);
    filter->SetSourceData(MakeImage(1));
  });
  expectSuccess("a valid request after the image seeds");
  expectError("a table as seeds", "seeds on port 1 are a vtkTable", [&]() {
    filter->SetSourceData(vtkSmartPointer<vtkTable>::New());
  });
  expectSuccess("a valid request after the table seeds");
  expectError("a poly data as the image", "input on port 0 is vtkPolyData", [&]() {
    filter->SetInputData(MakeSeeds(1, 1, 1));
  });
  expectSuccess("a valid request after the poly data image");
  expectError("nothing connected to port 0 (the executive kept the old output before)",
    "input on port 0 is missing", [&]() { filter->SetInputConnection(0, nullptr); });
  expectSuccess("a valid request after the missing image");
  expectError("ResolutionFactor 9 (clamped to 8 silently before)",
    "ResolutionFactor is 9; it must lie in [1, 8]", [&]() { filter->SetResolutionFactor(9); });
  filter->SetResolutionFactor(1);
  expectError("DiffusionCoefficient a hair below -1 (printed as -1 before)",
    "DiffusionCoefficient is -1.0000001; it must be finite and >= 0", [&]() {
      filter->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_CONSTANT);
      filter->SetDiffusionCoefficient(-1.0000001);
    });
  filter->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_GRADIENT);
  filter->SetDiffusionCoefficient(1.0);
  {
    // A double D array beyond float's range (1e300) is scaled in double, not converted to inf:
    // D x 1e300 with SourceStrength x 1e300 is the same discrete problem (dt D and dt q are
    // unchanged at the same fraction of the limit), so the Fluence must be the same.
    auto fluenceWithD = [&](double d, double strength, double first = -1.0) {
      auto image = MakeImage(1);
      vtkNew<vtkDoubleArray> da;
      da->SetName("D");
      da->SetNumberOfTuples(image->GetNumberOfPoints());
      da->Fill(d);
      if (first >= 0.0)
      {
        da->SetValue(0, first);
      }
      image->GetPointData()->AddArray(da);
      vtkNew<vtkLightDiffusion> f;
      f->AddObserver(vtkCommand::ErrorEvent, observer);
      f->SetBackend(vtkLightDiffusion::BACKEND_REFERENCE);
      f->SetInputData(image);
      f->SetSourceData(inside);
      f->SetNumberOfIterations(50);
      f->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_ARRAY);
      f->SetInputArrayToProcess(1, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "D");
      f->SetSourceStrength(strength);
      // No absorption: the albedo's Ka follows D, which the equivalence would have to scale.
      f->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_CONSTANT);
      f->SetAbsorptionCoefficient(0.0);
      f->SetComputeIrradiance(false);
      return ldtest::UpdatedFluence(f);
    };
    const std::vector<float> unit = fluenceWithD(1.0, 1.0), huge = fluenceWithD(1e300, 1e300);

    const double e = !unit.empty() && huge.size() == unit.size() ? ldtest::RelativeL2(huge, unit) : 1.0;
    ldtest::Check(e < 1e-6, "a double D array of 1e300 with SourceStrength 1e300 gives the D = 1 "
      "Fluence (rel. L2 " + std::to_string(e) + ")", failures);
    // 1e300 next to 1e-23: no float scale holds both, and flushing the small ones would change
    // the medium: refused, naming the span.
    observer->Clear();
    const bool refused = fluenceWithD(1e-23, 1.0, 1e300).empty();
    ldtest::Check(refused && observer->ErrorContains("spans 1e-23 to 1e+300"),
      "a D array spanning 1e-23 to 1e300 is refused, naming the span (" +
        (observer->Errors.empty() ? std::string("no error") : observer->Errors.back()) + ")",
      failures);
  }
  {
    // The steady state does not use a time step, so an explicit TimeStep of 1e-300 (which set
    // the state's unit and flushed the fp32 operator before) gives the same field.
    auto steadyFluence = [&](int mode) {
      vtkNew<vtkLightDiffusion> f;
      f->SetInputData(good);
      f->SetSourceData(inside);
      f->SetGradientContrast(100.0);
      f->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
      f->SetTimeStepMode(mode);
      f->SetTimeStep(1e-300);
      f->SetComputeIrradiance(false);
      return ldtest::UpdatedFluence(f);
    };
    const std::vector<float> automatic = steadyFluence(vtkLightDiffusion::TIME_STEP_FRACTION),
                             tiny = steadyFluence(vtkLightDiffusion::TIME_STEP_EXPLICIT);
    const double e = !automatic.empty() && tiny.size() == automatic.size()
      ? ldtest::RelativeL2(tiny, automatic) : 1.0;
    ldtest::Check(e == 0.0, "steady state (OpenCL): an explicit TimeStep of 1e-300 changes nothing "
      "(rel. L2 " + std::to_string(e) + ")", failures);
  }
  // Each message names the real cause, with the value as given.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expectError("NaN origin (blamed on the seeds before)", "input origin along axis 1 is nan", [&]() {
    auto image = MakeImage(1);
    image->SetOrigin(0.0, nan, 0.0);
    filter->SetInputData(image);
  });
  expectError("infinite origin", "input origin along axis 2 is inf", [&]() {
    auto image = MakeImage(1);
    image->SetOrigin(0.0, 0.0, inf);
    filter->SetInputData(image);
  });
  expectError("Albedo a hair above 1 (printed as 1 before)", "Albedo is 1.0000001; it must lie in [0, 1]",
    [&]() {
      filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_ALBEDO);
      filter->SetAlbedo(1.0000001);
    });
  filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_CONSTANT);
  filter->SetAlbedo(0.99);
  expectError("TimeStepFraction a hair above 1", "TimeStepFraction is 1.0000000000000002;",
    [&]() { filter->SetTimeStepFraction(1.0000000000000002); });
  filter->SetTimeStepFraction(0.9);
  // Out-of-range enumerations ran silently as a default.
  expectError("Precision 3", "Precision is 3; it must be 0 (single), 1 (double) or 2 (half storage)",
    [&]() { filter->SetPrecision(3); });
  filter->SetPrecision(vtkLightDiffusion::PRECISION_SINGLE);
  expectError("EmissionMode 2", "EmissionMode is 2; it must be 0 (continuous) or 1 (impulse)",
    [&]() { filter->SetEmissionMode(2); });
  filter->SetEmissionMode(0);
  expectError("BoundaryCondition -1", "BoundaryCondition is -1; it must be 0 (vacuum)",
    [&]() { filter->SetBoundaryCondition(-1); });
  filter->SetBoundaryCondition(0);
  expectError("TimeStepMode 7", "TimeStepMode is 7;", [&]() { filter->SetTimeStepMode(7); });
  expectError("Backend 9", "Backend is 9; it must be 0 (OpenCL) or 1 (C++ reference)",
    [&]() { filter->SetBackend(9); });
  filter->SetBackend(vtkLightDiffusion::BACKEND_OPENCL);
  expectError("Solver 2", "Solver is 2; it must be 0 (time stepping)", [&]() { filter->SetSolver(2); });
  filter->SetSolver(vtkLightDiffusion::SOLVER_TIME_STEPPING);
  expectError("RegionScale 3", "RegionScale is 3", [&]() { filter->SetRegionScale(3); });
  filter->SetRegionScale(1);
  expectError("RegionDecay 0", "RegionDecay is 0", [&]() { filter->SetRegionDecay(0.0); });
  filter->SetRegionDecay(0.5);
  // DeviceMemoryLimit: refused when NaN or negative on every backend, inf means no limit.
  expectError("negative DeviceMemoryLimit on the reference backend", "DeviceMemoryLimit is -1; it must be >= 0 MiB",
    [&]() {
      filter->SetBackend(vtkLightDiffusion::BACKEND_REFERENCE);
      filter->SetDeviceMemoryLimit(-1.0);
    });
  expectError("NaN DeviceMemoryLimit", "DeviceMemoryLimit is nan", [&]() {
    filter->SetDeviceMemoryLimit(nan);
  });
  filter->SetBackend(vtkLightDiffusion::BACKEND_OPENCL);
  filter->SetDeviceMemoryLimit(inf);
  expectSuccess("DeviceMemoryLimit = inf: the device's own limits");
  filter->SetDeviceMemoryLimit(1e300);
  expectSuccess("DeviceMemoryLimit = 1e300 MiB: the device's own limits");
  filter->SetDeviceMemoryLimit(0.0);
  // Any finite positive kappa works: 1e-200 was refused as a non-finite D ((g/kappa)^2 as
  // g^2 x (1 / kappa^2), which overflows).
  expectError("GradientContrast = 1e-200 where the scalars vary everywhere", "D is zero everywhere",
    [&]() { filter->SetGradientContrast(1e-200); });
  {
    // On a step image D is D0 on both flat sides and 0 at the step: a finite field.
    auto step = MakeImage(1);
    vtkDataArray* sc = step->GetPointData()->GetScalars();
    for (vtkIdType p = 0; p < step->GetNumberOfPoints(); ++p)
    {
      sc->SetTuple1(p, p % 12 >= 9 ? 100.0 : 0.0);
    }
    for (double kappa : { 1e-200, 1e200 })
    {
      vtkNew<vtkLightDiffusion> f;
      f->SetNumberOfIterations(30);
      f->SetGradientContrast(kappa);
      f->SetInputData(step);
      f->SetSourceData(inside);
      vtkNew<ldtest::MessageObserver> messages;
      f->AddObserver(vtkCommand::ErrorEvent, messages);
      const int okKappa = f->GetExecutive()->Update();
      vtkDataArray* phi = f->GetOutput()->GetPointData()->GetArray("Fluence");
      std::ostringstream what;
      what << "GradientContrast = " << kappa << " runs on a step image ("
           << (messages->Errors.empty() ? std::string("no error") : messages->Errors.front()) << ")";
      ldtest::Check(okKappa == 1 && phi && phi->GetRange()[1] > 0 && std::isfinite(phi->GetRange()[1]),
        what.str(), failures);
    }
  }
  {
    // Time steps are bounded: 2^31 - 1 iterations at one per time step exhausted memory in
    // RequestInformation (std::bad_alloc); now a refusal that says what to change, at once.
    const auto t0 = std::chrono::steady_clock::now();
    expectError("2147483647 iterations, one per time step",
      "would advertise 2147483648 time steps; at most 100000 are allowed (every pipeline "
      "update copies the list): raise IterationsPerTimeStep to at least 21476,",
      [&]() {
        filter->SetNumberOfIterations(2147483647);
        filter->SetIterationsPerTimeStep(1);
      });
    const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ldtest::Check(seconds < 5.0, "the refusal is immediate (" + std::to_string(seconds) + " s)",
      failures);
    filter->SetIterationsPerTimeStep(1);
    filter->SetNumberOfIterations(99999); // 100000 time steps: the most allowed
    observer->Clear();
    ldtest::Check(filter->GetExecutive()->UpdateInformation() == 1 && observer->Errors.empty(),
      "100000 time steps are advertised", failures);
    filter->SetIterationsPerTimeStep(0);
    filter->SetNumberOfIterations(50);
  }
  expectError("all seeds outside the image", "None of the 2 seed points lies inside", [&]() {
    auto seeds = MakeSeeds(100, 100, 100);
    seeds->GetPoints()->InsertNextPoint(-50, 0, 0);
    filter->SetSourceData(seeds);
  });
  expectError("empty seed set", "None of the 0 seed points", [&]() {
    auto seeds = vtkSmartPointer<vtkPolyData>::New();
    seeds->SetPoints(vtkNew<vtkPoints>());
    filter->SetSourceData(seeds);
  });
  expectError("multi-component scalars", "\"velocity\" has 3 components",
    [&]() { filter->SetInputData(MakeImage(3)); });
  expectError("explicit step over the stability limit", "exceeds the stability limit", [&]() {
    filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_EXPLICIT);
    filter->SetTimeStep(10.0);
  });
  expectError("missing input array", "No input scalar array", [&]() {
    auto bare = vtkSmartPointer<vtkImageData>::New();
    bare->SetDimensions(6, 6, 6);
    filter->SetInputData(bare);
  });
  expectError("NaN scalars", "holds 1 NaN or infinite values", [&]() {
    auto image = MakeImage(1);
    vtkFloatArray::SafeDownCast(image->GetPointData()->GetScalars())
      ->SetValue(17, std::numeric_limits<float>::quiet_NaN());
    filter->SetInputData(image);
  });
  expectError("zero spacing", "spacing along axis 1", [&]() {
    auto image = MakeImage(1);
    image->SetSpacing(1.0, 0.0, 1.0);
    filter->SetInputData(image);
  });
  expectError("negative gradient contrast", "GradientContrast is -1",
    [&]() { filter->SetGradientContrast(-1.0); });
  std::vector<ld::OpenCLDeviceInfo> devices;
  std::string why;
  if (ld::OpenCLContext::ListDevices(devices, why))
  {
    expectError("unknown OpenCL device", "Available devices", [&]() {
      filter->SetDevice("no-such-device-xyz");
    });
  }
  else
  {
    std::printf("note: no OpenCL platform (%s): the device-name check is not applicable\n", why.c_str());
  }
  expectError("empty image", "The input image is empty", [&]() {
    filter->SetInputData(vtkSmartPointer<vtkImageData>::New());
  });
  expectError("infinite spacing", "spacing along axis 2", [&]() {
    auto image = MakeImage(1);
    image->SetSpacing(1.0, 1.0, std::numeric_limits<double>::infinity());
    filter->SetInputData(image);
  });
  expectError("negative spacing", "spacing along axis 0", [&]() {
    auto image = MakeImage(1);
    image->SetSpacing(-1.0, 1.0, 1.0);
    filter->SetInputData(image);
  });
  expectError("negative D0", "DiffusionCoefficient is -2", [&]() { filter->SetDiffusionCoefficient(-2.0); });
  filter->SetDiffusionCoefficient(1.0);
  expectError("non-finite D0", "DiffusionCoefficient is nan", [&]() {
    filter->SetDiffusionCoefficient(std::numeric_limits<double>::quiet_NaN());
  });
  filter->SetDiffusionCoefficient(1.0);
  expectError("albedo above 1", "Albedo is 1.5", [&]() {
    filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_ALBEDO);
    filter->SetAlbedo(1.5);
  });
  filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_CONSTANT);
  filter->SetAlbedo(0.99);
  expectError("negative absorption", "AbsorptionCoefficient is -0.1", [&]() {
    filter->SetAbsorptionCoefficient(-0.1);
  });
  filter->SetAbsorptionCoefficient(3e-4);
  expectError("negative source radius", "SourceRadius is -1", [&]() { filter->SetSourceRadius(-1.0); });
  filter->SetSourceRadius(0.0);
  expectError("zero source strength", "SourceStrength is 0", [&]() { filter->SetSourceStrength(0.0); });
  filter->SetSourceStrength(1.0);
  expectError("negative iterations", "NumberOfIterations is -5", [&]() { filter->SetNumberOfIterations(-5); });
  filter->SetNumberOfIterations(50);
  expectError("negative explicit step", "TimeStep is -1", [&]() {
    filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_EXPLICIT);
    filter->SetTimeStep(-1.0);
  });
  expectError("time-step fraction above 1", "TimeStepFraction is 1.5", [&]() {
    filter->SetTimeStepFraction(1.5);
  });
  filter->SetTimeStepFraction(0.9);
  expectError("transfer function with a duplicate scalar", "two points at scalar 2", [&]() {
    filter->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_TRANSFER_FUNCTION);
    filter->RemoveAllDiffusionPoints();
    filter->AddDiffusionPoint(2.0, 1.0);
    filter->AddDiffusionPoint(2.0, 0.5);
  });
  expectError("transfer function with a negative D", "values finite and >= 0", [&]() {
    filter->RemoveAllDiffusionPoints();
    filter->AddDiffusionPoint(0.0, 1.0);
    filter->AddDiffusionPoint(5.0, -1.0);
  });
  // The flat list ParaView sets (count, then each value): an odd count is refused, not cut.
  expectError("transfer function with an odd number of values",
    "DiffusionTransferFunction has 3 values; it takes (scalar, D) pairs", [&]() {
      filter->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_TRANSFER_FUNCTION);
      filter->SetNumberOfDiffusionValues(3);
      filter->SetDiffusionValue(0, 0.0);
      filter->SetDiffusionValue(1, 1.0);
      filter->SetDiffusionValue(2, 6.0);
    });
  filter->SetNumberOfDiffusionValues(4);
  filter->SetDiffusionValue(3, 0.2);
  expectSuccess("the same list completed to two pairs runs");
  expectError("absorption transfer function with an odd number of values",
    "AbsorptionTransferFunction has 1 values; it takes (scalar, Ka) pairs", [&]() {
      filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_TRANSFER_FUNCTION);
      filter->SetNumberOfAbsorptionValues(1);
      filter->SetAbsorptionValue(0, 0.0);
    });
  filter->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_CONSTANT);
  filter->SetNumberOfAbsorptionValues(0);
  {
    // The flat list and AddDiffusionPoint build the same map.
    vtkNew<vtkLightDiffusion> byPoints;
    byPoints->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_TRANSFER_FUNCTION);
    byPoints->AddDiffusionPoint(0.0, 1.0);
    byPoints->AddDiffusionPoint(6.0, 0.2);
    ldtest::Check(byPoints->GetNumberOfDiffusionPoints() == 2 &&
        filter->GetNumberOfDiffusionPoints() == 2,
      "the flat list and AddDiffusionPoint give two points", failures);
  }
  filter->RemoveAllDiffusionPoints();
  filter->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_GRADIENT);
  {
    // Unsorted points are sorted (documented), not refused: the map is the same.
    filter->RemoveAllDiffusionPoints();
    filter->AddDiffusionPoint(6.0, 0.2);
    filter->AddDiffusionPoint(0.0, 1.0);
    expectSuccess("transfer function given out of order is sorted and runs");
    filter->RemoveAllDiffusionPoints();
    filter->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_GRADIENT);
  }
  expectError("NaN seed coordinates only", "None of the 1 seed points", [&]() {
    filter->SetSourceData(MakeSeeds(std::numeric_limits<double>::quiet_NaN(), 1, 1));
  });
  {
    // A 1-voxel image: no diffusion (every axis has one point), only the source and vacuum.
    auto one = vtkSmartPointer<vtkImageData>::New();
    one->SetDimensions(1, 1, 1);
    one->AllocateScalars(VTK_FLOAT, 1);
    *static_cast<float*>(one->GetScalarPointer()) = 3.0f;
    filter->SetInputData(one);
    filter->SetSourceData(MakeSeeds(0, 0, 0));
    filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_EXPLICIT);
    filter->SetTimeStep(0.5);
    observer->Clear();
    const int ok1 = filter->GetExecutive()->Update();
    vtkDataArray* phi = filter->GetOutput()->GetPointData()->GetArray("Fluence");
    // 50 steps of dt 0.5, rate 1, Ka 3e-4 (implicit): just under 25.
    ldtest::Check(ok1 == 1 && phi && phi->GetTuple1(0) > 24.5 && phi->GetTuple1(0) <= 25.0,
      "a 1-voxel image accumulates its source (" + std::to_string(phi ? phi->GetTuple1(0) : -1) + ")",
      failures);
  }
  {
    // A million seeds in a small image: merged per voxel, no blow-up in time or memory.
    auto many = vtkSmartPointer<vtkPolyData>::New();
    vtkNew<vtkPoints> pts;
    pts->SetNumberOfPoints(1000000);
    for (vtkIdType i = 0; i < 1000000; ++i)
    {
      pts->SetPoint(i, (i % 12), (i / 12) % 10, (i / 120) % 8);
    }
    many->SetPoints(pts);
    filter->SetInputData(good);
    filter->SetSourceData(many);
    filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_FRACTION);
    observer->Clear();
    const int okMany = filter->GetExecutive()->Update();
    vtkDataArray* phi = filter->GetOutput()->GetPointData()->GetArray("Fluence");
    ldtest::Check(okMany == 1 && phi && phi->GetRange()[0] > 0, "a million seeds run (every voxel lit)", failures);
  }

  // The limit itself is accepted; a step a hair above it is refused, naming the limit.
  expectSuccess("fraction-of-limit run, to learn the limit");
  const double limit = filter->GetLastStabilityLimit();
  filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_EXPLICIT);
  filter->SetTimeStep(limit);
  observer->Clear();
  ldtest::Check(filter->GetExecutive()->Update() == 1 && observer->Errors.empty(),
    "an explicit step exactly at the limit runs", failures);
  {
    std::ostringstream limitText;
    limitText << std::setprecision(17) << limit;
    expectError("explicit step 1e-9 above the limit", limitText.str().c_str(), [&]() {
      filter->SetTimeStepMode(vtkLightDiffusion::TIME_STEP_EXPLICIT);
      filter->SetTimeStep(limit * (1 + 1e-9));
    });
  }
  expectSuccess("the filter runs correctly again after the errors");

  // A seed outside is reported and ignored while one inside is used.
  auto mixed = MakeSeeds(5, 5, 4);
  mixed->GetPoints()->InsertNextPoint(500, 0, 0);
  filter->SetSourceData(mixed);
  observer->Clear();
  const int ok = filter->GetExecutive()->Update();
  ldtest::Check(ok == 1 && observer->Errors.empty() && !observer->Warnings.empty() &&
      observer->Warnings.front().find("1 of 2 seed points lie outside") != std::string::npos,
    "a seed outside is reported and ignored", failures);

  // The same filter on two inputs in turn, and a second instance: no state bleeds across.
  {
    auto other = MakeImage(1);
    other->SetSpacing(0.7, 1.3, 1.0);
    auto fluence = [](vtkLightDiffusion* f) {
      vtkDataArray* a = f->GetOutput()->GetPointData()->GetArray("Fluence");
      std::vector<double> v;
      for (vtkIdType i = 0; a && i < a->GetNumberOfTuples(); ++i)
      {
        v.push_back(a->GetTuple1(i));
      }
      return v;
    };
    vtkNew<vtkLightDiffusion> a, fresh;
    a->SetSourceData(inside);
    a->SetNumberOfIterations(80);
    a->SetInputData(good);
    a->Update();
    const std::vector<double> first = fluence(a);
    a->SetInputData(other);
    a->Update();
    const std::vector<double> second = fluence(a);
    a->SetInputData(good);
    a->Update();
    const std::vector<double> again = fluence(a);
    fresh->SetSourceData(inside);
    fresh->SetNumberOfIterations(80);
    fresh->SetInputData(other);
    fresh->Update();
    ldtest::Check(!first.empty() && first == again && second == fluence(fresh) && first != second,
      "one filter on two inputs in turn equals fresh filters on each", failures);
  }
  {
    // Radii beyond 2^31 voxels covered nothing (a wrapped double -> int conversion): they must
    // act like one that covers the grid, for the source ball and the automatic neighbourhood.
    auto run = [&](double sourceRadius, double automaticRadius) {
      vtkNew<vtkLightDiffusion> f;
      f->AddObserver(vtkCommand::ErrorEvent, observer);
      f->SetBackend(vtkLightDiffusion::BACKEND_REFERENCE);
      f->SetNumberOfIterations(20);
      f->SetSourceRadius(sourceRadius);
      f->SetAutomaticContrast(automaticRadius > 0.0);
      f->SetAutomaticRadius(automaticRadius);
      f->SetInputData(good);
      f->SetSourceData(inside);
      f->Update();
      std::vector<float> v;
      if (vtkFloatArray* phi =
            vtkFloatArray::SafeDownCast(f->GetOutput()->GetPointData()->GetArray("Fluence")))
      {
        v.assign(phi->GetPointer(0), phi->GetPointer(0) + phi->GetNumberOfValues());
      }
      return v;
    };
    const std::vector<float> covering = run(1000.0, 0.0);
    ldtest::Check(!covering.empty() && run(3e9, 0.0) == covering && run(1e300, 0.0) == covering,
      "SourceRadius 3e9 and 1e300 act like a radius that covers the grid", failures);
    const std::vector<float> wide = run(0.0, 1000.0);
    ldtest::Check(!wide.empty() && run(0.0, 3e9) == wide && run(0.0, 1e300) == wide,
      "AutomaticRadius 3e9 and 1e300 act like a radius that covers the grid", failures);
  }
  {
    // Seeds that honour extents (a structured grid of 2 x 1 x 1 points) are asked for their
    // whole extent, not for the image's update extent that the executive copies to every
    // input: their producer must not report "update extent ... outside the whole extent".
    vtkNew<vtkStructuredGrid> grid;
    grid->SetDimensions(2, 1, 1);
    vtkNew<vtkPoints> p;
    p->InsertNextPoint(5, 5, 4);
    p->InsertNextPoint(6, 5, 4);
    grid->SetPoints(p);
    vtkNew<vtkTrivialProducer> producer;
    producer->SetOutput(grid);
    vtkNew<ldtest::MessageObserver> upstream;
    producer->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, upstream);
    producer->AddObserver(vtkCommand::ErrorEvent, upstream);
    vtkNew<vtkLightDiffusion> f;
    f->SetNumberOfIterations(20);
    f->SetInputData(good);
    f->SetSourceConnection(producer->GetOutputPort());
    f->UpdateInformation();
    const int okGrid = f->UpdateExtent(good->GetExtent());
    vtkDataArray* phi = f->GetOutput()->GetPointData()->GetArray("Fluence");
    ldtest::Check(okGrid == 1 && phi && upstream->Errors.empty(),
      "structured-grid seeds run without an extent error upstream (" +
        (upstream->Errors.empty() ? std::string("none") : upstream->Errors.front()) + ")",
      failures);
  }
  return failures == 0 ? 0 : 1;
}
