// SPDX-License-Identifier: BSD-3-Clause
// Watching the propagation: advertised time steps, incremental continuation (single runs and
// per-label runs), the history table's energy balance, and abort then re-run.
#include "vtkLightDiffusion.h"

#include "ldTestUtilities.h"

#include "vtkCommand.h"
#include "vtkFloatArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkIntArray.h"
#include "vtkInformation.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkTable.h"

#include <map>
#include <sstream>

namespace
{
vtkSmartPointer<vtkImageData> Volume()
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(28, 24, 20);
  image->SetSpacing(1.0, 1.1, 0.9);
  vtkNew<vtkFloatArray> s;
  s->SetName("s");
  s->SetNumberOfTuples(image->GetNumberOfPoints());
  for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
  {
    s->SetValue(i, static_cast<float>(30.0 * ((i % 28) > 18)));
  }
  image->GetPointData()->SetScalars(s);
  return image;
}

std::vector<float> Fluence(vtkLightDiffusion* f)
{
  vtkFloatArray* a = vtkFloatArray::SafeDownCast(f->GetOutput()->GetPointData()->GetArray("Fluence"));
  return a ? std::vector<float>(a->GetPointer(0), a->GetPointer(0) + a->GetNumberOfValues())
           : std::vector<float>();
}

class Aborter : public vtkCommand
{
public:
  static Aborter* New() { return new Aborter; }
  void Execute(vtkObject* caller, unsigned long, void* data) override
  {
    if (this->Armed && *static_cast<double*>(data) > 0.3)
    {
      static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
      this->Armed = false;
    }
  }
  bool Armed = false;
};

// Per-label runs (SeedLabelArray) stepped through frames 20, 40, ..., 100 continue each label
// frame to frame: every frame equals the same frame run from tau = 0 on a fresh filter, and
// the frames cost 100 iterations per label in all instead of 300. Moving one label's seed
// restarts that label only.
template <typename Make>
int LabelFrames(const std::string& name, const Make& make)
{
  int failures = 0;
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(8, 12, 9);
  points->InsertNextPoint(20, 6, 12);
  points->InsertNextPoint(22, 16, 6);
  vtkNew<vtkIntArray> label;
  label->SetName("label");
  for (int v : { 1, 2, 2 })
  {
    label->InsertNextValue(v);
  }
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(points);
  seeds->GetPointData()->AddArray(label);
  auto labelled = [&](vtkPolyData* s) {
    auto f = make(100, 20);
    f->SetSourceData(s);
    f->SetSeedLabelArray("label");
    f->SetComputeIrradiance(true);
    return f;
  };
  auto arrays = [](vtkLightDiffusion* f) {
    std::vector<float> all;
    for (const char* a : { "Fluence_1", "Fluence_2", "Fluence", "Irradiance" })
    {
      vtkFloatArray* v = vtkFloatArray::SafeDownCast(f->GetOutput()->GetPointData()->GetArray(a));
      if (v)
      {
        all.insert(all.end(), v->GetPointer(0), v->GetPointer(0) + v->GetNumberOfValues());
      }
    }
    return all;
  };
  auto ran = [](vtkLightDiffusion* f, int index) {
    vtkDataArray* a = f->GetOutput()->GetFieldData()->GetArray("LightDiffusionLabelIterationsRun");
    return a && index < a->GetNumberOfTuples() ? a->GetComponent(index, 0) : -1.0;
  };
  // The C++ reference repeats the same operations in the same order: bit for bit. OpenCL may
  // group the steps of a frame into other launches: within fp32 rounding of <= 100 steps.
  const double tolerance = name == "OpenCL" ? 1e-6 : 0.0;
  auto stepped = labelled(seeds);
  double iterations = 0.0, worst = 0.0;
  bool same = true;
  for (int t = 20; t <= 100; t += 20)
  {
    stepped->UpdateTimeStep(t);
    auto scratch = labelled(seeds);
    scratch->UpdateTimeStep(t);
    const std::vector<float> a = arrays(stepped), b = arrays(scratch);
    const double e = a.size() == b.size() && !a.empty() ? ldtest::RelativeL2(a, b) : 1.0;
    worst = std::max(worst, e);
    same = same && a.size() == 6 * static_cast<std::size_t>(scratch->GetOutput()->GetNumberOfPoints()) && e <= tolerance;
    iterations += ran(stepped, 0) + ran(stepped, 1);
  }
  std::ostringstream m;
  m << name << ": labelled frames 20..100 equal each frame from scratch (worst rel. L2 " << worst
    << ", allowed " << tolerance << ") and ran " << iterations << " iterations (2 labels x 100)";
  ldtest::Check(same && iterations == 200.0, m.str(), failures);

  // Label 2's second seed moves: label 2 starts again at the same frame, label 1 runs nothing.
  points->SetPoint(2, 21, 17, 6);
  points->Modified();
  stepped->UpdateTimeStep(100);
  auto scratch = labelled(seeds);
  scratch->UpdateTimeStep(100);
  const double e = ldtest::RelativeL2(arrays(stepped), arrays(scratch));
  std::ostringstream moved;
  moved << name << ": a moved seed of label 2 restarts label 2 only (iterations run " << ran(stepped, 0)
        << " and " << ran(stepped, 1) << "; rel. L2 " << e << ")";
  ldtest::Check(ran(stepped, 0) == 0.0 && ran(stepped, 1) == 100.0 && e <= tolerance, moved.str(), failures);
  // Going back restarts every label.
  stepped->UpdateTimeStep(40);
  ldtest::Check(ran(stepped, 0) == 40.0 && ran(stepped, 1) == 40.0,
    name + ": an earlier labelled frame restarts every label", failures);
  return failures;
}
}

