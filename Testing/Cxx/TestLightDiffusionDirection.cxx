// SPDX-License-Identifier: BSD-3-Clause
// Images with a direction matrix (VTK 9.2): seeds are placed through it, Irradiance comes out
// in world axes (E_world = R E_index, also in the per-label runs), and the time-step cache
// restarts when only the direction changes; the panel's seed source (vtkLightDiffusionSeedSource)
// seeds the world centre of the whole extent until its Center is set.
#include "vtkLightDiffusion.h"
#include "vtkLightDiffusionSeedSource.h"

#include "ldTestUtilities.h"

#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkIntArray.h"
#include "vtkMatrix3x3.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSmartPointer.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace
{
// A cyclic permutation of the axes, a proper rotation: index (i, j, k) lies at world (k, i, j).
const double Rotation[9] = { 0, 0, 1, 1, 0, 0, 0, 1, 0 };

vtkSmartPointer<vtkImageData> MakeImage(bool rotated)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(9, 9, 9);
  image->SetSpacing(1.0, 1.0, 1.0);
  if (rotated)
  {
    image->SetDirectionMatrix(Rotation);
  }
  vtkNew<vtkFloatArray> s;
  s->SetName("density");
  s->SetNumberOfTuples(image->GetNumberOfPoints());
  for (vtkIdType p = 0; p < s->GetNumberOfTuples(); ++p)
  {
    s->SetValue(p, static_cast<float>((p % 9) * 0.3 + ((p / 81) % 9) * 0.1));
  }
  image->GetPointData()->SetScalars(s);
  return image;
}

// Seeds at the given world points, with labels 1, 2, ...
vtkSmartPointer<vtkPolyData> MakeSeeds(const std::vector<std::vector<double>>& at)
{
  auto seeds = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> points;
  vtkNew<vtkIntArray> labels;
  labels->SetName("label");
  for (std::size_t s = 0; s < at.size(); ++s)
  {
    points->InsertNextPoint(at[s].data());
    labels->InsertNextValue(static_cast<int>(s) + 1);
  }
  seeds->SetPoints(points);
  seeds->GetPointData()->AddArray(labels);
  return seeds;
}

std::vector<double> Rotate(const std::vector<double>& x)
{
  std::vector<double> y(3, 0.0);
  for (int a = 0; a < 3; ++a)
  {
    for (int b = 0; b < 3; ++b)
    {
      y[a] += Rotation[3 * a + b] * x[b];
    }
  }
  return y;
}

std::vector<float> Values(vtkLightDiffusion* f, const char* name)
{
  vtkFloatArray* a = vtkFloatArray::SafeDownCast(f->GetOutput()->GetPointData()->GetArray(name));
  return a ? std::vector<float>(a->GetPointer(0), a->GetPointer(0) + a->GetNumberOfValues())
           : std::vector<float>();
}

vtkSmartPointer<vtkLightDiffusion> MakeFilter()
{
  auto f = vtkSmartPointer<vtkLightDiffusion>::New();
  f->SetBackend(vtkLightDiffusion::BACKEND_REFERENCE);
  f->SetNumberOfIterations(40);
  f->SetSourceRadius(1.5);
  return f;
}

// The largest difference of R e_index from e_world, relative to the largest |e|.
double RotatedDifference(const std::vector<float>& index, const std::vector<float>& world)
{
  if (index.empty() || index.size() != world.size())
  {
    return 1e300;
  }
  double worst = 0.0, scale = 0.0;
  for (std::size_t p = 0; p < index.size(); p += 3)
  {
    const std::vector<double> e = Rotate({ index[p], index[p + 1], index[p + 2] });
    for (int a = 0; a < 3; ++a)
    {
      worst = std::max(worst, std::abs(e[a] - world[p + a]));
      scale = std::max(scale, std::abs(e[a]));
    }
  }
  return scale > 0.0 ? worst / scale : 1e300;
}
}

