// SPDX-License-Identifier: BSD-3-Clause
#include "ldSolution.h"

#include "ldCoarsening.h"
#include "ldPartition.h"
#include "ldSolver.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace ld
{

bool Solution::ReadAll(Solver& solver, int components, float* out)
{
  return components == 1 ? solver.GetFluence(out) : solver.GetIrradiance(out);
}

bool Solution::Read(Solver& solver, int components, const Layout& layout, float* out)
{
  const Partition* part = layout.Part;
  const int factor = layout.Factor;
  const int* solved = layout.Solved;
  const std::size_t solvedPoints = static_cast<std::size_t>(solved[0]) * solved[1] * solved[2];
  if (part)
  {
    const Box& box = part->GetLocal(part->GetRank());
    const Box& piece = part->GetPiece(part->GetRank());
    if (piece.IsEmpty())
    {
      return true;
    }
    std::vector<float> all(solvedPoints * components);
    if (!ReadAll(solver, components, all.data()))
    {
      return false;
    }
    const std::int64_t nx = box.Hi[0] - box.Lo[0], ny = box.Hi[1] - box.Lo[1];
    const std::int64_t width = (piece.Hi[0] - piece.Lo[0]) * static_cast<std::int64_t>(components);
    for (int k = piece.Lo[2]; k < piece.Hi[2]; ++k)
    {
      for (int j = piece.Lo[1]; j < piece.Hi[1]; ++j)
      {
        const std::int64_t from =
          (((k - box.Lo[2]) * ny + (j - box.Lo[1])) * nx + (piece.Lo[0] - box.Lo[0])) * components;
        out = std::copy(all.begin() + from, all.begin() + from + width, out);
      }
    }
    return true;
  }
  if (factor <= 1)
  {
    return ReadAll(solver, components, out);
  }
  std::vector<float> coarse(solvedPoints * components);
  if (!ReadAll(solver, components, coarse.data()))
  {
    return false;
  }
  Coarsening::Interpolate(coarse.data(), solved, factor, components, layout.Dims, out);
  return true;
}

void Solution::LogNormalise(
  const float* phi, std::int64_t n, double peak, double decades, float* out)
{
  for (std::int64_t i = 0; i < n; ++i)
  {
    const double v = phi[i] > 0.0f && peak > 0.0 ? 1.0 + std::log10(phi[i] / peak) / decades : 0.0;
    out[i] = static_cast<float>(std::min(1.0, std::max(0.0, v)));
  }
}

} // namespace ld
