// SPDX-License-Identifier: BSD-3-Clause
// A physical optical model through the filter's point-array modes: a label volume mapped to
// tissue properties (mu_a = 0.01 /mm, mu_s' = 1 /mm: D = 1/(3 (mu_a + mu_s')), Ka = mu_a) on a
// 0.5 mm grid gives the physical steady fluence of a point source in mm units,
// phi(r) = S exp(-r / delta) / (4 pi D r) with delta = sqrt(D / mu_a), for r >= 3 voxels.
#include "vtkLightDiffusion.h"

#include "ldTestUtilities.h"

#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"

#include <sstream>

int TestLightDiffusionOpticalModel(int, char*[])
{
  int failures = 0;
  const int n = 97;
  const double h = 0.5, mua = 0.01, musp = 1.0;
  const double d = 1.0 / (3.0 * (mua + musp)), delta = std::sqrt(d / mua);
  vtkNew<vtkImageData> image;
  image->SetDimensions(n, n, n);
  image->SetSpacing(h, h, h);
  image->SetOrigin(-24.0, -24.0, -24.0);
  vtkNew<vtkFloatArray> dArray, kaArray;
  dArray->SetName("D_from_tissue");
  kaArray->SetName("mu_a");
  dArray->SetNumberOfTuples(image->GetNumberOfPoints());
  kaArray->SetNumberOfTuples(image->GetNumberOfPoints());
  dArray->FillValue(static_cast<float>(d));
  kaArray->FillValue(static_cast<float>(mua));
  image->GetPointData()->AddArray(dArray);
  image->GetPointData()->AddArray(kaArray);
  vtkNew<vtkPoints> p;
  p->InsertNextPoint(0, 0, 0);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(p);
  vtkNew<vtkLightDiffusion> light;
  light->SetInputData(image);
  light->SetSourceData(seeds);
  light->SetDiffusionMode(vtkLightDiffusion::DIFFUSION_ARRAY);
  light->SetInputArrayToProcess(1, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "D_from_tissue");
  light->SetAbsorptionMode(vtkLightDiffusion::ABSORPTION_ARRAY);
  light->SetInputArrayToProcess(2, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "mu_a");
  light->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
  light->SetConvergenceTolerance(1e-7);
  light->SetSourceStrength(2.0);
  light->SetComputeIrradiance(false);
  light->Update();
  vtkDataArray* phi = light->GetOutput()->GetPointData()->GetArray("Fluence");
  if (!ldtest::Check(phi != nullptr, "fluence computed", failures))
  {
    return 1;
  }
  double sum2 = 0.0, worst = 0.0;
  int count = 0;
  const int c = n / 2;
  for (int step = 6; step <= 24; step += 2) // r = 3 .. 12 mm, on the three axes and a diagonal
  {
    const int offsets[4][3] = { { step, 0, 0 }, { 0, step, 0 }, { 0, 0, step }, { step, step, 0 } };
    for (const auto& o : offsets)
    {
      const double r = h * std::sqrt(double(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]));
      const double exact = 2.0 * std::exp(-r / delta) / (4.0 * 3.14159265358979 * d * r);
      const double v = phi->GetTuple1((c + o[0]) + n * ((c + o[1]) + static_cast<vtkIdType>(n) * (c + o[2])));
      const double e = std::abs(v - exact) / exact;
      sum2 += e * e;
      worst = std::max(worst, e);
      ++count;
    }
  }
  std::ostringstream m;
  m << "label-volume optical model (D " << d << " mm, delta " << delta << " mm): rms relative error "
    << std::sqrt(sum2 / count) << ", max " << worst << " over r = 3..12 mm (" << light->GetLastBackend() << ")";
  ldtest::Check(std::sqrt(sum2 / count) < 0.03 && worst < 0.08, m.str(), failures);
  return failures == 0 ? 0 : 1;
}
