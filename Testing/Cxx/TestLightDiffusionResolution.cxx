// SPDX-License-Identifier: BSD-3-Clause
// ResolutionFactor: solving on a grid coarser by 2 or 4 and interpolating back stays close to
// the full-resolution steady state away from the source (error growing with the factor), keeps
// a D = 0 wall closed, and interpolates exactly where coarse and fine points coincide.
#include "vtkLightDiffusion.h"

#include "ldCoarsening.h"
#include "ldTestUtilities.h"

#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"

#include <sstream>

int TestLightDiffusionResolution(int, char*[])
{
  int failures = 0;
  // Interpolation is exact on coarse points and linear in between.
  {
    const int cd[3] = { 3, 2, 1 }, fd[3] = { 5, 3, 1 };
    const float coarse[6] = { 0, 2, 4, 10, 12, 14 };
    float fine[15];
    ld::Coarsening::Interpolate(coarse, cd, 2, 1, fd, fine);
    ldtest::Check(fine[0] == 0 && fine[1] == 1 && fine[4] == 4 && fine[5] == 5 && fine[10] == 10 &&
        fine[14] == 14,
      "trilinear interpolation: exact at coarse points, linear between", failures);
  }
  const int n = 65;
  vtkNew<vtkImageData> image;
  image->SetDimensions(n, n, n);
  vtkNew<vtkFloatArray> d;
  d->SetName("D");
  d->SetNumberOfTuples(image->GetNumberOfPoints());
  d->FillValue(1.0f);
  image->GetPointData()->AddArray(d);
  vtkNew<vtkPoints> p;
  p->InsertNextPoint(32, 32, 32);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(p);
  auto solve = [&](int factor, vtkImageData* input) {
    auto f = vtkSmartPointer<vtkLightDiffusion>::New();
    f->SetInputData(input);
    f->SetSourceData(seeds);
    f->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_ARRAY);
    f->SetInputArrayToProcess(1, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "D");
    f->SetAbsorptionCoefficient(0.02);
    f->SetSourceRadius(2.5);
    f->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
    f->SetConvergenceTolerance(1e-7);
    f->SetResolutionFactor(factor);
    f->SetComputeIrradiance(false);
    f->Update();
    vtkDataArray* a = f->GetOutput()->GetPointData()->GetArray("Fluence");
    std::vector<double> v;
    for (vtkIdType i = 0; a && i < a->GetNumberOfTuples(); ++i)
    {
      v.push_back(a->GetTuple1(i));
    }
    return v;
  };
  const std::vector<double> full = solve(1, image);
  double previous = 0.0;
  for (int factor : { 2, 4 })
  {
    const std::vector<double> coarse = solve(factor, image);
    // Compare away from the source (r >= 8 voxels), where the field is smooth.
    double num = 0, den = 0;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
          const double r2 = (i - 32.0) * (i - 32.0) + (j - 32.0) * (j - 32.0) + (k - 32.0) * (k - 32.0);
          if (r2 < 64.0 || coarse.empty())
            continue;
          const std::size_t q = i + n * (j + static_cast<std::size_t>(n) * k);
          num += (coarse[q] - full[q]) * (coarse[q] - full[q]);
          den += full[q] * full[q];
        }
    const double e = std::sqrt(num / den);
    std::ostringstream m;
    m << "factor " << factor << ": rel. L2 vs full resolution for r >= 8 voxels " << e;
    ldtest::Check(!coarse.empty() && e < (factor == 2 ? 0.05 : 0.2) && e > previous, m.str(), failures);
    previous = e;
  }
  // A wall one voxel thick (D = 0 at x = 40) stays closed at factor 2.
  {
    vtkNew<vtkImageData> walled;
    walled->DeepCopy(image);
    vtkFloatArray* wd = vtkFloatArray::SafeDownCast(walled->GetPointData()->GetArray("D"));
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        wd->SetValue(40 + n * (j + n * k), 0.0f);
    const std::vector<double> v = solve(2, walled);
    double beyond = 0.0;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 43; i < n; ++i)
          beyond = std::max(beyond, v.empty() ? 1.0 : v[i + n * (j + static_cast<std::size_t>(n) * k)]);
    ldtest::Check(!v.empty() && beyond == 0.0, "factor 2 keeps a one-voxel D = 0 wall closed", failures);
  }
  return failures == 0 ? 0 : 1;
}