int TestLightDiffusionDirection(int, char*[])
{
  int failures = 0;
  const std::vector<std::vector<double>> seedsIndex = { { 2, 4, 6 }, { 6, 3, 2 } };
  std::vector<std::vector<double>> seedsWorld;
  for (const auto& s : seedsIndex)
  {
    seedsWorld.push_back(Rotate(s));
  }
  for (int labelled = 0; labelled < 2; ++labelled)
  {
    // The same discrete problem twice: unrotated, and rotated with the seeds rotated along.
    vtkSmartPointer<vtkLightDiffusion> plain = MakeFilter(), turned = MakeFilter();
    if (labelled)
    {
      plain->SetSeedLabelArray("label");
      turned->SetSeedLabelArray("label");
    }
    plain->SetInputData(MakeImage(false));
    plain->SetSourceData(MakeSeeds(seedsIndex));
    turned->SetInputData(MakeImage(true));
    turned->SetSourceData(MakeSeeds(seedsWorld));
    plain->Update();
    turned->Update();
    const std::string what = labelled ? " (per-label runs)" : "";
    const std::vector<float> phi = Values(plain, "Fluence");
    ldtest::Check(!phi.empty() && phi == Values(turned, "Fluence"),
      "the rotated image has the same Fluence" + what, failures);
    const double d = RotatedDifference(Values(plain, "Irradiance"), Values(turned, "Irradiance"));
    ldtest::Check(d < 1e-6,
      "Irradiance is in world axes: R E_index (difference " + std::to_string(d) + ")" + what,
      failures);
  }
  {
    // A time series continues a cached state only if the direction is unchanged: here the
    // seeds stay at the same world point, which a rotation moves to other voxels.
    vtkSmartPointer<vtkImageData> image = MakeImage(false);
    vtkSmartPointer<vtkPolyData> seeds = MakeSeeds({ { 2, 4, 6 } });
    vtkSmartPointer<vtkLightDiffusion> timed = MakeFilter();
    timed->SetIterationsPerTimeStep(10);
    timed->SetInputData(image);
    timed->SetSourceData(seeds);
    timed->UpdateTimeStep(20);
    image->SetDirectionMatrix(Rotation);
    timed->UpdateTimeStep(30);
    vtkSmartPointer<vtkLightDiffusion> fresh = MakeFilter();
    fresh->SetIterationsPerTimeStep(10);
    fresh->SetInputData(MakeImage(true));
    fresh->SetSourceData(seeds);
    fresh->UpdateTimeStep(30);
    const std::vector<float> phi = Values(fresh, "Fluence");
    ldtest::Check(!phi.empty() && phi == Values(timed, "Fluence"),
      "a change of direction restarts the time series (no frame continues the unrotated state)",
      failures);
  }
  {
    // The panel's seed source, Center untouched: one seed at the centre of the whole extent, in
    // world coordinates through the origin and the direction; once Center is set, exactly there.
    auto image = MakeImage(true);
    image->SetOrigin(5.0, -3.0, 2.0);
    const std::vector<double> r = Rotate({ 4.0, 4.0, 4.0 });
    const std::vector<double> centre = { 5.0 + r[0], -3.0 + r[1], 2.0 + r[2] };
    vtkNew<vtkLightDiffusionSeedSource> source;
    vtkSmartPointer<vtkLightDiffusion> followed = MakeFilter(), given = MakeFilter();
    followed->SetInputData(image);
    followed->SetSourceConnection(source->GetOutputPort());
    given->SetInputData(image);
    given->SetSourceData(MakeSeeds({ centre }));
    followed->Update();
    given->Update();
    const std::vector<float> phi = Values(followed, "Fluence");
    ldtest::Check(source->GetAtDataCentre() && !phi.empty() && phi == Values(given, "Fluence"),
      "the seed source's default seed is at the centre of a rotated, shifted image", failures);
    const std::vector<double> elsewhere = { centre[0] + 1.0, centre[1] - 2.0, centre[2] };
    source->SetCenter(elsewhere.data());
    followed->Update();
    given->SetSourceData(MakeSeeds({ elsewhere }));
    given->Update();
    const std::vector<float> moved = Values(followed, "Fluence");
    ldtest::Check(!source->GetAtDataCentre() && !moved.empty() && moved != phi &&
        moved == Values(given, "Fluence"),
      "once its Center is set, the seed is there", failures);
  }
  return failures == 0 ? 0 : 1;
}
