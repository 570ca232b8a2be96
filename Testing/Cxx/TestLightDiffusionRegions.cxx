// SPDX-License-Identifier: BSD-3-Clause
// Regions, automatic medium and seed labels: bad input for the new properties is refused with
// a clear error (and the filter recovers), the region is off by default, ld::Region's numbers
// match hand-computed ones, and one run per label adds up to the run with all seeds
// (superposition: the equation is linear in the sources).
#include "vtkLightDiffusion.h"

#include "ldRegion.h"
#include "ldTestUtilities.h"

#include "vtkDoubleArray.h"
#include "vtkExecutive.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkIntArray.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkUnsignedCharArray.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace
{
// A slab of low values (a "structure") in a bright background, with a step edge.
vtkSmartPointer<vtkImageData> MakeImage(bool constant = false)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(16, 12, 10);
  vtkNew<vtkFloatArray> s;
  s->SetName("CT");
  s->SetNumberOfTuples(image->GetNumberOfPoints());
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 16; ++i)
      {
        const bool inside = constant || (j >= 4 && j <= 7 && k >= 3 && k <= 6);
        // A little deterministic "noise" inside, none at all in the constant image.
        const float noise = constant ? 0.0f : static_cast<float>((i * 7 + j * 3 + k) % 5);
        s->SetValue(i + 16 * (j + 12 * k), inside ? -1000.0f + noise : 40.0f);
      }
  image->GetPointData()->SetScalars(s);
  return image;
}

vtkSmartPointer<vtkPolyData> MakeSeeds(const std::vector<std::array<double, 3>>& points,
  vtkDataArray* labels = nullptr)
{
  auto seeds = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> p;
  for (const auto& x : points)
  {
    p->InsertNextPoint(x[0], x[1], x[2]);
  }
  seeds->SetPoints(p);
  if (labels)
  {
    seeds->GetPointData()->AddArray(labels);
  }
  return seeds;
}

vtkSmartPointer<vtkIntArray> IntLabels(const std::vector<int>& values)
{
  auto a = vtkSmartPointer<vtkIntArray>::New();
  a->SetName("label");
  for (int v : values)
  {
    a->InsertNextValue(v);
  }
  return a;
}
}

