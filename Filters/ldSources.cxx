// SPDX-License-Identifier: BSD-3-Clause
#include "ldSources.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ld
{

void Sources::Reach(double c, double reach, int n, int& lo, int& hi)
{
  const double top = static_cast<double>(n - 1);
  lo = static_cast<int>(std::min(top + 1.0, std::max(0.0, std::ceil(c - reach))));
  hi = static_cast<int>(std::max(-1.0, std::min(top, std::floor(c + reach))));
}

std::vector<std::array<int, 3>> Sources::Ball(
  const double c[3], const int grid[3], const double spacing[3], double radius)
{
  std::vector<std::array<int, 3>> voxels;
  if (!(radius > 0.0))
  {
    return voxels;
  }
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a)
  {
    Reach(c[a], radius / spacing[a], grid[a], lo[a], hi[a]);
  }
  const double r2 = radius * radius;
  for (int k = lo[2]; k <= hi[2]; ++k)
  {
    for (int j = lo[1]; j <= hi[1]; ++j)
    {
      for (int i = lo[0]; i <= hi[0]; ++i)
      {
        const double dx = (i - c[0]) * spacing[0];
        const double dy = (j - c[1]) * spacing[1];
        const double dz = (k - c[2]) * spacing[2];
        if (dx * dx + dy * dy + dz * dz <= r2)
        {
          voxels.push_back({ i, j, k });
        }
      }
    }
  }
  return voxels;
}

Sources::Placement Sources::Place(const SeedIndices& seeds, const int grid[3],
  const double spacing[3], double radius, double strength, double voxelVolume, const Box& keep)
{
  Placement placement;
  const std::int64_t sy = keep.Hi[0] - keep.Lo[0];
  const std::int64_t sz = sy * (keep.Hi[1] - keep.Lo[1]);
  const bool none = keep.IsEmpty();
  std::vector<SourceVoxel> raw;
  for (const std::array<double, 3>& ijk : seeds)
  {
    if (!(std::isfinite(ijk[0]) && std::isfinite(ijk[1]) && std::isfinite(ijk[2])))
    {
      ++placement.Invalid;
      continue;
    }
    bool inside = true;
    std::array<int, 3> nearest;
    for (int a = 0; a < 3; ++a)
    {
      inside = inside && ijk[a] >= -0.5 && ijk[a] <= grid[a] - 0.5;
      // Clamped in double: a finite index far outside (1e300) must not wrap in the conversion.
      nearest[a] = static_cast<int>(
        std::min<double>(grid[a] - 1, std::max(0.0, std::floor(ijk[a] + 0.5))));
    }
    if (!inside)
    {
      ++placement.Outside;
      continue;
    }
    ++placement.Used;
    std::vector<std::array<int, 3>> voxels = Ball(ijk.data(), grid, spacing, radius);
    if (voxels.empty())
    {
      voxels.push_back(nearest);
    }
    const double rate = strength / (static_cast<double>(voxels.size()) * voxelVolume);
    for (const std::array<int, 3>& v : voxels)
    {
      const int l[3] = { v[0] - keep.Lo[0], v[1] - keep.Lo[1], v[2] - keep.Lo[2] };
      if (!none && l[0] >= 0 && v[0] < keep.Hi[0] && l[1] >= 0 && v[1] < keep.Hi[1] && l[2] >= 0 &&
        v[2] < keep.Hi[2])
      {
        raw.push_back({ l[0] + l[1] * sy + l[2] * sz, rate });
      }
    }
  }
  // Stable: where balls overlap, the rates add up in seed order, the same bits on every rank.
  std::stable_sort(raw.begin(), raw.end(),
    [](const SourceVoxel& a, const SourceVoxel& b) { return a.Index < b.Index; });
  for (const SourceVoxel& v : raw)
  {
    if (!placement.Voxels.empty() && placement.Voxels.back().Index == v.Index)
    {
      placement.Voxels.back().Rate += v.Rate;
    }
    else
    {
      placement.Voxels.push_back(v);
    }
  }
  return placement;
}

SourceSummary SourceSummary::Measure(const Problem& problem, const Box& local, const Box& owned)
{
  SourceSummary s;
  for (int a = 0; a < 3; ++a)
  {
    s.Lo[a] = std::numeric_limits<double>::max();
    s.Hi[a] = -s.Lo[a];
  }
  const double dv = problem.VoxelVolume();
  const int* n = problem.Dims;
  auto account = [&](std::int64_t index, double value, int which) {
    const int g[3] = { static_cast<int>(index % n[0]) + local.Lo[0],
      static_cast<int>((index / n[0]) % n[1]) + local.Lo[1],
      static_cast<int>(index / (static_cast<std::int64_t>(n[0]) * n[1])) + local.Lo[2] };
    for (int a = 0; a < 3; ++a)
    {
      s.Lo[a] = std::min(s.Lo[a], static_cast<double>(g[a]));
      s.Hi[a] = std::max(s.Hi[a], static_cast<double>(g[a] + 1));
    }
    s.Maximum = std::max(s.Maximum, value);
    const bool mine = g[0] >= owned.Lo[0] && g[0] < owned.Hi[0] && g[1] >= owned.Lo[1] &&
      g[1] < owned.Hi[1] && g[2] >= owned.Lo[2] && g[2] < owned.Hi[2];
    s.Sums[which] += mine ? value * dv : 0.0;
  };
  for (const SourceVoxel& v : problem.Sources)
  {
    account(v.Index, v.Rate, 0);
  }
  const std::int64_t count = static_cast<std::int64_t>(problem.InitialFluence.size());
  for (std::int64_t i = 0; i < count; ++i)
  {
    if (problem.InitialFluence[i] != 0.0f)
    {
      account(i, problem.InitialFluence[i], 1);
    }
  }
  return s;
}

Box SourceSummary::Bounds() const
{
  Box b;
  if (this->Lo[0] < this->Hi[0])
  {
    for (int a = 0; a < 3; ++a)
    {
      b.Lo[a] = static_cast<int>(this->Lo[a]);
      b.Hi[a] = static_cast<int>(this->Hi[a]);
    }
  }
  return b;
}

double SourceSummary::InjectedRate(Emission emission) const
{
  return emission == Emission::Impulse ? 0.0 : this->Sums[0];
}

double SourceSummary::InjectedAtStart(Emission emission) const
{
  return this->Sums[1] + (emission == Emission::Impulse ? this->Sums[0] : 0.0);
}

} // namespace ld
