// SPDX-License-Identifier: BSD-3-Clause
// What the benchmark programs share: their problem and command-line helpers.
#ifndef ldBenchmarkCommon_h
#define ldBenchmarkCommon_h

#include "ldProblem.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace ldbench
{
/// The benchmarks' problem: an n^3 grid of unit spacing, a varying D (0.6 +- 0.3, a sine of the
/// point index) or a constant one, constant Ka, one continuous source in the centre; the
/// fluence starts at 0 or, with uniformStart, at 1 everywhere.
inline ld::Problem MakeProblem(int n, bool field, bool uniformStart)
{
  ld::Problem p;
  p.Dims[0] = p.Dims[1] = p.Dims[2] = n;
  p.Spacing[0] = p.Spacing[1] = p.Spacing[2] = 1.0;
  p.DConstant = 0.6;
  if (field)
  {
    p.DField.resize(static_cast<std::size_t>(p.NumberOfPoints()));
  }
  for (std::size_t i = 0; i < p.DField.size(); ++i)
  {
    p.DField[i] = static_cast<float>(0.6 + 0.3 * std::sin(0.01 * static_cast<double>(i)));
  }
  p.AbsorptionKind = ld::Absorption::Constant;
  p.KaConstant = 1e-3;
  const std::int64_t c = n / 2;
  p.Sources.push_back({ c + n * (c + static_cast<std::int64_t>(n) * c), 1.0 });
  if (uniformStart)
  {
    p.InitialFluence.assign(static_cast<std::size_t>(p.NumberOfPoints()), 1.0f);
  }
  return p;
}

/// "64,128,256" -> { 64, 128, 256 } (an item that is not a number reads as 0).
inline std::vector<int> ParseIntList(const char* text)
{
  std::vector<int> values;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ','))
  {
    values.push_back(std::atoi(item.c_str()));
  }
  return values;
}
}

#endif
