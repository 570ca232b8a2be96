// SPDX-License-Identifier: BSD-3-Clause
// Shared set-up of the regression-image tests: the bundled airway phantom through the filter,
// a fixed 300 x 300 window, and the comparison with a committed baseline PNG.
//
// Baselines live in Testing/Data/Baseline/<TestName>.png. To regenerate them (then look at
// each one before committing):  LD_GENERATE_BASELINES=1 bash scripts/test.sh -L rendering
#ifndef ldRenderingTest_h
#define ldRenderingTest_h

#include "LightDiffusionCTRecipe.h"
#include "vtkLightDiffusion.h"

#include "vtkCamera.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPNGReader.h"
#include "vtkPNGWriter.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkWindowToImageFilter.h"
#include "vtkXMLImageDataReader.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace ldrender
{

/// The phantom with the filter applied (seed at the top of the trachea, CT recipe).
inline vtkSmartPointer<vtkLightDiffusion> Phantom(int iterations, double strength = 1.0)
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(LD_SOURCE_DIR "/Data/airway-phantom.vti");
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(25.2, 25.2, 90.0);
  vtkNew<vtkPolyData> seeds;
  seeds->SetPoints(points);
  auto light = vtkSmartPointer<vtkLightDiffusion>::New();
  light->SetInputConnection(reader->GetOutputPort());
  light->SetSourceData(seeds);
  ldexample::ApplyCTRecipe(light);
  light->SetSourceStrength(strength);
  light->SetConvergenceTolerance(0.0);
  if (iterations > 0)
  {
    light->SetNumberOfIterations(iterations);
  }
  else
  {
    light->SetSolver(vtkLightDiffusion::SOLVER_STEADY_STATE);
    light->SetConvergenceTolerance(1e-6);
  }
  return light;
}

/// A coronal camera on the phantom (64 x 64 x 80 points, 0.8 x 0.8 x 1.25 mm).
inline void CoronalCamera(vtkRenderer* renderer)
{
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(25.2, 25.2, 49.4);
  camera->SetPosition(25.2, -200.0, 49.4);
  camera->SetViewUp(0, 0, 1);
  camera->ParallelProjectionOn();
  camera->SetParallelScale(52.0);
  renderer->ResetCameraClippingRange();
}

/**
 * Renders and compares with Testing/Data/Baseline/<name>.png; 0 on success. A pixel differs
 * when one of its channels is off by more than 12 (of 255); the test fails when more than
 * 0.1 % of the pixels differ. (vtkTesting's comparison ignores smooth colour shifts of up to
 * ~100 per pixel, which hides a halved source: too lenient for fluence colour maps.)
 */
inline int Compare(vtkRenderWindow* window, const char* name, double maxFraction = 0.001)
{
  window->Render();
  const std::string baseline = std::string(LD_SOURCE_DIR "/Testing/Data/Baseline/") + name + ".png";
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputConnection(grab->GetOutputPort());
  if (std::getenv("LD_GENERATE_BASELINES"))
  {
    writer->SetFileName(baseline.c_str());
    writer->Write();
    std::printf("wrote baseline %s: look at it before committing\n", baseline.c_str());
    return 0;
  }
  const std::string actual = std::string(LD_BINARY_DIR "/") + name + ".png";
  writer->SetFileName(actual.c_str());
  writer->Write();
  vtkNew<vtkPNGReader> reader;
  if (!reader->CanReadFile(baseline.c_str()))
  {
    std::printf("no baseline %s (the rendered picture is %s)\n", baseline.c_str(), actual.c_str());
    return 1;
  }
  reader->SetFileName(baseline.c_str());
  reader->Update();
  vtkImageData* a = grab->GetOutput();
  vtkImageData* b = reader->GetOutput();
  int da[3], db[3];
  a->GetDimensions(da);
  b->GetDimensions(db);
  if (da[0] != db[0] || da[1] != db[1] || b->GetNumberOfScalarComponents() < 3)
  {
    std::printf("size mismatch: %dx%d rendered, %dx%d baseline\n", da[0], da[1], db[0], db[1]);
    return 1;
  }
  const int ca = a->GetNumberOfScalarComponents(), cb = b->GetNumberOfScalarComponents();
  const unsigned char* pa = static_cast<const unsigned char*>(a->GetScalarPointer());
  const unsigned char* pb = static_cast<const unsigned char*>(b->GetScalarPointer());
  const long pixels = static_cast<long>(da[0]) * da[1];
  long differing = 0;
  int worst = 0;
  for (long i = 0; i < pixels; ++i)
  {
    int d = 0;
    for (int c = 0; c < 3; ++c)
    {
      d = std::max(d, std::abs(int(pa[i * ca + c]) - int(pb[i * cb + c])));
    }
    worst = std::max(worst, d);
    differing += d > 12 ? 1 : 0;
  }
  const double fraction = static_cast<double>(differing) / pixels;
  const bool pass = fraction <= maxFraction;
  std::printf("%s vs %s: %ld of %ld pixels differ (%.4f %%, largest channel difference %d): %s\n",
    actual.c_str(), baseline.c_str(), differing, pixels, 100.0 * fraction, worst,
    pass ? "passed" : "FAILED");
  return pass ? 0 : 1;
}

inline vtkSmartPointer<vtkRenderWindow> Window(vtkRenderer* renderer)
{
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetSize(300, 300);
  window->SetMultiSamples(0);
  window->AddRenderer(renderer);
  renderer->SetBackground(0.1, 0.1, 0.12);
  return window;
}

} // namespace ldrender

#endif
