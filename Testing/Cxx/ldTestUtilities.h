// SPDX-License-Identifier: BSD-3-Clause
// Small helpers shared by the C++ tests.
#ifndef ldTestUtilities_h
#define ldTestUtilities_h

#include "ldTestProblems.h"

#include "vtkAlgorithm.h"
#include "vtkCommand.h"
#include "vtkExecutive.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkObject.h"
#include "vtkPointData.h"
#include "vtkShortArray.h"
#include "vtkSmartPointer.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace ldtest
{

/// VTK_SKIP_RETURN_CODE: ctest reports the test as skipped (SKIP_RETURN_CODE 125).
constexpr int Skip = 125;

/// A CT-like volume: a tube of "air" (-1000) through "tissue" (40) along z, 32 x 28 x 20
/// points with anisotropic spacing 0.8 x 0.8 x 1.5; the gradient mode makes D vary ~50x.
inline vtkSmartPointer<vtkImageData> TubeVolume(double x0 = 0.0, double y0 = 0.0, double z0 = 0.0)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(0, 31, 0, 27, 0, 19);
  image->SetSpacing(0.8, 0.8, 1.5);
  image->SetOrigin(x0, y0, z0);
  vtkNew<vtkShortArray> ct;
  ct->SetName("CT");
  ct->SetNumberOfTuples(image->GetNumberOfPoints());
  for (int k = 0; k < 20; ++k)
  {
    for (int j = 0; j < 28; ++j)
    {
      for (int i = 0; i < 32; ++i)
      {
        const double r2 = (i - 15.5) * (i - 15.5) + (j - 13.5) * (j - 13.5);
        ct->SetValue(i + 32 * (j + 28 * k), r2 < 25.0 ? -1000 : 40);
      }
    }
  }
  image->GetPointData()->SetScalars(ct);
  return image;
}

/// Records the error and warning messages an object emits.
class MessageObserver : public vtkCommand
{
public:
  static MessageObserver* New() { return new MessageObserver; }
  void Execute(vtkObject*, unsigned long event, void* data) override
  {
    const std::string text = data ? static_cast<const char*>(data) : "";
    (event == vtkCommand::ErrorEvent ? this->Errors : this->Warnings).push_back(text);
  }
  void Clear()
  {
    this->Errors.clear();
    this->Warnings.clear();
  }
  bool ErrorContains(const std::string& needle) const
  {
    for (const std::string& e : this->Errors)
    {
      if (e.find(needle) != std::string::npos)
      {
        return true;
      }
    }
    return false;
  }
  std::vector<std::string> Errors;
  std::vector<std::string> Warnings;
};

/// Prints and counts a failed check.
inline bool Check(bool ok, const std::string& what, int& failures)
{
  std::printf("%s: %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok)
  {
    ++failures;
  }
  return ok;
}

/// Runs `f` (its observer cleared first) and checks that the request fails with an error
/// containing `needle`; the check's line quotes the first error.
inline bool ExpectRefusal(vtkAlgorithm* f, MessageObserver* observer, const std::string& what,
  const std::string& needle, int& failures)
{
  observer->Clear();
  const int ok = f->GetExecutive()->Update();
  const bool pass = ok == 0 && observer->ErrorContains(needle);
  return Check(pass, what + " -> \"" +
      (observer->Errors.empty() ? std::string("no error") : observer->Errors.front()) + "\"",
    failures);
}

/// Runs `f` and returns its output's point array Fluence (empty when the request fails).
inline std::vector<float> UpdatedFluence(vtkAlgorithm* f)
{
  std::vector<float> phi;
  if (f->GetExecutive()->Update() == 1)
  {
    vtkFloatArray* a = vtkFloatArray::SafeDownCast(
      vtkImageData::SafeDownCast(f->GetOutputDataObject(0))->GetPointData()->GetArray("Fluence"));
    phi.assign(a->GetPointer(0), a->GetPointer(0) + a->GetNumberOfValues());
  }
  return phi;
}

} // namespace ldtest

#endif
