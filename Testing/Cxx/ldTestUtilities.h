// SPDX-License-Identifier: BSD-3-Clause
// Small helpers shared by the C++ tests.
#ifndef ldTestUtilities_h
#define ldTestUtilities_h

#include "vtkCommand.h"
#include "vtkObject.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace ldtest
{

/// VTK_SKIP_RETURN_CODE: ctest reports the test as skipped (SKIP_RETURN_CODE 125).
constexpr int Skip = 125;

template <typename A, typename B>
double RelativeL2(const A& a, const B& b)
{
  double d = 0.0, n = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    const double x = static_cast<double>(a[i]) - static_cast<double>(b[i]);
    d += x * x;
    n += static_cast<double>(b[i]) * static_cast<double>(b[i]);
  }
  return n > 0.0 ? std::sqrt(d / n) : std::sqrt(d);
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

} // namespace ldtest

#endif