int TestLightDiffusionTime(int, char*[])
{
  int failures = 0;
  vtkSmartPointer<vtkImageData> image = Volume();
  vtkNew<vtkPoints> p;
  p->InsertNextPoint(8, 12, 9);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(p);
  for (int backend : { vtkLightDiffusion::BACKEND_OPENCL, vtkLightDiffusion::BACKEND_REFERENCE })
  {
    const std::string name = backend == vtkLightDiffusion::BACKEND_OPENCL ? "OpenCL" : "C++";
    auto make = [&](int iterations, int perStep) {
      auto f = vtkSmartPointer<vtkLightDiffusion>::New();
      f->SetBackend(backend);
      f->SetInputData(image);
      f->SetSourceData(seeds);
      f->SetGradientContrast(5.0);
      f->SetNumberOfIterations(iterations);
      f->SetIterationsPerTimeStep(perStep);
      f->SetComputeIrradiance(false);
      return f;
    };
    auto timed = make(200, 50);
    timed->UpdateInformation();
    vtkInformation* info = timed->GetOutputInformation(0);
    const int n = info->Length(vtkStreamingDemandDrivenPipeline::TIME_STEPS());
    const double* steps = info->Get(vtkStreamingDemandDrivenPipeline::TIME_STEPS());
    ldtest::Check(n == 5 && steps[0] == 0 && steps[1] == 50 && steps[4] == 200,
      name + ": time steps 0, 50, ..., 200 advertised", failures);

    // Reference frames: one-shot runs of exactly t iterations.
    std::map<int, std::vector<float>> reference;
    for (int t : { 50, 100, 200 })
    {
      auto once = make(t, 0);
      once->SetConvergenceTolerance(0.0);
      once->Update();
      reference[t] = Fluence(once);
    }
    auto frame = [&](vtkLightDiffusion* f, int t) {
      f->UpdateTimeStep(t);
      return Fluence(f);
    };
    // In order: each frame continues from the previous one.
    bool inOrder = true;
    for (int t : { 50, 100, 200 })
    {
      inOrder = inOrder && ldtest::RelativeL2(frame(timed, t), reference[t]) < 1e-6;
    }
    ldtest::Check(inOrder && timed->GetNumberOfSolverStarts() == 1 && timed->GetTotalIterationsRun() == 200,
      name + ": frames 50, 100, 200 in order match one-shot runs, one start, 200 iterations in all (" +
        std::to_string(timed->GetTotalIterationsRun()) + ")",
      failures);
    // Out of order: back to 50 restarts; the frames still match.
    const bool back = ldtest::RelativeL2(frame(timed, 50), reference[50]) < 1e-6;
    const bool forth = ldtest::RelativeL2(frame(timed, 100), reference[100]) < 1e-6;
    ldtest::Check(back && forth && timed->GetNumberOfSolverStarts() == 2,
      name + ": frames out of order (200, 50, 100) match, going back restarted once", failures);
    // Changing a parameter invalidates the cache.
    timed->SetGradientContrast(6.0);
    frame(timed, 200);
    ldtest::Check(timed->GetNumberOfSolverStarts() == 3, name + ": a parameter change restarts", failures);

    // History: the energy columns balance at every row (check interval 1: exact), to the
    // bound README.md (Guarantees) states: 5e-6 of the injected energy with OpenCL fp32 (its
    // sums are per row in float; measured here <= 1e-7, elsewhere up to 1.8e-6 with an
    // impulse), 1e-12 with the C++ reference (double; measured 1.3e-14).
    const double balanceBound = backend == vtkLightDiffusion::BACKEND_OPENCL ? 5e-6 : 1e-12;
    for (int emission : { vtkLightDiffusion::EMISSION_CONTINUOUS, vtkLightDiffusion::EMISSION_IMPULSE })
    for (int boundary : { vtkLightDiffusion::BOUNDARY_VACUUM, vtkLightDiffusion::BOUNDARY_REFLECTIVE })
    {
      auto h = make(150, 0);
      h->SetEmissionMode(emission);
      h->SetBoundaryCondition(boundary);
      h->SetAbsorptionCoefficient(0.01);
      h->SetConvergenceTolerance(0.0);
      h->SetConvergenceCheckInterval(1);
      h->SetComputeHistory(true);
      h->Update();
      vtkTable* table = vtkTable::SafeDownCast(h->GetOutputDataObject(1));
      double worst = 0.0;
      vtkIdType rows = table ? table->GetNumberOfRows() : 0;
      for (vtkIdType r = 0; r < rows; ++r)
      {
        const double total = table->GetValueByName(r, "TotalEnergy").ToDouble();
        const double injected = table->GetValueByName(r, "InjectedEnergy").ToDouble();
        const double lost = table->GetValueByName(r, "AbsorbedEnergy").ToDouble() +
          table->GetValueByName(r, "OutflowEnergy").ToDouble();
        worst = std::max(worst, std::abs(injected - total - lost) / injected);
      }
      std::ostringstream m;
      m << name << (emission ? ", impulse" : ", continuous") << (boundary ? ", reflective" : ", vacuum")
        << ": history has " << rows << " rows; injected - total = absorbed + outflow within "
        << worst << " < " << balanceBound << " of the injected energy";
      ldtest::Check(rows == 150 && worst < balanceBound, m.str(), failures);
    }

    failures += LabelFrames(name, make);

    // Abort part-way, then request again: the result equals an uninterrupted run.
    auto a = make(300, 0);
    a->SetConvergenceTolerance(0.0);
    a->SetConvergenceCheckInterval(10);
    vtkNew<Aborter> aborter;
    a->AddObserver(vtkCommand::ProgressEvent, aborter);
    aborter->Armed = true;
    a->Update();
    const int stopped = a->GetLastIterations();
    a->SetAbortExecute(0);
    a->GetOutputInformation(0)->Set(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP(), 0.0);
    a->Modified();
    a->Update();
    auto whole = make(300, 0);
    whole->SetConvergenceTolerance(0.0);
    whole->Update();
    const double e = ldtest::RelativeL2(Fluence(a), Fluence(whole));
    std::ostringstream m;
    m << name << ": aborted after " << stopped << " of 300 iterations; re-run matches (" << e << ")";
    ldtest::Check(stopped < 300 && stopped > 0 && e < 1e-6, m.str(), failures);
  }
  return failures == 0 ? 0 : 1;
}