int TestLightDiffusionRegions(int, char*[])
{
  int failures = 0;

  // --- ld::Region against hand-computed values -------------------------------------------
  {
    const float phi[5] = { 0.0f, 1e-5f, 1e-3f, 0.1f, 1.0f };
    std::vector<float> lin, lg;
    ld::Region::Normalize(phi, 5, ld::Region::Scale::Linear, 4.0, lin);
    ld::Region::Normalize(phi, 5, ld::Region::Scale::Logarithmic, 4.0, lg);
    // log: 1 + log10(r)/4 -> r = 1e-5: -0.25 -> 0; 1e-3: 0.25; 0.1: 0.75; 1: 1.
    ldtest::Check(std::abs(lin[3] - 0.1f) < 1e-7f && lg[0] == 0.0f && lg[1] == 0.0f &&
        std::abs(lg[2] - 0.25f) < 1e-6f && std::abs(lg[3] - 0.75f) < 1e-6f && lg[4] == 1.0f,
      "Normalize: linear and logarithmic (4 decades) values", failures);
    std::vector<unsigned char> region;
    ld::Region::Threshold(lg, 0.5, region);
    ldtest::Check(region == std::vector<unsigned char>({ 0, 0, 0, 1, 1 }), "Threshold at 0.5", failures);
    const unsigned char p[6] = { 1, 1, 1, 0, 0, 1 }, t[6] = { 1, 1, 0, 1, 0, 0 };
    const ld::Region::Overlap o = ld::Region::Compare(p, t, 6);
    // |P| = 4, |T| = 3, common 2: Dice 4/7, leak 2/4.
    ldtest::Check(std::abs(o.Dice - 4.0 / 7.0) < 1e-12 && std::abs(o.Leak - 0.5) < 1e-12,
      "Compare: Dice 4/7 and leak 1/2", failures);
  }

  // --- the filter ---------------------------------------------------------------------------
  vtkNew<vtkLightDiffusion> filter;
  vtkNew<ldtest::MessageObserver> observer;
  filter->AddObserver(vtkCommand::ErrorEvent, observer);
  filter->AddObserver(vtkCommand::WarningEvent, observer);
  filter->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
  filter->SetGradientContrast(20.0);
  vtkSmartPointer<vtkImageData> good = MakeImage();
  auto inside = MakeSeeds({ { 3.0, 5.5, 4.5 } });

  auto reset = [&]() {
    filter->SetInputData(good);
    filter->SetSourceData(inside);
    filter->SetRegionThreshold(0.0);
    filter->SetRegionScale(1);
    filter->SetRegionDecades(4.0);
    filter->SetAutomaticContrast(false);
    filter->SetAutomaticAbsorption(false);
    filter->SetAutomaticRadius(0.0);
    filter->SetSeedLabelArray("");
    filter->SetRegionRelays(0);
  };
  auto expectError = [&](const char* what, const char* needle, const std::function<void()>& setup) {
    reset();
    setup();
    ldtest::ExpectRefusal(filter, observer, what, needle, failures);
  };
  auto run = [&]() {
    observer->Clear();
    filter->Modified();
    return filter->GetExecutive()->Update() == 1 && observer->Errors.empty();
  };

  reset();
  ldtest::Check(run() && !filter->GetOutput()->GetPointData()->GetArray("Region") &&
      !filter->GetOutput()->GetPointData()->GetArray("DominantSeed"),
    "off by default: no Region, no DominantSeed", failures);

  expectError("RegionThreshold below 0", "RegionThreshold is -0.1", [&]() { filter->SetRegionThreshold(-0.1); });
  expectError("RegionThreshold above 1", "RegionThreshold is 1.5", [&]() { filter->SetRegionThreshold(1.5); });
  expectError("RegionThreshold NaN", "RegionThreshold is nan",
    [&]() { filter->SetRegionThreshold(std::numeric_limits<double>::quiet_NaN()); });
  expectError("RegionDecades 0", "RegionDecades is 0", [&]() {
    filter->SetRegionThreshold(0.5);
    filter->SetRegionDecades(0.0);
  });
  expectError("RegionScale 7", "RegionScale is 7", [&]() { filter->SetRegionScale(7); });
  expectError("RegionRelays -1", "RegionRelays is -1", [&]() { filter->SetRegionRelays(-1); });
  expectError("RegionRelays 17", "RegionRelays is 17", [&]() { filter->SetRegionRelays(17); });
  expectError("AutomaticRadius negative", "AutomaticRadius is -2", [&]() { filter->SetAutomaticRadius(-2.0); });
  expectError("seed label array missing", "no point array \"label\"", [&]() {
    filter->SetSeedLabelArray("label");
  });
  expectError("seed label array of floats", "must be a single-component integer array", [&]() {
    vtkNew<vtkFloatArray> f;
    f->SetName("label");
    f->InsertNextValue(1.0f);
    filter->SetSourceData(MakeSeeds({ { 3.0, 5.5, 4.5 } }, f));
    filter->SetSeedLabelArray("label");
  });
  expectError("seed label 0", "has label 0", [&]() {
    filter->SetSourceData(MakeSeeds({ { 3.0, 5.5, 4.5 }, { 12.0, 5.5, 4.5 } }, IntLabels({ 1, 0 })));
    filter->SetSeedLabelArray("label");
  });
  expectError("automatic contrast on a constant image", "no gradient around the seeds", [&]() {
    filter->SetInputData(MakeImage(true));
    filter->SetAutomaticContrast(true);
  });
  expectError("a label whose seeds all lie outside", "The run for seed label 2", [&]() {
    filter->SetSourceData(MakeSeeds({ { 3.0, 5.5, 4.5 }, { 300.0, 5.5, 4.5 } }, IntLabels({ 1, 2 })));
    filter->SetSeedLabelArray("label");
  });

  // Recovery, and a region with its diagnostics.
  reset();
  filter->SetRegionThreshold(0.5);
  filter->SetAutomaticContrast(true);
  filter->SetAutomaticAbsorption(true);
  filter->SetBoundaryCondition(vtkLightDiffusion::BOUNDARY_REFLECTIVE); // the slab meets the faces
  bool ok = run();
  filter->SetBoundaryCondition(vtkLightDiffusion::BOUNDARY_VACUUM);
  vtkUnsignedCharArray* region =
    vtkUnsignedCharArray::SafeDownCast(filter->GetOutput()->GetPointData()->GetArray("Region"));
  vtkFieldData* fd = filter->GetOutput()->GetFieldData();
  bool binary = region != nullptr;
  vtkIdType in = 0, inSlab = 0;
  for (vtkIdType i = 0; region && i < region->GetNumberOfTuples(); ++i)
  {
    binary = binary && region->GetValue(i) <= 1;
    in += region->GetValue(i);
    const int j = static_cast<int>((i / 16) % 12), k = static_cast<int>(i / (16 * 12));
    inSlab += region->GetValue(i) && j >= 4 && j <= 7 && k >= 3 && k <= 6;
  }
  ldtest::Check(ok && binary && in > 0, "recovers; Region is unsigned char 0/1 and not empty", failures);
  // The slab is 16 x 4 x 4 = 256 points; the region must be inside it and fill over half of it
  // (its outer ring of points sits on the step, where the edge-stopping D is ~0: measured 192).
  ldtest::Check(in == inSlab && in >= 160, "the region is the seeded slab: " + std::to_string(in) +
      " points, " + std::to_string(inSlab) + " in the slab of 256", failures);
  ldtest::Check(fd->GetArray("LightDiffusionGradientContrast") && fd->GetArray("LightDiffusionEdgeFlowFraction") &&
      fd->GetAbstractArray("LightDiffusionRegionAdvice") &&
      std::abs(fd->GetArray("LightDiffusionGradientContrast")->GetComponent(0, 0) -
        filter->GetLastGradientContrast()) < 1e-12 &&
      filter->GetLastGradientContrast() != 20.0,
    "field data: chosen kappa (" + std::to_string(filter->GetLastGradientContrast()) +
      "), edge flow and advice", failures);

  // Relays (RegionRelays 8) change the Region only, never Fluence (the same bits), keep the
  // region without relays, and stop at the slab's walls like the first light.
  {
    std::vector<float> before(static_cast<std::size_t>(good->GetNumberOfPoints()));
    vtkFloatArray* fluence =
      vtkFloatArray::SafeDownCast(filter->GetOutput()->GetPointData()->GetArray("Fluence"));
    std::copy(fluence->GetPointer(0), fluence->GetPointer(0) + before.size(), before.begin());
    std::vector<unsigned char> first(region->GetPointer(0), region->GetPointer(0) + before.size());
    filter->SetRegionRelays(8);
    filter->SetBoundaryCondition(vtkLightDiffusion::BOUNDARY_REFLECTIVE);
    const bool relayed = run();
    filter->SetBoundaryCondition(vtkLightDiffusion::BOUNDARY_VACUUM);
    filter->SetRegionRelays(0);
    fluence = vtkFloatArray::SafeDownCast(filter->GetOutput()->GetPointData()->GetArray("Fluence"));
    region =
      vtkUnsignedCharArray::SafeDownCast(filter->GetOutput()->GetPointData()->GetArray("Region"));
    bool same = relayed && fluence && region;
    bool keeps = same, walled = same;
    for (std::size_t i = 0; same && i < before.size(); ++i)
    {
      same = same && fluence->GetValue(i) == before[i];
      keeps = keeps && (!first[i] || region->GetValue(i));
      const int j = static_cast<int>((i / 16) % 12), k = static_cast<int>(i / (16 * 12));
      walled = walled && (!region->GetValue(i) || (j >= 4 && j <= 7 && k >= 3 && k <= 6));
    }
    ldtest::Check(same && keeps && walled,
      "relays: Fluence unchanged, the first region kept, the slab's walls hold", failures);
  }

  // --- labels: superposition -------------------------------------------------------------
  for (int solver : { vtkLightDiffusion::SOLVER_TIME_STEPPING, vtkLightDiffusion::SOLVER_STEADY_STATE })
  {
    reset();
    filter->SetSolver(solver);
    filter->SetConvergenceTolerance(solver == vtkLightDiffusion::SOLVER_STEADY_STATE ? 1e-8 : 0.0);
    filter->SetNumberOfIterations(solver == vtkLightDiffusion::SOLVER_STEADY_STATE ? 0 : 150);
    filter->SetPrecision(vtkLightDiffusion::PRECISION_DOUBLE);
    const std::vector<std::array<double, 3>> two = { { 3.0, 5.5, 4.5 }, { 12.0, 1.0, 1.0 } };
    filter->SetSourceData(MakeSeeds(two));
    ok = run();
    vtkNew<vtkFloatArray> both;
    both->DeepCopy(filter->GetOutput()->GetPointData()->GetArray("Fluence"));
    filter->SetSourceData(MakeSeeds(two, IntLabels({ 1, 2 })));
    filter->SetSeedLabelArray("label");
    ok = run() && ok;
    vtkPointData* pd = filter->GetOutput()->GetPointData();
    vtkDataArray* f1 = pd->GetArray("Fluence_1");
    vtkDataArray* f2 = pd->GetArray("Fluence_2");
    vtkDataArray* sum = pd->GetArray("Fluence");
    vtkIntArray* dominant = vtkIntArray::SafeDownCast(pd->GetArray("DominantSeed"));
    double d = 0.0, n = 0.0, ds = 0.0;
    bool dominantOk = dominant != nullptr;
    for (vtkIdType i = 0; f1 && f2 && sum && i < both->GetNumberOfTuples(); ++i)
    {
      const double a = f1->GetComponent(i, 0), b = f2->GetComponent(i, 0);
      d += (a + b - both->GetValue(i)) * (a + b - both->GetValue(i));
      ds += (sum->GetComponent(i, 0) - a - b) * (sum->GetComponent(i, 0) - a - b);
      n += both->GetValue(i) * static_cast<double>(both->GetValue(i));
    }
    // DominantSeed at the seeds' voxels: their own label.
    if (dominant)
    {
      dominantOk = dominant->GetValue(3 + 16 * (6 + 12 * 5)) == 1 && dominant->GetValue(12 + 16 * (1 + 12 * 1)) == 2;
    }
    const double rel = n > 0 ? std::sqrt(d / n) : 1.0;
    vtkDataArray* labels = filter->GetOutput()->GetFieldData()->GetArray("LightDiffusionLabels");
    ldtest::Check(ok && f1 && f2 && rel < 1e-6 && ds <= 1e-12 * n && dominantOk && labels &&
        labels->GetNumberOfTuples() == 2,
      std::string(solver == vtkLightDiffusion::SOLVER_STEADY_STATE ? "steady state" : "FTCS") +
        ": Fluence_1 + Fluence_2 = the run with both seeds (rel. L2 " + std::to_string(rel) +
        "), DominantSeed is each seed's label at its voxel",
      failures);
  }
  return failures == 0 ? 0 : 1;
}
